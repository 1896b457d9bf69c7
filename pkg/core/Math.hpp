// Scalar and small-vector types used everywhere (YADE's names: Real, Vector3r).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

// The contact kernels are small functions called per contact per step; the compiler's inlining
// budget runs out inside the effect-specialised loops, so they are forced inline.
#define HEALDEM_INLINE inline __attribute__((always_inline))

namespace healdem {

using Real = double;
using Vector3r = Eigen::Matrix<Real, 3, 1>;

constexpr Real kPi = 3.14159265358979323846;

inline Real sphereVolume(Real a) { return 4 * kPi / 3 * a * a * a; }

}  // namespace healdem
