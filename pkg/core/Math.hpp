// Scalar and small-vector types used everywhere (YADE's names: Real, Vector3r).
#pragma once
#include <Eigen/Core>

// The contact kernels are small functions called per contact per step; the compiler's inlining
// budget runs out inside the effect-specialised loops, so they are forced inline.
#define HEALDEM_INLINE inline __attribute__((always_inline))

namespace healdem {

using Real = double;
using Vector3r = Eigen::Matrix<Real, 3, 1>;

constexpr Real kPi = 3.14159265358979323846;

inline Real sphereVolume(Real a) { return 4 * kPi / 3 * a * a * a; }

// a × b, forced inline: Eigen's cross() is an ordinary inline function, which the compiler
// leaves out of line once the pair loop has used its inlining budget (a call per pair, with
// the result through memory). The same products in the same order as Eigen's.
//
// Each component is taken into a register of its own first. Left to itself, the compiler reads
// (a1, a2) and (b2, b0)-like pairs as 16-byte loads straight from the contact geometry on the
// stack, which its producer had just written as 16 + 8 bytes: a load that spans two pending
// stores cannot be forwarded and waits for both to retire (doc/performance.md "Store forwarding").
HEALDEM_INLINE Vector3r cross(const Vector3r& a, const Vector3r& b) {
    Real a0 = a[0], a1 = a[1], a2 = a[2], b0 = b[0], b1 = b[1], b2 = b[2];
#if defined(__x86_64__)
    asm("" : "+x"(a0), "+x"(a1), "+x"(a2), "+x"(b0), "+x"(b1), "+x"(b2));
#endif
    return Vector3r(a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0);
}

}  // namespace healdem
