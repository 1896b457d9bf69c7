// Scalar and small-vector types used everywhere (YADE's names: Real, Vector3r).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace healdem {

using Real = double;
using Vector3r = Eigen::Matrix<Real, 3, 1>;

}  // namespace healdem
