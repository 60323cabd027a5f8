#pragma once
// A progress bar on stderr, drawn only when stderr is a terminal. Thread-safe advance().
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace core {

class Progress {
  public:
    Progress(std::string label, size_t total);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void advance(size_t n = 1);
    void finish();
    static bool enabled(); // stderr is a terminal and SHADEDIFF_NO_PROGRESS is unset

  private:
    void draw(size_t done);
    std::string label_;
    size_t total_;
    std::atomic<size_t> done_{0};
    std::atomic<int> lastPermille_{-1};
    std::mutex mutex_;
    std::chrono::steady_clock::time_point start_;
    bool enabled_;
    bool finished_ = false;
};

} // namespace core
