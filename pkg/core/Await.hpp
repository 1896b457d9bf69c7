// Await: how a thread waits for another thread's progress (doc/threads.md): the halo slots a
// thread has packed (pkg/dem/ThreadPlan.hpp), the threads arrived at a barrier (Team).
#pragma once
#include <atomic>
#include <cstdint>

namespace healdem {

// Wait until `published` reaches `need` (seen: the last value read, which spares the other core's
// cache line); the seconds waited are added to `waited`. Spins a bounded while, then yields the
// core at every look (doc/performance.md "Tuning constants").
void awaitPublished(const std::atomic<std::uint64_t>& published, std::uint64_t need, std::uint64_t& seen,
                    double& waited);

}  // namespace healdem
