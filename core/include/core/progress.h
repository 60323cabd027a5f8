#pragma once
// A progress bar on stderr, drawn only when stderr is a terminal, with the time elapsed and an
// estimate of the time left (elapsed * (1 - done) / done). Thread-safe advance().
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace core {

// "42.0s", "12m05s", "3h07m": the elapsed and remaining times the bar shows.
std::string formatDuration(double seconds);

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
