// The one place that spells out Eigen types. Scalar is float (single precision
// throughout); batch matrices are row-major with one row per case (training) or
// per session path (generation), so a row is contiguous.
#ifndef STYLEMOTION_MODELS_MATH_EIGEN_TYPES_H_
#define STYLEMOTION_MODELS_MATH_EIGEN_TYPES_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stylemotion {

using Scalar = float;
using Matrix =
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
using RowVector = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;
using MatrixRef = Eigen::Map<Matrix>;
using ConstMatrixRef = Eigen::Map<const Matrix>;
using VectorRef = Eigen::Map<Vector>;
using ConstVectorRef = Eigen::Map<const Vector>;

// Skeleton geometry is done in double: forward kinematics over 30 bones must
// agree with the AMC to 1e-4 m, and it is not on the per-Gibbs-step hot path.
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using MatrixD =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_EIGEN_TYPES_H_
