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
HEALDEM_INLINE Vector3r cross(const Vector3r& a, const Vector3r& b) {
    return Vector3r(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}

}  // namespace healdem
