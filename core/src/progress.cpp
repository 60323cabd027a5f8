#include "core/progress.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <unistd.h>

namespace core {

std::string formatDuration(double seconds) {
    if (!(seconds >= 0)) seconds = 0;
    char buf[32];
    if (seconds < 59.95) { // what "%.1f" would round up to 60.0 is a minute
        std::snprintf(buf, sizeof buf, "%.1fs", seconds);
    } else if (seconds < 3599.5) {
        long s = std::lround(seconds);
        std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
    } else {
        long m = std::lround(seconds / 60);
        std::snprintf(buf, sizeof buf, "%ldh%02ldm", m / 60, m % 60);
    }
    return buf;
}

bool Progress::enabled() {
    return isatty(STDERR_FILENO) && std::getenv("SHADEDIFF_NO_PROGRESS") == nullptr;
}

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)), total_(total ? total : 1), start_(std::chrono::steady_clock::now()),
      enabled_(enabled()) {}

Progress::~Progress() { finish(); }

void Progress::advance(size_t n) {
    size_t done = done_.fetch_add(n) + n;
    if (!enabled_) return;
    int permille = int(1000.0 * double(done) / double(total_));
    int last = lastPermille_.load();
    // Redraw at most every 0.5% so that many threads do not fight over the terminal.
    if (permille >= last + 5 || done >= total_) {
        if (lastPermille_.compare_exchange_strong(last, permille)) draw(done);
    }
}

void Progress::draw(size_t done) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    double frac = std::min(1.0, double(done) / double(total_));
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    double left = frac > 0 ? elapsed * (1 - frac) / frac : 0;
    constexpr int kWidth = 30;
    int filled = int(frac * kWidth);
    std::string bar(size_t(filled), '#');
    bar.append(size_t(kWidth - filled), '-');
    std::fprintf(stderr, "\r%s [%s] %5.1f%%  %s elapsed, ~%s left ", label_.c_str(), bar.c_str(), frac * 100,
                 formatDuration(elapsed).c_str(), formatDuration(left).c_str());
    std::fflush(stderr);
}

void Progress::finish() {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%s done in %.2fs%*s\n", label_.c_str(), elapsed, 40, "");
    std::fflush(stderr);
}

} // namespace core
