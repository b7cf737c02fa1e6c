#include "dynoflow/tracking/object_state.h"

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

namespace dynoflow::tracking {
namespace {

using geometry::SE3d;
using geometry::SO3d;

constexpr TimeNs kDt = 100'000'000;  // 10 Hz

// A car driving a circle in the world (y down): 10 m/s along its heading, yaw rate 0.3 rad/s about y.
Vector6d CircleTwist() {
  Vector6d xi;
  xi << 10.0, 0.0, 0.0, 0.0, 0.3, 0.0;
  return xi;
}
SE3d CirclePose(int k) {
  const SE3d T0(SO3d::Exp(Eigen::Vector3d(0, 0.4, 0)), Eigen::Vector3d(5, 0.8, 20));
  return T0 * SE3d::Exp(CircleTwist() * NsToSeconds(k * kDt));
}

TEST(ObjectStateTest, ExtrapolateMovesAlongTheScrew) {
  ObjectState s;
  s.t_ns = 0;
  s.T_w_o = SE3d(SO3d::Identity(), Eigen::Vector3d(1, 2, 3));
  s.v_w = Eigen::Vector3d(2, 0, 0);
  const ObjectState straight = Extrapolate(s, 1'500'000'000);
  EXPECT_LT((straight.T_w_o.translation() - Eigen::Vector3d(4, 2, 3)).norm(), 1e-12);
  EXPECT_EQ(straight.t_ns, 1'500'000'000);

  // Quarter circle: speed v, yaw rate w about y for pi / (2 w) seconds ends at radius v / w to the side.
  const double v = 5.0, w = 0.5;
  s.T_w_o = SE3d();
  s.v_w = Eigen::Vector3d(v, 0, 0);
  s.omega_w = Eigen::Vector3d(0, w, 0);
  const ObjectState turned = Extrapolate(s, SecondsToNs(M_PI / (2 * w)));
  const double r = v / w;
  // Exp(w t e_y) maps x to (cos, 0, -sin): the path bends towards -z.
  EXPECT_LT((turned.T_w_o.translation() - Eigen::Vector3d(r, 0, -r)).norm(), 1e-6);
  EXPECT_LT((turned.v_w - Eigen::Vector3d(0, 0, -v)).norm(), 1e-6);
  EXPECT_LT((turned.omega_w - s.omega_w).norm(), 1e-12);
}

TEST(ObjectStateTest, FilterRecoversConstantTwistFromExactPoses) {
  ObjectMotionFilterOptions options;
  options.pose_sigma_m = 1e-3;
  options.pose_sigma_rad = 1e-4;
  ObjectMotionFilter filter(options);
  for (int k = 0; k < 30; ++k) filter.Update(CirclePose(k), k * kDt);
  EXPECT_LT((filter.twist_o() - CircleTwist()).norm(), 2e-3);
  const Eigen::Matrix3d R = CirclePose(29).rotationMatrix();
  EXPECT_LT((filter.LinearVelocityWorld() - R * Eigen::Vector3d(10, 0, 0)).norm(), 2e-3);
  EXPECT_LT((filter.AngularVelocityWorld() - Eigen::Vector3d(0, 0.3, 0)).norm(), 1e-4);
  // The prediction one second ahead lands on the circle.
  EXPECT_LT((filter.PredictPose(39 * kDt).translation() - CirclePose(39).translation()).norm(), 0.01);
}

TEST(ObjectStateTest, FilterReducesPoseNoiseAndGivesVelocity) {
  ObjectMotionFilterOptions options;
  options.pose_sigma_m = 0.2;
  options.pose_sigma_rad = 0.03;
  // The object moves at constant velocity: little process noise.
  options.linear_accel_sigma = 0.5;
  options.angular_accel_sigma = 0.1;
  ObjectMotionFilter filter(options);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  double raw_sq = 0, filtered_sq = 0, raw_rot_sq = 0, filtered_rot_sq = 0;
  int count = 0;
  ObjectState state;
  for (int k = 0; k < 80; ++k) {
    Vector6d noise;
    noise << 0.2 * n(rng), 0.2 * n(rng), 0.2 * n(rng), 0.03 * n(rng), 0.03 * n(rng), 0.03 * n(rng);
    const SE3d measured = CirclePose(k) * SE3d::Exp(noise);
    filter.Update(measured, k * kDt);
    if (k >= 20) {  // after convergence
      raw_sq += (measured.translation() - CirclePose(k).translation()).squaredNorm();
      filtered_sq += (filter.T_w_o().translation() - CirclePose(k).translation()).squaredNorm();
      raw_rot_sq += (measured.so3().inverse() * CirclePose(k).so3()).Log().squaredNorm();
      filtered_rot_sq += (filter.T_w_o().so3().inverse() * CirclePose(k).so3()).Log().squaredNorm();
      ++count;
    }
  }
  const double raw = std::sqrt(raw_sq / count), filtered = std::sqrt(filtered_sq / count);
  EXPECT_NEAR(raw, 0.2 * std::sqrt(3.0), 0.1);
  EXPECT_LT(filtered, 0.6 * raw);
  EXPECT_LT(filtered_rot_sq, 0.5 * raw_rot_sq);
  filter.WriteTo(&state);
  EXPECT_EQ(state.t_ns, 79 * kDt);
  const Eigen::Vector3d v_true = CirclePose(79).rotationMatrix() * Eigen::Vector3d(10, 0, 0);
  EXPECT_LT((state.v_w - v_true).norm(), 0.5);  // 5 % of the speed
  EXPECT_NEAR(state.omega_w.y(), 0.3, 0.05);
  // The covariance stays symmetric and positive definite.
  EXPECT_LT((filter.covariance() - filter.covariance().transpose()).norm(), 1e-9);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix12d>(filter.covariance()).eigenvalues().minCoeff(), 0.0);
}

// The innovation of a pose on the constant-velocity prediction is small; a 60-degree jump is far outside
// the 99.9 % gate of the estimator (22.46), and asking does not change the filter.
TEST(ObjectStateTest, InnovationOfAJumpIsLargeAndOfThePredictionSmall) {
  ObjectMotionFilter filter;
  EXPECT_EQ(filter.InnovationChi2(CirclePose(0), 0), 0.0);
  for (int k = 0; k < 10; ++k) filter.Update(CirclePose(k), k * kDt);
  const Matrix12d P = filter.covariance();
  EXPECT_LT(filter.InnovationChi2(CirclePose(10), 10 * kDt), 1.0);
  const SE3d jump = CirclePose(10) * SE3d::Exp((Vector6d() << 0, 0, 0, 0, M_PI / 3, 0).finished());
  EXPECT_GT(filter.InnovationChi2(jump, 10 * kDt), 100.0);
  EXPECT_EQ(filter.t_ns(), 9 * kDt);
  EXPECT_EQ((filter.covariance() - P).norm(), 0.0);
}

TEST(ObjectStateTest, OptionsValidate) {
  EXPECT_TRUE(ObjectMotionFilterOptions{}.Validate().ok());
  ObjectMotionFilterOptions bad;
  bad.pose_sigma_rad = 0;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace dynoflow::tracking
