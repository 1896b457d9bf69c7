#include "Team.hpp"

#include <omp.h>

#include <mutex>

#include "Await.hpp"

namespace healdem {

void Team::run(int threads, const std::function<void(int)>& started, const std::function<void(int)>& body) {
    halted_ = false;
    error_ = nullptr;
    threads_ = threads;
    if (threads == 1) {
        size_ = 1;
        started(1);
        guarded(0, body);
    } else {
        // One parallel region for the whole run: a fork and join per step would cost a good part
        // of a small scene's step (doc/performance.md).
        crowding_.startRun(threads);
#pragma omp parallel num_threads(threads)
        {
#pragma omp single
            {
                size_ = threads_ = omp_get_num_threads();
                started(size_);
            }
            const int me = omp_get_thread_num();
            guarded(me, body);
            // Thread 0 steps in every team: once it has left, however it left, the run is over
            // for the threads asleep in regroup too.
            if (me == 0) crowding_.finish();
        }
    }
    size_ = 1;
    threads_ = 1;
    if (error_) {
        std::exception_ptr e = error_;
        error_ = nullptr;
        std::rethrow_exception(e);
    }
}

void Team::guarded(int me, const std::function<void(int)>& body) {
    try {
        body(me);
    } catch (...) {
        fail(std::current_exception());
    }
}

void Team::fail(std::exception_ptr e) {
    static std::mutex first;
    std::lock_guard<std::mutex> lock(first);
    if (!error_) error_ = e;
    halted_ = true;
}

int Team::rank() const { return size_ > 1 ? omp_get_thread_num() : 0; }

void Team::barrier() const {
    if (size_ > 1) allBarrier();
}

void Team::allBarrier() const {
    // A counting barrier: OpenMP's took 1.3 µs on the 2-core VM, this one 0.4 (a step between
    // walls meets up to seven times; benchmarks/log.md 2026-12-22 (l)). The last thread to
    // arrive resets the count, then opens the barrier: the others see the count at 0 before they
    // arrive at the next one. Release and acquire order every write before the barrier before
    // every read after it.
    const std::uint64_t open = passed_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == threads_ - 1) {
        arrived_.store(0, std::memory_order_relaxed);
        passed_.store(open + 1, std::memory_order_release);
        return;
    }
    std::uint64_t seen = open;
    double waited = 0;
    awaitPublished(passed_, open + 1, seen, waited);
}

bool Team::serial(const std::function<void()>& fn) {
    barrier();
    if (rank() == 0) {
        try {
            fn();
        } catch (...) {
            fail(std::current_exception());
        }
    }
    barrier();
    return !halted_;
}

bool Team::regroup(int me, long& step, const std::function<void()>& changed) {
    // All threads that step meet: the team changes only here, between two barriers of them all
    // (or, from one thread, before it wakes the others and meets them).
    crowding_.stamp(me);
    const int before = size_;
    if (before > 1) allBarrier();
    if (me == 0) {
        size_ = crowding_.decide(before, threads_);
        if (size_ != before) changed();
        if (before == 1 && size_ > 1) crowding_.wake(step);
    }
    if (before > 1) allBarrier();  // the sleepers-to-be read size_ after it
    if (size_ > 1 && before == 1) {
        allBarrier();  // thread 0 meets the threads it woke
    } else if (me >= size_) {
        if (!crowding_.park(step)) return false;  // the run ended while it slept
        crowding_.stamp(me, true);
        allBarrier();
    }
    return true;
}

}  // namespace healdem
