#include "dynoflow/optimization/cost_functions.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/sized_cost_function.h>
#include <gtest/gtest.h>

#include "dynoflow/optimization/camera_model.h"
#include "dynoflow/optimization/jacobian_check_test.h"
#include "tests/support/kitti_rig.h"

namespace dynoflow::optimization {
namespace {

using geometry::SE3d;

Intrinsics KittiLike() { return {718.856, 718.856, 607.193, 185.216}; }
Intrinsics RightLike() { return {720.5, 719.2, 612.0, 180.4}; }

SE3d TestPose() {
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.4, -0.2, 1.3, 0.1, -0.25, 0.05;
  return SE3d::Exp(xi);
}

// A world point in front of the TestPose() camera (and of a right camera 0.5 m to its right).
Eigen::Vector3d TestPoint() { return TestPose() * Eigen::Vector3d(0.7, -0.4, 6.0); }

struct Blocks {
  std::array<double, geometry::kSE3ParamSize> pose;
  Eigen::Vector3d p_w;
};

Blocks MakeBlocks() {
  Blocks b;
  geometry::SE3ToParams(TestPose(), b.pose.data());
  b.p_w = TestPoint();
  return b;
}

using test::JacobiansMatch;

// Blocks (pose [, point]).
::testing::AssertionResult JacobiansMatch(const ceres::CostFunction& cost, Blocks& blocks, bool with_point) {
  static const geometry::SE3Manifold se3;
  std::vector<const ceres::Manifold*> manifolds = {&se3};
  std::vector<const double*> params = {blocks.pose.data()};
  if (with_point) {
    manifolds.push_back(nullptr);
    params.push_back(blocks.p_w.data());
  }
  return JacobiansMatch(cost, params, manifolds);
}

Eigen::Vector2d ProjectLeft(const Intrinsics& K, const Eigen::Vector3d& p_c) {
  return {K.fx * p_c.x() / p_c.z() + K.cx, K.fy * p_c.y() / p_c.z() + K.cy};
}

TEST(CostFunctionsTest, MonoJacobiansMatchNumeric) {
  Blocks b = MakeBlocks();
  const std::unique_ptr<ceres::CostFunction> cost(
      ReprojectionError::Create(KittiLike(), Eigen::Vector2d(600.0, 170.0)));
  EXPECT_TRUE(JacobiansMatch(*cost, b, true));
}

TEST(CostFunctionsTest, RectifiedStereoJacobiansMatchNumeric) {
  Blocks b = MakeBlocks();
  const std::unique_ptr<ceres::CostFunction> cost(RectifiedStereoReprojectionError::Create(
      KittiLike(), RightLike(), 0.54, Eigen::Vector3d(600.0, 170.0, 540.0)));
  EXPECT_TRUE(JacobiansMatch(*cost, b, true));
}

TEST(CostFunctionsTest, GeneralStereoJacobiansMatchNumeric) {
  Blocks b = MakeBlocks();
  Eigen::Matrix<double, 6, 1> xi;
  xi << -0.11, 0.002, 0.001, 0.01, -0.02, 0.005;
  const std::unique_ptr<ceres::CostFunction> cost(StereoReprojectionError::Create(
      KittiLike(), RightLike(), SE3d::Exp(xi), Eigen::Vector4d(600.0, 170.0, 540.0, 171.0)));
  EXPECT_TRUE(JacobiansMatch(*cost, b, true));
}

TEST(CostFunctionsTest, PoseOnlyJacobiansMatchNumeric) {
  Blocks b = MakeBlocks();
  const Eigen::Vector3d p_w = TestPoint();
  const std::unique_ptr<ceres::CostFunction> mono(PoseOnlyError<ReprojectionError>::Create(
      ReprojectionError(KittiLike(), Eigen::Vector2d(610.0, 180.0)), p_w));
  EXPECT_TRUE(JacobiansMatch(*mono, b, false));
  const std::unique_ptr<ceres::CostFunction> rectified(PoseOnlyError<RectifiedStereoReprojectionError>::Create(
      RectifiedStereoReprojectionError(KittiLike(), KittiLike(), 0.54, Eigen::Vector3d(610.0, 180.0, 550.0)),
      p_w));
  EXPECT_TRUE(JacobiansMatch(*rectified, b, false));
  const std::unique_ptr<ceres::CostFunction> general(PoseOnlyError<StereoReprojectionError>::Create(
      StereoReprojectionError(KittiLike(), RightLike(), SE3d(Eigen::Quaterniond::Identity(),
                                                              Eigen::Vector3d(-0.54, 0.0, 0.0)),
                              Eigen::Vector4d(610.0, 180.0, 550.0, 181.0)),
      p_w));
  EXPECT_TRUE(JacobiansMatch(*general, b, false));
}

TEST(CostFunctionsTest, RectifiedStereoCxOffsetJacobiansMatchNumeric) {
  Blocks b = MakeBlocks();
  const geometry::SE3Manifold se3;
  const double delta[1] = {0.8};
  const RectifiedStereoReprojectionError stereo(KittiLike(), RightLike(), 0.54, Eigen::Vector3d(600.0, 170.0, 540.0));
  const std::unique_ptr<ceres::CostFunction> cost(RectifiedStereoCxOffsetError::Create(stereo));
  ASSERT_EQ(cost->parameter_block_sizes(), (std::vector<int32_t>{7, 3, 1}));
  EXPECT_TRUE(JacobiansMatch(*cost, {b.pose.data(), b.p_w.data(), delta}, {&se3, nullptr, nullptr}));
  const std::unique_ptr<ceres::CostFunction> pose_only(
      PoseOnlyError<RectifiedStereoCxOffsetError, kStereoCxOffsetParamSize>::Create(
          RectifiedStereoCxOffsetError(stereo), TestPoint()));
  ASSERT_EQ(pose_only->parameter_block_sizes(), (std::vector<int32_t>{7, 1}));
  EXPECT_TRUE(JacobiansMatch(*pose_only, {b.pose.data(), delta}, {&se3, nullptr}));
}

// The offset moves only the right u, one to one: d(du_r)/d(delta) = 1, the left residuals do not depend
// on it.
TEST(CostFunctionsTest, RectifiedStereoCxOffsetShiftsOnlyTheRightU) {
  Blocks b = MakeBlocks();
  const double baseline = 0.54;
  const Eigen::Vector3d p_c = TestPose().inverse() * b.p_w;
  const Eigen::Vector2d uv = ProjectLeft(KittiLike(), p_c);
  const double true_delta = 1.2;
  // Observed through a right camera whose principal point is really cx_r + 1.2 px.
  Intrinsics right_true = RightLike();
  right_true.cx += true_delta;
  const double u_r = ProjectLeft(right_true, p_c - Eigen::Vector3d(baseline, 0, 0)).x();
  const RectifiedStereoCxOffsetError cost(
      RectifiedStereoReprojectionError(KittiLike(), RightLike(), baseline, Eigen::Vector3d(uv.x(), uv.y(), u_r)));
  std::array<double, 3> r{};
  double delta[1] = {true_delta};
  ASSERT_TRUE(cost(b.pose.data(), b.p_w.data(), delta, r.data()));
  for (double v : r) EXPECT_NEAR(v, 0.0, 1e-9);
  // Without the offset the right residual is the offset itself, as the plain rectified cost sees it.
  delta[0] = 0.0;
  ASSERT_TRUE(cost(b.pose.data(), b.p_w.data(), delta, r.data()));
  EXPECT_NEAR(r[2], -true_delta, 1e-9);
  std::array<double, 3> r_plain{};
  const RectifiedStereoReprojectionError plain(KittiLike(), RightLike(), baseline, Eigen::Vector3d(uv.x(), uv.y(), u_r));
  ASSERT_TRUE(plain(b.pose.data(), b.p_w.data(), r_plain.data()));
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(r[k], r_plain[k]);

  const std::unique_ptr<ceres::CostFunction> autodiff(RectifiedStereoCxOffsetError::Create(
      RectifiedStereoReprojectionError(KittiLike(), RightLike(), baseline, Eigen::Vector3d(uv.x(), uv.y(), u_r))));
  const double* params[] = {b.pose.data(), b.p_w.data(), delta};
  std::array<double, 3 * 7> J_pose{};
  std::array<double, 3 * 3> J_point{};
  std::array<double, 3> J_delta{};
  double* jacobians[] = {J_pose.data(), J_point.data(), J_delta.data()};
  ASSERT_TRUE(autodiff->Evaluate(params, r.data(), jacobians));
  EXPECT_EQ(J_delta[0], 0.0);
  EXPECT_EQ(J_delta[1], 0.0);
  EXPECT_EQ(J_delta[2], 1.0);
}

// The check above must be able to fail: a cost whose Jacobian is off by 1 % is rejected.
class WrongJacobianCost final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  explicit WrongJacobianCost(std::unique_ptr<ceres::CostFunction> inner) : inner_(std::move(inner)) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    if (jacobians != nullptr && jacobians[1] != nullptr) jacobians[1][0] *= 1.01;
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
};

TEST(CostFunctionsTest, GradientCheckDetectsWrongJacobian) {
  Blocks b = MakeBlocks();
  const WrongJacobianCost cost(
      std::unique_ptr<ceres::CostFunction>(ReprojectionError::Create(KittiLike(), Eigen::Vector2d(600.0, 170.0))));
  EXPECT_FALSE(JacobiansMatch(cost, b, true));
}

TEST(CostFunctionsTest, ResidualsVanishAtTheTrueProjection) {
  Blocks b = MakeBlocks();
  const Eigen::Vector3d p_c = TestPose().inverse() * b.p_w;
  const double baseline = 0.54;
  const Eigen::Vector2d uv = ProjectLeft(KittiLike(), p_c);
  const Eigen::Vector2d uv_r = ProjectLeft(RightLike(), p_c - Eigen::Vector3d(baseline, 0, 0));

  std::array<double, 4> r{};
  ASSERT_TRUE(ReprojectionError(KittiLike(), uv)(b.pose.data(), b.p_w.data(), r.data()));
  EXPECT_NEAR(r[0], 0.0, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  ASSERT_TRUE(RectifiedStereoReprojectionError(KittiLike(), RightLike(), baseline,
                                               Eigen::Vector3d(uv.x(), uv.y(), uv_r.x()))(
      b.pose.data(), b.p_w.data(), r.data()));
  EXPECT_NEAR(r[2], 0.0, 1e-9);
  const SE3d T_r_l(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-baseline, 0, 0));
  ASSERT_TRUE(StereoReprojectionError(KittiLike(), RightLike(), T_r_l,
                                      Eigen::Vector4d(uv.x(), uv.y(), uv_r.x(), uv_r.y()))(
      b.pose.data(), b.p_w.data(), r.data()));
  for (double v : r) EXPECT_NEAR(v, 0.0, 1e-9);
  // 1 px off in u shows up as 1 px of residual.
  ASSERT_TRUE(ReprojectionError(KittiLike(), uv + Eigen::Vector2d(1.0, 0.0))(b.pose.data(), b.p_w.data(), r.data()));
  EXPECT_NEAR(r[0], -1.0, 1e-9);
}

TEST(CostFunctionsTest, PointBehindTheCameraFailsEvaluation) {
  Blocks b = MakeBlocks();
  b.p_w = TestPose() * Eigen::Vector3d(0.1, 0.1, -2.0);
  std::array<double, 2> r{};
  EXPECT_FALSE(ReprojectionError(KittiLike(), Eigen::Vector2d(600, 170))(b.pose.data(), b.p_w.data(), r.data()));
}

TEST(CameraModelTest, VirtualStereoRightUEncodesDepth) {
  geometry::PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 525.0;
  cam.cx = 319.5;
  cam.cy = 239.5;
  const CameraModel model = CameraModel::VirtualStereo(cam, 0.08);
  ASSERT_EQ(model.kind, CameraModel::Kind::kRectifiedStereo);
  // u - fx b / z.
  EXPECT_NEAR(model.RightU(400.0, 2.0), 400.0 - 525.0 * 0.08 / 2.0, 1e-9);

  const SE3d T_w_c = TestPose();
  const Eigen::Vector3d p_c(0.3, -0.2, 2.0);
  const Eigen::Vector2d uv = ProjectLeft(Intrinsics::From(cam), p_c);
  Observation obs{uv, Eigen::Vector2d(model.RightU(uv.x(), p_c.z()), uv.y())};
  ReprojectionErrors e = ComputeReprojectionErrors(model, T_w_c, T_w_c * p_c, obs);
  EXPECT_TRUE(e.in_front);
  EXPECT_NEAR(e.Max(), 0.0, 1e-9);
  // A depth 10 % too large moves only the right observation.
  e = ComputeReprojectionErrors(model, T_w_c, T_w_c * (p_c * 1.1), obs);
  EXPECT_NEAR(e.left_px, 0.0, 1e-9);
  EXPECT_GT(e.right_px, 1.0);
}

// A constant offset in the model and the offset block give the same errors; only the right u moves.
TEST(CameraModelTest, RightCxOffsetMovesTheRightObservationOnly) {
  const CameraModel model = CameraModel::Stereo(dynoflow::test::KittiRig());
  const CameraModel shifted = model.WithRightCxOffset(0.7);
  EXPECT_DOUBLE_EQ(shifted.right.cx, model.right.cx + 0.7);
  EXPECT_DOUBLE_EQ(shifted.left.cx, model.left.cx);

  const SE3d T_w_c = TestPose();
  const Eigen::Vector3d p_c(0.3, -0.2, 12.0);
  const Eigen::Vector2d uv = ProjectLeft(model.left, p_c);
  const Observation obs{uv, Eigen::Vector2d(model.RightU(uv.x(), p_c.z()), uv.y())};
  ASSERT_TRUE(UsesStereoCxOffset(model, obs));
  EXPECT_FALSE(UsesStereoCxOffset(model, Observation{uv, std::nullopt}));
  EXPECT_FALSE(UsesStereoCxOffset(CameraModel::Mono(dynoflow::test::KittiRig().left), obs));
  ReprojectionErrors e = ComputeReprojectionErrors(shifted, T_w_c, T_w_c * p_c, obs);
  EXPECT_NEAR(e.left_px, 0.0, 1e-9);
  EXPECT_NEAR(e.right_px, 0.7, 1e-9);

  const std::unique_ptr<ceres::CostFunction> constant(CreateReprojectionCost(shifted, obs));
  const std::unique_ptr<ceres::CostFunction> estimated(CreateCxOffsetReprojectionCost(model, obs));
  std::array<double, geometry::kSE3ParamSize> pose{};
  geometry::SE3ToParams(T_w_c, pose.data());
  const Eigen::Vector3d p_w = T_w_c * p_c;
  const double delta[1] = {0.7};
  const double* params_constant[] = {pose.data(), p_w.data()};
  const double* params_estimated[] = {pose.data(), p_w.data(), delta};
  std::array<double, 3> r_constant{}, r_estimated{};
  ASSERT_TRUE(constant->Evaluate(params_constant, r_constant.data(), nullptr));
  ASSERT_TRUE(estimated->Evaluate(params_estimated, r_estimated.data(), nullptr));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r_constant[k], r_estimated[k], 1e-12);
  EXPECT_NEAR(r_estimated[2], 0.7, 1e-9);
}

TEST(CameraModelTest, StereoKindFollowsTheRig) {
  geometry::StereoRig rig;
  rig.left.fx = rig.left.fy = rig.right.fx = rig.right.fy = 500.0;
  rig.T_l_r = SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.12, 0, 0));
  CameraModel model = CameraModel::Stereo(rig);
  EXPECT_EQ(model.kind, CameraModel::Kind::kRectifiedStereo);
  EXPECT_DOUBLE_EQ(model.baseline_m, 0.12);
  rig.T_l_r = SE3d(geometry::SO3d::Exp(Eigen::Vector3d(0.0, 0.02, 0.0)), Eigen::Vector3d(0.11, 0.001, 0));
  model = CameraModel::Stereo(rig);
  EXPECT_EQ(model.kind, CameraModel::Kind::kStereo);
  EXPECT_TRUE((model.T_r_l * rig.T_l_r).Log().norm() < 1e-12);
}

}  // namespace
}  // namespace dynoflow::optimization
