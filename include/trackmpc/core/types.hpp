#pragma once
// Eigen aliases used throughout trackmpc.
#include <Eigen/Core>

namespace trackmpc {

using Index = Eigen::Index;
using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;

/// Read-only views: accept any dense Eigen expression without a copy where possible.
using VectorCRef = Eigen::Ref<const Vector>;
using MatrixCRef = Eigen::Ref<const Matrix>;
/// Writable views, for outputs of real-time functions (the caller owns the storage).
using VectorRef = Eigen::Ref<Vector>;
using MatrixRef = Eigen::Ref<Matrix>;

}  // namespace trackmpc
