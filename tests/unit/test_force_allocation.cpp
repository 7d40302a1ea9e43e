// The fault-tolerant allocation of layer 1 (control/force_allocation.hpp): with a corner lost,
// the body wrench is reproduced exactly while the others' limits allow it, the limits hold
// when they do not, and the answer is the optimum of the box-constrained problem (checked
// against every feasible perturbation, not against numbers of its own).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "suspftc/control/force_allocation.hpp"
#include "suspftc/model/parameters.hpp"

namespace suspftc {
namespace {

struct Car {
  CornerGeometry h;
  Vector3 weights;  // S diag(1/M, 1/Iyy, 1/Ixx) at a level body
  double limit_pa;  // 0.9 Ps
};

Car car() {
  const PlantParams p;
  const VehicleParams& v = p.vehicle;
  Car c;
  c.h.row(0).setOnes();
  c.h.row(1) << v.cg_to_front_axle_m, v.cg_to_front_axle_m, -v.cg_to_rear_axle_m,
      -v.cg_to_rear_axle_m;
  c.h.row(2) << -v.cg_to_right_wheels_m, v.cg_to_left_wheels_m, -v.cg_to_right_wheels_m,
      v.cg_to_left_wheels_m;
  const double s = p.hydraulic.piston_area_m2;
  c.weights << s / v.sprung_mass_kg, s / v.pitch_inertia_kg_m2, s / v.roll_inertia_kg_m2;
  c.limit_pa = 0.9 * p.hydraulic.supply_pressure_pa;
  return c;
}

AllocationProblem without(int lost, double limit_pa) {
  AllocationProblem p;
  p.limit_pa = Vector4::Constant(limit_pa);
  if (lost >= 0) p.shared[lost] = false;
  return p;
}

double error(const Car& c, const Vector4& p, const Vector3& w) {
  return c.weights.cwiseProduct(c.h * p - w).squaredNorm();
}

TEST(ForceAllocation, AllFourWithinLimitsIsTheMinimumNormRightInverse) {
  const Car c = car();
  const Eigen::Matrix<double, 4, 3> pinv = c.h.transpose() * (c.h * c.h.transpose()).inverse();
  const Vector3 w(2e6, 1e6, -5e5);  // well within: |H+ w| < 0.9 Ps
  ASSERT_LT((pinv * w).cwiseAbs().maxCoeff(), c.limit_pa);
  const AllocationResult r = allocate_wrench(c.h, c.weights, w, without(-1, c.limit_pa));
  EXPECT_TRUE(r.exact);
  EXPECT_FALSE(r.limited);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.pressure_pa[i], (pinv * w)[i], 1e-6) << i;
}

TEST(ForceAllocation, OneCornerLostTheOthersReproduceTheWrenchExactly) {
  const Car c = car();
  std::mt19937_64 rng(18);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int lost = 0; lost < 4; ++lost) {
    for (int trial = 0; trial < 200; ++trial) {
      const Vector3 w(3e6 * u(rng), 3e6 * u(rng), 1.5e6 * u(rng));
      // The unique exact answer of the three others, by a solve of its own.
      Eigen::Matrix3d h3;
      int col = 0;
      std::array<int, 3> idx{};
      for (int i = 0; i < 4; ++i) {
        if (i == lost) continue;
        h3.col(col) = c.h.col(i);
        idx[col++] = i;
      }
      const Vector3 exact = h3.fullPivLu().solve(w);
      if (exact.cwiseAbs().maxCoeff() > c.limit_pa) continue;  // the other test's case
      const AllocationResult r = allocate_wrench(c.h, c.weights, w, without(lost, c.limit_pa));
      ++checked;
      EXPECT_TRUE(r.exact) << lost << " " << w.transpose();
      EXPECT_EQ(r.pressure_pa[lost], 0.0);
      // The wrench itself, to rounding of its size.
      EXPECT_LE((c.h * r.pressure_pa - w).norm(), 1e-9 * w.norm()) << lost;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.pressure_pa[idx[k]], exact[k], 1e-6 * c.limit_pa);
    }
  }
  EXPECT_GT(checked, 300);  // most random wrenches of that size fit
}

TEST(ForceAllocation, AStuckCornersForceIsPartOfTheWrench) {
  const Car c = car();
  AllocationProblem p = without(2, c.limit_pa);  // rr stuck, pushing with 4 MPa
  p.fixed_pressure_pa[2] = 4e6;
  const Vector3 w(1e6, -2e5, 3e5);
  const AllocationResult r = allocate_wrench(c.h, c.weights, w, p);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.pressure_pa[2], 4e6);
  EXPECT_LE((c.h * r.pressure_pa - w).norm(), 1e-9 * (w.norm() + 4e6));
}

TEST(ForceAllocation, BeyondTheLimitsEveryCornerStaysWithinAndNothingFeasibleDoesBetter) {
  const Car c = car();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int beyond = 0;
  for (int lost = -1; lost < 4; ++lost) {
    for (int trial = 0; trial < 60; ++trial) {
      const Vector3 w(2e7 * u(rng), 1e7 * u(rng), 6e6 * u(rng));
      AllocationProblem p = without(lost, c.limit_pa);
      // One derated corner among the others, as a supply loss makes it.
      const int derated = (lost + 2) % 4;
      p.limit_pa[derated] = 0.45 * c.limit_pa;
      const AllocationResult r = allocate_wrench(c.h, c.weights, w, p);
      for (int i = 0; i < 4; ++i) {
        if (!p.shared[i]) {
          EXPECT_EQ(r.pressure_pa[i], 0.0);
          continue;
        }
        EXPECT_LE(std::abs(r.pressure_pa[i]), p.limit_pa[i]) << i;
      }
      if (r.exact) continue;
      ++beyond;
      EXPECT_TRUE(r.limited);
      // Optimality: no feasible point nearby, along any corner or pair of corners, has a
      // smaller body-acceleration error.
      const double e0 = error(c, r.pressure_pa, w);
      for (int trial2 = 0; trial2 < 400; ++trial2) {
        Vector4 q = r.pressure_pa;
        const double step = c.limit_pa * std::pow(10.0, -1.0 - 4.0 * (0.5 + 0.5 * u(rng)));
        for (int i = 0; i < 4; ++i) {
          if (!p.shared[i]) continue;
          q[i] = std::clamp(q[i] + step * u(rng), -p.limit_pa[i], p.limit_pa[i]);
        }
        EXPECT_GE(error(c, q, w), e0 * (1.0 - 1e-9)) << "lost " << lost << " w " << w.transpose();
      }
    }
  }
  EXPECT_GT(beyond, 100);  // the wrenches were chosen large: most cannot be met
}

TEST(ForceAllocation, AnExactAnswerWithinADeratedLimitIsFoundThroughTheWarpMode) {
  // All four corners, one derated below what the minimum-norm answer asks of it: the warp
  // mode (H's null space) still gives an exact answer within every limit, and it is found.
  const Car c = car();
  const Eigen::Matrix<double, 4, 3> pinv = c.h.transpose() * (c.h * c.h.transpose()).inverse();
  const Vector3 w(4e6, 0.0, 0.0);  // pure heave: 1 MPa per corner minimum-norm
  AllocationProblem p = without(-1, c.limit_pa);
  p.limit_pa[3] = 0.5e6;
  ASSERT_GT(std::abs((pinv * w)[3]), p.limit_pa[3]);
  const AllocationResult r = allocate_wrench(c.h, c.weights, w, p);
  EXPECT_TRUE(r.exact);
  EXPECT_LE((c.h * r.pressure_pa - w).norm(), 1e-9 * w.norm());
  EXPECT_LE(std::abs(r.pressure_pa[3]), p.limit_pa[3]);
}

TEST(ForceAllocation, ZeroLimitsDemandNothing) {
  const Car c = car();
  AllocationProblem p = without(0, 0.0);
  const AllocationResult r = allocate_wrench(c.h, c.weights, Vector3(1e6, 1e6, 1e6), p);
  EXPECT_EQ(r.pressure_pa, Vector4::Zero());
  EXPECT_FALSE(r.exact);
}

}  // namespace
}  // namespace suspftc
