// The progress bar: silent unless stderr is a terminal, drawn on a terminal (a pseudo-terminal here).
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/progress.h"

namespace {

// Points stderr at a fresh pseudo-terminal for the lifetime of the object.
struct PtyStderr {
    int master = -1, savedStderr = -1;
    PtyStderr() {
        master = posix_openpt(O_RDWR | O_NOCTTY);
        if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) return;
        int slave = open(ptsname(master), O_RDWR | O_NOCTTY);
        if (slave < 0) return;
        savedStderr = dup(STDERR_FILENO);
        dup2(slave, STDERR_FILENO);
        close(slave);
        fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    }
    ~PtyStderr() {
        restore();
        if (master >= 0) close(master);
    }
    void restore() {
        if (savedStderr >= 0) {
            dup2(savedStderr, STDERR_FILENO);
            close(savedStderr);
            savedStderr = -1;
        }
    }
    bool ok() const { return savedStderr >= 0; }
    std::string drain() const {
        std::string out;
        char buf[4096];
        // The tty layer hands written bytes to the master side asynchronously: read until it has
        // been quiet for a while rather than once.
        pollfd pfd{master, POLLIN, 0};
        while (poll(&pfd, 1, 300) > 0) {
            ssize_t n = read(master, buf, sizeof buf);
            if (n <= 0) break;
            out.append(buf, size_t(n));
        }
        return out;
    }
};

// Four threads each advance `p` `steps` times at once (Progress is shared by a renderer's threads).
void advanceFromFourThreads(core::Progress& p, int steps) {
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&p, steps] {
            for (int i = 0; i < steps; ++i)
                p.advance();
        });
    for (auto& t : threads)
        t.join();
}

} // namespace

TEST(Progress, SilentWhenStderrIsNotATerminal) {
    testing::internal::CaptureStderr(); // stderr becomes a file
    EXPECT_FALSE(core::Progress::enabled());
    {
        core::Progress p("render", 1000);
        advanceFromFourThreads(p, 250);
        p.finish();
    }
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(Progress, DrawsAndFinishesOnATerminal) {
    unsetenv("SHADEDIFF_NO_PROGRESS");
    PtyStderr pty;
    ASSERT_TRUE(pty.ok()) << "could not open a pseudo-terminal";
    EXPECT_TRUE(core::Progress::enabled());
    {
        core::Progress p("tiles", 200);
        advanceFromFourThreads(p, 50);
        p.finish();
        p.finish(); // idempotent: one "done" line
    }
    pty.restore();
    std::string out = pty.drain();
    EXPECT_NE(out.find("tiles ["), std::string::npos) << out;
    EXPECT_NE(out.find("100.0%"), std::string::npos) << out;
    EXPECT_NE(out.find("s elapsed, ~"), std::string::npos) << out; // with the estimate of the time left
    EXPECT_NE(out.find("s left"), std::string::npos) << out;
    EXPECT_NE(out.find("tiles done in"), std::string::npos) << out;
    EXPECT_EQ(out.find("done in"), out.rfind("done in")) << out;
    // The environment variable turns it off even on a terminal.
    setenv("SHADEDIFF_NO_PROGRESS", "1", 1);
    PtyStderr quiet;
    ASSERT_TRUE(quiet.ok());
    EXPECT_FALSE(core::Progress::enabled());
    {
        core::Progress p("quiet", 10);
        p.advance(10);
    }
    quiet.restore();
    EXPECT_EQ(quiet.drain(), "");
    unsetenv("SHADEDIFF_NO_PROGRESS");
}

TEST(Progress, DurationsReadAtAGlance) {
    EXPECT_EQ(core::formatDuration(0), "0.0s");
    EXPECT_EQ(core::formatDuration(42.04), "42.0s");
    EXPECT_EQ(core::formatDuration(59.94), "59.9s");
    EXPECT_EQ(core::formatDuration(59.96), "1m00s");
    EXPECT_EQ(core::formatDuration(60), "1m00s");
    EXPECT_EQ(core::formatDuration(3599.7), "1h00m");
    EXPECT_EQ(core::formatDuration(725.4), "12m05s");
    EXPECT_EQ(core::formatDuration(3600), "1h00m");
    EXPECT_EQ(core::formatDuration(11220), "3h07m");
    EXPECT_EQ(core::formatDuration(-5), "0.0s");
    EXPECT_EQ(core::formatDuration(std::nan("")), "0.0s");
}
