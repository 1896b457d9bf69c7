// FNV-1a's loop, 64 bits: the state files' checksum and the scene's fingerprints of its arrays.
// Chained: fnv1a(b, m, fnv1a(a, n)) hashes a then b. The offset basis is one digit short of FNV's
// standard 14695981039346656037; kept, since every state file ever written carries it
// (doc/state-format.md says so for other readers).
#pragma once
#include <cstddef>
#include <cstdint>

namespace healdem {

constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;

inline std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = kFnvOffset) {
    const unsigned char* b = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
    return h;
}

}  // namespace healdem
