#pragma once
// Fault-tolerant allocation of layer 1's body demand over the actuators that are left.
//
// Layer 1 asks for a body wrench: a heave force and pitch and roll moments, written in load
// pressure units as w = H p, with the corner geometry H = [1 1 1 1; lx; ly] (lx = +a front,
// -b rear; ly = -c right, +d left) and p the four load pressures [Pa] (fr, fl, rr, rl).
// Healthy, the cascade takes the minimum-norm right inverse H+ w and clips each corner. With an
// actuator lost (stuck spool, bypass) or derated (less supply), the allocator instead solves,
// over the corners that still take a share and within each one's limit |p_i| <= limit_i,
//   1. minimise the body-acceleration error || D (H p - w) ||^2, D = the weights given
//      (S diag(1/M, cos(theta)/Iyy, cos(phi)/Ixx): m/s^2 and rad/s^2 weigh alike);
//   2. among those, minimise || p ||^2 (the warp mode is left free, as H+ leaves it),
// with a lost corner's pressure fixed at what it still pushes (the measured pressure of a
// stuck spool, 0 for a bypass). Within the limits the wrench is reproduced exactly: any three
// corners of the car span the three body motions. Beyond them it is the closest wrench the
// limits allow. The problem is a box-constrained least squares in at most four variables:
// solved exactly by visiting every face of the box (3^4 = 81 at most), each a 3x3 or 4x4
// solve in fixed-size matrices. Allocates nothing, never throws.
#include <array>

#include "suspftc/model/state.hpp"

namespace suspftc {

using CornerGeometry = Eigen::Matrix<double, 3, 4>;  // H: rows heave, pitch, roll

struct AllocationProblem {
  // A corner that takes a share of the demand; false: lost, its pressure fixed below.
  std::array<bool, kNumCorners> shared = {true, true, true, true};
  Vector4 fixed_pressure_pa = Vector4::Zero();  // what a lost corner still pushes
  Vector4 limit_pa = Vector4::Zero();           // |p_i| <= limit_pa[i], each >= 0
};

struct AllocationResult {
  Vector4 pressure_pa = Vector4::Zero();  // the shared corners' demand and the fixed ones
  // True when H p = w (to rounding): the wrench is reproduced within the limits.
  bool exact = false;
  bool limited = false;  // some shared corner sits at its limit
};

// w: the wrench in pressure units (H p = w); weights: D's diagonal, > 0.
AllocationResult allocate_wrench(const CornerGeometry& geometry, const Vector3& weights,
                                 const Vector3& wrench, const AllocationProblem& problem);

}  // namespace suspftc
