#include "suspftc/control/force_allocation.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

namespace suspftc {
namespace {

enum class Bound : int { kFree = 0, kLower = 1, kUpper = 2 };

// The best point on the affine hull of one face of the box: the shared corners in `free` vary,
// the others sit where p says. Exactly determined or underdetermined (3 or 4 free): the
// minimum-norm exact solution; overdetermined (0-2 free): the weighted least squares.
// Returns false when the face's system cannot be solved (it always can: any 1-3 corners of a
// rectangle give independent columns; kept as a guard).
bool solve_face(const CornerGeometry& h, const Vector3& weights, const Vector3& wrench,
                const std::array<bool, kNumCorners>& free, int num_free, Vector4& p) {
  Vector3 r = wrench;
  for (int i = 0; i < kNumCorners; ++i) {
    if (!free[i]) r -= h.col(i) * p[i];
  }
  if (num_free == 0) return true;
  CornerGeometry hf = h;
  for (int i = 0; i < kNumCorners; ++i) {
    if (!free[i]) hf.col(i).setZero();
  }
  if (num_free >= 3) {
    // H_F^T (H_F H_F^T)^-1 r: the weights do not matter for an exact solution.
    const Eigen::Matrix3d m = hf * hf.transpose();
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(m);
    if (ldlt.info() != Eigen::Success) return false;
    const Vector4 x = hf.transpose() * ldlt.solve(r);
    for (int i = 0; i < kNumCorners; ++i) {
      if (free[i]) p[i] = x[i];
    }
    return x.allFinite();
  }
  // (A^T A) x = A^T D r with A = D H_F; the fixed corners' rows and columns are made the
  // identity so that the 4x4 system stays regular.
  const CornerGeometry a = weights.asDiagonal() * hf;
  Eigen::Matrix4d n = a.transpose() * a;
  const Vector4 rhs = a.transpose() * weights.cwiseProduct(r);
  for (int i = 0; i < kNumCorners; ++i) {
    if (!free[i]) {
      n.row(i).setZero();
      n.col(i).setZero();
      n(i, i) = 1.0;
    }
  }
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(n);
  if (ldlt.info() != Eigen::Success) return false;
  const Vector4 x = ldlt.solve(rhs);
  for (int i = 0; i < kNumCorners; ++i) {
    if (free[i]) p[i] = x[i];
  }
  return x.allFinite();
}

}  // namespace

AllocationResult allocate_wrench(const CornerGeometry& h, const Vector3& weights,
                                 const Vector3& wrench, const AllocationProblem& problem) {
  int shared_index[kNumCorners];
  int num_shared = 0;
  Vector4 base = Vector4::Zero();
  for (int i = 0; i < kNumCorners; ++i) {
    if (problem.shared[i]) {
      shared_index[num_shared++] = i;
    } else {
      base[i] = problem.fixed_pressure_pa[i];
    }
  }
  // Relative tolerances: a point is within its limits to rounding, an error is zero to
  // rounding of the wrench's own size.
  const double error_scale = weights.cwiseProduct(wrench).squaredNorm() +
                             weights.cwiseProduct(h * base).squaredNorm() + 1e-300;
  const double error_tol = 1e-20 * error_scale;

  AllocationResult best;
  double best_error = std::numeric_limits<double>::infinity();
  double best_norm = std::numeric_limits<double>::infinity();
  bool best_limited = false;

  // Faces in the order of a base-3 counter over the shared corners: face 0 (all free) first,
  // the unconstrained minimum-norm solution, which is the answer whenever it fits.
  int faces = 1;
  for (int k = 0; k < num_shared; ++k) faces *= 3;
  for (int face = 0; face < faces; ++face) {
    std::array<bool, kNumCorners> free{};
    Vector4 p = base;
    int num_free = 0;
    bool any_bound = false;
    int code = face;
    for (int k = 0; k < num_shared; ++k) {
      const int i = shared_index[k];
      const auto b = static_cast<Bound>(code % 3);
      code /= 3;
      if (b == Bound::kFree) {
        free[i] = true;
        ++num_free;
      } else {
        p[i] = b == Bound::kUpper ? problem.limit_pa[i] : -problem.limit_pa[i];
        any_bound = true;
      }
    }
    if (!solve_face(h, weights, wrench, free, num_free, p)) continue;
    bool feasible = true;
    for (int k = 0; k < num_shared && feasible; ++k) {
      const int i = shared_index[k];
      const double lim = problem.limit_pa[i];
      feasible = std::abs(p[i]) <= lim * (1.0 + 1e-12) + 1e-9;
    }
    if (!feasible) continue;
    const double error = weights.cwiseProduct(h * p - wrench).squaredNorm();
    double norm = 0.0;
    for (int k = 0; k < num_shared; ++k) norm += p[shared_index[k]] * p[shared_index[k]];
    const bool better =
        error < best_error - error_tol || (error <= best_error + error_tol && norm < best_norm);
    if (better) {
      best_error = error;
      best_norm = norm;
      best.pressure_pa = p;
      best_limited = any_bound;
    }
    // The all-free face fits: the unconstrained optimum (the exact minimum-norm answer, or
    // the unique least-squares one) lies in the box, and nothing in the box can beat it.
    if (face == 0) break;
  }
  if (!std::isfinite(best_error)) {
    // Nothing fitted (it cannot happen: the all-bound corners of the box always do); demand
    // nothing rather than something outside the limits.
    best.pressure_pa = base;
    best_error = weights.cwiseProduct(h * base - wrench).squaredNorm();
  }
  // Bounded corners: clip to the limit to the last bit (the feasibility test allows rounding).
  for (int k = 0; k < num_shared; ++k) {
    const int i = shared_index[k];
    best.pressure_pa[i] =
        std::clamp(best.pressure_pa[i], -problem.limit_pa[i], problem.limit_pa[i]);
  }
  best.exact = best_error <= error_tol;
  best.limited = best_limited;
  return best;
}

}  // namespace suspftc
