// Team: the threads of one run (doc/threads.md "Threads and determinism"): the OpenMP region, the
// crowding rule that parks all but one thread on a busy machine (Crowding.hpp), the halt that
// ends a run early, and the errors raised on any thread. Every exit from a run passes the end of
// Team::run: whatever ended it (the step count, the until callback, an error on any thread), the
// parked threads are woken and leave, the region joins, and the first error is rethrown after
// it, on the calling thread, never inside the region (an exception leaving an OpenMP region is
// std::terminate).
//
// What a run's code may throw, and where: anything, inside serial() (thread 0 runs it between
// two barriers of the team; the error halts every thread at the second one); anything, outside
// serial(), while one thread steps (a one-thread run, a team cut to one by crowding or by
// OMP_THREAD_LIMIT). Code that the threads of a larger team share outside serial() must not
// throw: a thread leaving it early would leave the others waiting at a barrier it never reaches.
#pragma once
#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>

#include "Crowding.hpp"

namespace healdem {

class Team {
public:
    // body(me) on `threads` threads (1: inline on the caller), each guarded by a catch; started(n)
    // runs once, on one thread, when the region has its n threads (fewer than asked if OpenMP
    // limits them), before any body. Returns when every thread has left body; rethrows the first
    // error any thread raised.
    void run(int threads, const std::function<void(int)>& started, const std::function<void(int)>& body);

    int size() const { return size_; }  // the threads that step now (1 outside a run)
    int rank() const;                   // the calling thread's number in the team (0 outside)
    bool halted() const { return halted_; }
    void halt() { halted_ = true; }     // the run ends after this step's serial part
    void fail(std::exception_ptr e);    // keeps the first error and halts

    void barrier() const;               // of the threads that step (none with one)
    // fn once, on thread 0, between barriers of the team; false on every thread once halted.
    bool serial(const std::function<void()>& fn);
    // Every Crowding::kWindow steps, on every thread that steps: the team of the next steps, with
    // changed() called on thread 0 when it differs. A thread left out sleeps here; false: the run
    // ended while it slept.
    bool regroup(int me, long& step, const std::function<void()>& changed);
    long crowdedDrops() const { return crowding_.drops(); }

private:
    void guarded(int me, const std::function<void(int)>& body);
    void allBarrier() const;  // of all the region's threads
    int threads_ = 1;         // the region's threads
    // The barrier: threads arrived at the open one, and barriers passed (the last to arrive
    // opens the next), on cache lines of their own.
    alignas(64) mutable std::atomic<int> arrived_{0};
    alignas(64) mutable std::atomic<std::uint64_t> passed_{0};
    int size_ = 1;
    Crowding crowding_;
    bool halted_ = false;
    std::exception_ptr error_;
};

}  // namespace healdem
