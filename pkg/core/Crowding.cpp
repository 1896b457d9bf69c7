#include "Crowding.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>

namespace healdem {

namespace {
// Tuning (doc/performance.md "Tuning constants"): a thread that got less CPU time than kCrowded
// of a window's wall time was kept off its core; the full team is tried again after kFirstProbe
// windows on one thread (each trial costs a window at the crowded speed), then twice as long
// after each trial that still finds the machine crowded, at most kLastProbe.
constexpr double kCrowded = 0.85;
constexpr long kFirstProbe = 256, kLastProbe = 1024;

double seconds(clockid_t clock) {
    timespec ts;
    clock_gettime(clock, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

void Crowding::startRun(int threads) {
    const char* mode = std::getenv("HEALDEM_CROWDING");
    if (!mode || !*mode || !std::strcmp(mode, "measure")) {
        mode_ = Mode::Measure;
    } else if (!std::strcmp(mode, "never")) {
        mode_ = Mode::Never;
    } else if (!std::strcmp(mode, "always")) {
        mode_ = Mode::Always;
    } else {
        throw std::invalid_argument(std::string("HEALDEM_CROWDING = '") + mode +
                                    "' is invalid: must be measure (the default), never or always");
    }
    if (threads != threads_) {
        threads_ = team_ = threads;
        probeEvery_ = untilProbe_ = kFirstProbe;
        probing_ = false;
    }
    clocks_.assign(threads, Clock());
    first_ = true;
    suspect_ = false;
    over_ = false;
}

void Crowding::stamp(int t, bool fresh) {
    Clock& c = clocks_[t];
    if (fresh) c = Clock();
    const double cpu = seconds(CLOCK_THREAD_CPUTIME_ID), wall = seconds(CLOCK_MONOTONIC);
    if (wall > c.wall && c.wall > 0) {
        c.window = wall - c.wall;
        c.cpuShare = (cpu - c.cpu) / c.window;
    }
    c.cpu = cpu;
    c.wall = wall;
}

int Crowding::decide(int team, int threads) {
    if (first_) {  // no window measured yet: what the last run found
        first_ = false;
        if (team_ == 1) parkedAt_ = wakes_;
        return team_;
    }
    if (mode_ == Mode::Never) return team_ = threads;
    if (mode_ == Mode::Always) {
        if (team > 1) ++drops_, parkedAt_ = wakes_;
        return team_ = 1;
    }
    const double window = clocks_[0].window;
    if (team == 1) {
        oneThread_ = window;
        if (--untilProbe_ > 0) return 1;
        probing_ = true;
        return team_ = threads;
    }
    double share = 1;
    for (int t = 0; t < team; ++t) share = std::min(share, clocks_[t].cpuShare);
    if (share >= kCrowded && !(oneThread_ > 0 && window > oneThread_)) {
        if (probing_) probeEvery_ = kFirstProbe;
        probing_ = false;
        suspect_ = false;
        return team_ = team;
    }
    // One crowded window of a team that has been stepping may be a moment's interruption (a
    // kernel thread, a process starting): the team drops only when the next one is too. A trial
    // of the full team is judged on its one window.
    if (!probing_ && !suspect_) {
        suspect_ = true;
        return team_ = team;
    }
    suspect_ = false;
    probeEvery_ = probing_ ? std::min(2 * probeEvery_, kLastProbe) : kFirstProbe;
    untilProbe_ = probeEvery_;
    probing_ = false;
    ++drops_;
    parkedAt_ = wakes_;
    return team_ = 1;
}

bool Crowding::park(long& step) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return wakes_ != parkedAt_ || over_; });
    if (over_) return false;
    step = resume_;
    return true;
}

void Crowding::wake(long step) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        resume_ = step;
        ++wakes_;
    }
    cv_.notify_all();
}

void Crowding::finish() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        over_ = true;
    }
    cv_.notify_all();
}

}  // namespace healdem
