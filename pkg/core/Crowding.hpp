// Crowding: how many of a run's threads step (doc/threads.md "Threads and determinism"). The
// threads meet every step, so one that is off its core (another process has it) stalls the
// others, who burn their cores waiting: two threads on a machine with one free core run several
// times slower than one. Every kWindow steps each thread compares the CPU time it got with the
// time that passed; when one got less than kCrowded of it, or when a window of the full team
// took longer than the last one on one thread (a competitor of low priority takes little CPU
// time from a thread but stalls the team at every meeting), in two windows running, the run goes
// on with one thread (the others sleep, using no core); it tries the full team again now and
// then, less often each time it finds the machine still crowded. The numbers do not depend on
// it (any team gives the same). HEALDEM_CROWDING=never keeps the full team whatever the machine
// does (timings of the team alone); =always drops to one thread at the first window and stays
// there (how the tests reach the parked threads' paths on any machine).
#pragma once
#include <condition_variable>
#include <mutex>
#include <vector>

namespace healdem {

class Crowding {
public:
    static constexpr long kWindow = 128;  // steps between looks

    void startRun(int threads);     // the team stays what the last run found
    // Thread t at a window's start: its CPU and wall clocks (fresh: it has just woken).
    void stamp(int t, bool fresh = false);
    // Thread 0, all threads of `team` stamped: the team of the next window.
    int decide(int team, int threads);
    long drops() const { return drops_; }  // times the run went on with one thread

    // A thread beyond the team sleeps in park until wake (its next step returned) or finish
    // (false: the run is over).
    bool park(long& step);
    void wake(long step);
    void finish();

private:
    struct alignas(64) Clock {
        double cpu = 0, wall = 0;    // at the window's start [s]
        double cpuShare = 1;         // of the last window: CPU time over wall time
        double window = 0;           // the last window's wall time [s]
    };
    std::vector<Clock> clocks_;
    int threads_ = 0, team_ = 0;     // the team the last window chose (kept across runs)
    double oneThread_ = 0;           // seconds of the last window on one thread (0: none yet)
    bool first_ = true;              // no window measured yet in this run
    bool probing_ = false;           // the full team on trial for one window
    bool suspect_ = false;           // the last window of the team was crowded
    long untilProbe_ = 0, probeEvery_ = 0;  // windows
    long drops_ = 0;
    enum class Mode { Measure, Never, Always } mode_ = Mode::Measure;  // HEALDEM_CROWDING
    std::mutex mutex_;
    std::condition_variable cv_;
    long wakes_ = 0, resume_ = 0;
    long parkedAt_ = 0;              // wakes_ when the team last dropped to one
    bool over_ = false;
};

}  // namespace healdem
