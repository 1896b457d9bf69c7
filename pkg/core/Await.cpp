#include "Await.hpp"

#include <thread>

#include <omp.h>

namespace healdem {

namespace {
// Tuning (doc/performance.md "Tuning constants"): a waiting thread spins kSpins pause
// instructions (a few µs) before it yields the core at every look.
constexpr int kSpins = 2000;
}  // namespace

void awaitPublished(const std::atomic<std::uint64_t>& published, std::uint64_t need, std::uint64_t& seen,
                    double& waited) {
    seen = published.load(std::memory_order_acquire);
    if (seen >= need) return;
    const double t0 = omp_get_wtime();
    for (int spins = 0; seen < need; ++spins) {
        if (spins < kSpins) {
#if defined(__x86_64__) || defined(__i386__)
            __builtin_ia32_pause();
#endif
        } else {
            std::this_thread::yield();
        }
        seen = published.load(std::memory_order_acquire);
    }
    waited += omp_get_wtime() - t0;
}

}  // namespace healdem
