#include "dynoflow/optimization/dynamic_costs.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/sized_cost_function.h>
#include <gtest/gtest.h>

#include "dynoflow/optimization/jacobian_check_test.h"

namespace dynoflow::optimization {
namespace {

using geometry::SE3d;
using Pose = std::array<double, geometry::kSE3ParamSize>;

Intrinsics KittiLike() { return {718.856, 718.856, 607.193, 185.216}; }
Intrinsics RightLike() { return {720.5, 719.2, 612.0, 180.4}; }
constexpr double kBaseline = 0.54;
constexpr int kTrials = 5;  // random configurations per Jacobian check

Pose Params(const SE3d& T) {
  Pose p;
  geometry::SE3ToParams(T, p.data());
  return p;
}

// A random pose with rotations up to about 1 rad and translations of a few metres.
SE3d RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> rot(-0.6, 0.6);
  std::uniform_real_distribution<double> trans(-3.0, 3.0);
  Eigen::Matrix<double, 6, 1> xi;
  for (int k = 0; k < 3; ++k) xi[k] = trans(rng);
  for (int k = 3; k < 6; ++k) xi[k] = rot(rng);
  return SE3d::Exp(xi);
}

Eigen::Vector2d Project(const Intrinsics& K, const Eigen::Vector3d& p_c) {
  return {K.fx * p_c.x() / p_c.z() + K.cx, K.fy * p_c.y() / p_c.z() + K.cy};
}

// A camera, an object and a point of the object, all at random poses, with the point in front of the
// camera (and of a right camera kBaseline to its right).
struct ObjectScene {
  SE3d T_w_c;
  SE3d T_w_o;
  Eigen::Vector3d p_o;
  Pose pose_w_c;
  Pose pose_w_o;

  Eigen::Vector3d PointInCamera() const { return T_w_c.inverse() * T_w_o * p_o; }
};

ObjectScene RandomObjectScene(std::mt19937& rng) {
  std::uniform_real_distribution<double> lateral(-2.0, 2.0);
  std::uniform_real_distribution<double> depth(4.0, 20.0);
  ObjectScene s;
  s.T_w_c = RandomPose(rng);
  s.T_w_o = RandomPose(rng);
  const Eigen::Vector3d p_c(lateral(rng), 0.5 * lateral(rng), depth(rng));
  s.p_o = s.T_w_o.inverse() * (s.T_w_c * p_c);
  s.pose_w_c = Params(s.T_w_c);
  s.pose_w_o = Params(s.T_w_o);
  return s;
}

using test::JacobiansMatch;

const geometry::SE3Manifold* Se3() {
  static const geometry::SE3Manifold manifold;
  return &manifold;
}

// Blocks (T_w_c, T_w_o, p_o).
::testing::AssertionResult ObjectPointJacobiansMatch(const ceres::CostFunction& cost, const ObjectScene& s) {
  return JacobiansMatch(cost, {s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data()}, {Se3(), Se3(), nullptr});
}

TEST(DynamicCostsTest, DynamicReprojectionJacobiansMatchNumeric) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < kTrials; ++trial) {
    const ObjectScene s = RandomObjectScene(rng);
    const Eigen::Vector2d uv = Project(KittiLike(), s.PointInCamera()) + Eigen::Vector2d(3.0, -2.0);
    const std::unique_ptr<ceres::CostFunction> cost(DynamicReprojectionError::Create(KittiLike(), uv, 0.7));
    EXPECT_TRUE(ObjectPointJacobiansMatch(*cost, s)) << "trial " << trial;
  }
}

TEST(DynamicCostsTest, RectifiedStereoDynamicReprojectionJacobiansMatchNumeric) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < kTrials; ++trial) {
    const ObjectScene s = RandomObjectScene(rng);
    const Eigen::Vector2d uv = Project(KittiLike(), s.PointInCamera());
    const Eigen::Vector3d uvu(uv.x() + 1.0, uv.y() - 2.0, uv.x() - 40.0);
    const std::unique_ptr<ceres::CostFunction> cost(
        RectifiedStereoDynamicReprojectionError::Create(KittiLike(), RightLike(), kBaseline, uvu, 1.5));
    EXPECT_TRUE(ObjectPointJacobiansMatch(*cost, s)) << "trial " << trial;
  }
}

TEST(DynamicCostsTest, GeneralStereoObjectPointJacobiansMatchNumeric) {
  std::mt19937 rng(3);
  Eigen::Matrix<double, 6, 1> xi;
  xi << -0.53, 0.01, -0.005, 0.01, -0.02, 0.005;
  const SE3d T_r_l = SE3d::Exp(xi);
  for (int trial = 0; trial < kTrials; ++trial) {
    const ObjectScene s = RandomObjectScene(rng);
    const Eigen::Vector2d uv = Project(KittiLike(), s.PointInCamera());
    const Eigen::Vector4d uvuv(uv.x(), uv.y(), uv.x() - 35.0, uv.y() + 1.0);
    const std::unique_ptr<ceres::CostFunction> cost(ObjectPointError<StereoReprojectionError>::Create(
        StereoReprojectionError(KittiLike(), RightLike(), T_r_l, uvuv), 0.5));
    EXPECT_TRUE(ObjectPointJacobiansMatch(*cost, s)) << "trial " << trial;
  }
}

// A measured point near p_c (as from a depth image) with a random unit normal.
struct PlaneMeasurement {
  Eigen::Vector3d q_c;
  Eigen::Vector3d n_c;
};

PlaneMeasurement RandomPlaneMeasurement(const Eigen::Vector3d& p_c, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d normal = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return {p_c + 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng)), normal};
}

TEST(DynamicCostsTest, PointToPlaneJacobiansMatchNumeric) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < kTrials; ++trial) {
    const ObjectScene s = RandomObjectScene(rng);
    const PlaneMeasurement m = RandomPlaneMeasurement(s.PointInCamera(), rng);
    const std::unique_ptr<ceres::CostFunction> dynamic(DynamicPointToPlaneError::Create(m.q_c, m.n_c, 0.02));
    EXPECT_TRUE(ObjectPointJacobiansMatch(*dynamic, s)) << "trial " << trial;
    const Eigen::Vector3d p_w = s.T_w_o * s.p_o;
    const std::unique_ptr<ceres::CostFunction> fixed(PointToPlaneError::Create(m.q_c, m.n_c, 0.02));
    EXPECT_TRUE(JacobiansMatch(*fixed, {s.pose_w_c.data(), p_w.data()}, {Se3(), nullptr})) << "trial " << trial;
  }
}

// Three object poses with a body-frame motion that changes between the two steps.
std::array<Pose, 3> RandomObjectTrack(std::mt19937& rng) {
  const SE3d T_0 = RandomPose(rng);
  const SE3d H_a = RandomPose(rng);
  const SE3d H_b = RandomPose(rng);
  return {Params(T_0), Params(T_0 * H_a), Params(T_0 * H_a * H_b)};
}

TEST(DynamicCostsTest, ObjectConstantVelocityJacobiansMatchNumeric) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < kTrials; ++trial) {
    const std::array<Pose, 3> track = RandomObjectTrack(rng);
    const std::unique_ptr<ceres::CostFunction> cost(ObjectConstantVelocityError::Create(0.05, 0.2));
    EXPECT_TRUE(JacobiansMatch(*cost, {track[0].data(), track[1].data(), track[2].data()}, {Se3(), Se3(), Se3()}))
        << "trial " << trial;
  }
}

TEST(DynamicCostsTest, ObjectMotionPriorJacobiansMatchNumeric) {
  std::mt19937 rng(6);
  for (int trial = 0; trial < kTrials; ++trial) {
    const std::array<Pose, 3> track = RandomObjectTrack(rng);
    const std::unique_ptr<ceres::CostFunction> cost(ObjectMotionPriorError::Create(RandomPose(rng), 0.05, 0.2));
    EXPECT_TRUE(JacobiansMatch(*cost, {track[0].data(), track[1].data()}, {Se3(), Se3()})) << "trial " << trial;
  }
}

CuboidSize CarSize() { return {4.2, 1.5, 1.8}; }

// A camera at a random pose and a car-sized object 8 to 20 m ahead of it, turned at random.
struct BoxScene {
  SE3d T_w_c;
  SE3d T_w_o;
  Pose pose_w_c;
  Pose pose_w_o;
};

BoxScene RandomBoxScene(std::mt19937& rng) {
  std::uniform_real_distribution<double> lateral(-3.0, 3.0);
  std::uniform_real_distribution<double> depth(8.0, 20.0);
  std::uniform_real_distribution<double> angle(-0.5, 0.5);
  BoxScene s;
  s.T_w_c = RandomPose(rng);
  const SE3d T_c_o(geometry::SO3d::Exp(Eigen::Vector3d(0.3 * angle(rng), 6.0 * angle(rng), 0.3 * angle(rng))),
                   Eigen::Vector3d(lateral(rng), 0.3 * lateral(rng), depth(rng)));
  s.T_w_o = s.T_w_c * T_c_o;
  s.pose_w_c = Params(s.T_w_c);
  s.pose_w_o = Params(s.T_w_o);
  return s;
}

// The bounding box (x1, y1, x2, y2) of the projected corners, computed directly.
Eigen::Vector4d ProjectedBox(const CuboidSize& size, const Intrinsics& K, const SE3d& T_w_c, const SE3d& T_w_o) {
  Eigen::Vector4d box(1e9, 1e9, -1e9, -1e9);
  for (double sx : {-0.5, 0.5}) {
    for (double sy : {-0.5, 0.5}) {
      for (double sz : {-0.5, 0.5}) {
        const Eigen::Vector3d corner(sx * size.length, sy * size.height, sz * size.width);
        const Eigen::Vector2d uv = Project(K, T_w_c.inverse() * T_w_o * corner);
        box.head<2>() = box.head<2>().cwiseMin(uv);
        box.tail<2>() = box.tail<2>().cwiseMax(uv);
      }
    }
  }
  return box;
}

TEST(DynamicCostsTest, CuboidBoxJacobiansMatchNumeric) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < kTrials; ++trial) {
    const BoxScene s = RandomBoxScene(rng);
    const Eigen::Vector4d box =
        ProjectedBox(CarSize(), KittiLike(), s.T_w_c, s.T_w_o) + Eigen::Vector4d(4.0, -3.0, 2.0, 5.0);
    const std::unique_ptr<ceres::CostFunction> cost(CuboidBoxError::Create(CarSize(), KittiLike(), box, 2.0));
    // Ridders' default first step (1 % of each parameter, ~10 cm here) moves the extreme corners.
    EXPECT_TRUE(JacobiansMatch(*cost, {s.pose_w_c.data(), s.pose_w_o.data()}, {Se3(), Se3()}, 1e-5))
        << "trial " << trial;
    // A cuboid off the object frame's origin (a box in a body frame fixed to the object).
    const SE3d T_o_box(geometry::SO3d::Exp(Eigen::Vector3d(0.0, 0.3, 0.0)), Eigen::Vector3d(0.4, -0.1, 0.2));
    const std::unique_ptr<ceres::CostFunction> offset_cost(
        CuboidBoxError::Create(CarSize(), KittiLike(), box, 2.0, T_o_box));
    EXPECT_TRUE(JacobiansMatch(*offset_cost, {s.pose_w_c.data(), s.pose_w_o.data()}, {Se3(), Se3()}, 1e-5))
        << "trial " << trial;
  }
}

// The cuboid at T_o_box in the object frame projects as the centred cuboid of the object pose T_w_o T_o_box.
TEST(DynamicCostsTest, CuboidBoxOffsetPlacesTheCuboidInTheObjectFrame) {
  std::mt19937 rng(8);
  const BoxScene s = RandomBoxScene(rng);
  const SE3d T_o_box(geometry::SO3d::Exp(Eigen::Vector3d(0.0, -0.2, 0.0)), Eigen::Vector3d(-0.5, 0.1, 0.3));
  const Eigen::Vector4d box = ProjectedBox(CarSize(), KittiLike(), s.T_w_c, s.T_w_o) + Eigen::Vector4d(2, 1, -3, 4);
  std::array<double, 4> centred{}, offset{};
  ASSERT_TRUE(CuboidBoxError(CarSize(), KittiLike(), box, 1.0)(s.pose_w_c.data(), Params(s.T_w_o * T_o_box).data(),
                                                              centred.data()));
  ASSERT_TRUE(CuboidBoxError(CarSize(), KittiLike(), box, 1.0, T_o_box)(s.pose_w_c.data(), s.pose_w_o.data(),
                                                                       offset.data()));
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(offset[k], centred[k], 1e-9) << k;
  // And it is not the centred cuboid of T_w_o itself.
  std::array<double, 4> at_origin{};
  ASSERT_TRUE(CuboidBoxError(CarSize(), KittiLike(), box, 1.0)(s.pose_w_c.data(), s.pose_w_o.data(), at_origin.data()));
  double difference = 0.0;
  for (int k = 0; k < 4; ++k) difference += std::abs(at_origin[k] - offset[k]);
  EXPECT_GT(difference, 1.0);
}

// The checks above must be able to fail: a cost whose Jacobian on T_w_o is off by 1 % is rejected.
class WrongJacobianCost final : public ceres::SizedCostFunction<2, 7, 7, 3> {
 public:
  explicit WrongJacobianCost(std::unique_ptr<ceres::CostFunction> inner) : inner_(std::move(inner)) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    if (jacobians != nullptr && jacobians[1] != nullptr) {
      for (int k = 0; k < 2 * 7; ++k) jacobians[1][k] *= 1.01;
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
};

TEST(DynamicCostsTest, GradientCheckDetectsWrongJacobian) {
  std::mt19937 rng(8);
  const ObjectScene s = RandomObjectScene(rng);
  const Eigen::Vector2d uv = Project(KittiLike(), s.PointInCamera()) + Eigen::Vector2d(3.0, -2.0);
  const WrongJacobianCost wrong(
      std::unique_ptr<ceres::CostFunction>(DynamicReprojectionError::Create(KittiLike(), uv, 1.0)));
  const ::testing::AssertionResult match = ObjectPointJacobiansMatch(wrong, s);
  EXPECT_FALSE(match);
  // Caught on the object pose's block, not by a failed evaluation.
  EXPECT_NE(std::string(match.message()).find("block 1 "), std::string::npos) << match.message();
}

TEST(DynamicCostsTest, ResidualsVanishAtTheTrueValues) {
  std::mt19937 rng(9);
  const ObjectScene s = RandomObjectScene(rng);
  const Eigen::Vector3d p_c = s.PointInCamera();
  const Eigen::Vector2d uv = Project(KittiLike(), p_c);
  const Eigen::Vector2d uv_r = Project(RightLike(), p_c - Eigen::Vector3d(kBaseline, 0, 0));
  std::array<double, 6> r{};

  ASSERT_TRUE(DynamicReprojectionError(KittiLike(), uv, 0.5)(s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data(),
                                                             r.data()));
  EXPECT_NEAR(r[0], 0.0, 1e-8);
  EXPECT_NEAR(r[1], 0.0, 1e-8);
  ASSERT_TRUE(RectifiedStereoDynamicReprojectionError(KittiLike(), RightLike(), kBaseline,
                                                      Eigen::Vector3d(uv.x(), uv.y(), uv_r.x()), 0.5)(
      s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data(), r.data()));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r[k], 0.0, 1e-8);

  // The measured point on the landmark, any normal; and any point of its tangent plane.
  const Eigen::Vector3d n_c = Eigen::Vector3d(0.3, -0.5, -1.0).normalized();
  ASSERT_TRUE(DynamicPointToPlaneError(p_c, n_c, 0.01)(s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data(), r.data()));
  EXPECT_NEAR(r[0], 0.0, 1e-8);
  const Eigen::Vector3d in_plane = p_c + 0.2 * n_c.cross(Eigen::Vector3d::UnitX()).normalized();
  ASSERT_TRUE(
      DynamicPointToPlaneError(in_plane, n_c, 0.01)(s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data(), r.data()));
  EXPECT_NEAR(r[0], 0.0, 1e-8);
  const Eigen::Vector3d p_w = s.T_w_o * s.p_o;
  ASSERT_TRUE(PointToPlaneError(p_c, n_c, 0.01)(s.pose_w_c.data(), p_w.data(), r.data()));
  EXPECT_NEAR(r[0], 0.0, 1e-8);

  // Constant body-frame motion H: T_k = T_0 H^k, from any start.
  const SE3d T_0 = RandomPose(rng);
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.9, 0.05, -0.1, 0.01, 0.04, -0.02;
  const SE3d H = SE3d::Exp(xi);
  const Pose p0 = Params(T_0), p1 = Params(T_0 * H), p2 = Params(T_0 * H * H);
  ASSERT_TRUE(ObjectConstantVelocityError(0.01, 0.05)(p0.data(), p1.data(), p2.data(), r.data()));
  for (double v : r) EXPECT_NEAR(v, 0.0, 1e-8);
  ASSERT_TRUE(ObjectMotionPriorError(H, 0.01, 0.05)(p1.data(), p2.data(), r.data()));
  for (double v : r) EXPECT_NEAR(v, 0.0, 1e-8);

  const BoxScene b = RandomBoxScene(rng);
  const Eigen::Vector4d box = ProjectedBox(CarSize(), KittiLike(), b.T_w_c, b.T_w_o);
  ASSERT_TRUE(CuboidBoxError(CarSize(), KittiLike(), box, 1.0)(b.pose_w_c.data(), b.pose_w_o.data(), r.data()));
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(r[k], 0.0, 1e-8);
}

// The residuals are the plain ones divided by their sigmas, with the documented frames and orders.
TEST(DynamicCostsTest, ResidualsAreWhitenedAndInTheirFrames) {
  std::mt19937 rng(10);
  const ObjectScene s = RandomObjectScene(rng);
  const Eigen::Vector3d p_w = s.T_w_o * s.p_o;
  const Eigen::Vector2d uv(600.0, 170.0);
  std::array<double, 6> r_static{}, r_dynamic{};
  ASSERT_TRUE(ReprojectionError(KittiLike(), uv)(s.pose_w_c.data(), p_w.data(), r_static.data()));
  ASSERT_TRUE(DynamicReprojectionError(KittiLike(), uv, 2.5)(s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data(),
                                                             r_dynamic.data()));
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(r_dynamic[k], r_static[k] / 2.5, 1e-9);

  // The signed distance to the plane, in sigmas.
  const Eigen::Vector3d p_c = s.PointInCamera();
  const Eigen::Vector3d n_c = Eigen::Vector3d(0.0, 0.6, -0.8);
  ASSERT_TRUE(
      DynamicPointToPlaneError(p_c - 0.03 * n_c, n_c, 0.01)(s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data(),
                                                            r_dynamic.data()));
  EXPECT_NEAR(r_dynamic[0], 3.0, 1e-8);

  // A change of motion Exp(d) at the second step gives [rho; phi] = d over the sigmas.
  const SE3d T_0 = RandomPose(rng);
  const SE3d H = RandomPose(rng);
  Eigen::Matrix<double, 6, 1> d;
  d << 0.02, -0.01, 0.03, 0.004, -0.002, 0.001;
  const Pose p0 = Params(T_0), p1 = Params(T_0 * H), p2 = Params(T_0 * H * H * SE3d::Exp(d));
  std::array<double, 6> r{};
  ASSERT_TRUE(ObjectConstantVelocityError(0.002, 0.01)(p0.data(), p1.data(), p2.data(), r.data()));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r[k], d[k] / 0.01, 1e-7) << k;
    EXPECT_NEAR(r[3 + k], d[3 + k] / 0.002, 1e-7) << k;
  }
  ASSERT_TRUE(ObjectMotionPriorError(H, 0.002, 0.01)(p1.data(), p2.data(), r.data()));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r[k], d[k] / 0.01, 1e-7) << k;
    EXPECT_NEAR(r[3 + k], d[3 + k] / 0.002, 1e-7) << k;
  }

  // The box residual is the difference of the corner bounding box and the measured box, in sigmas.
  const BoxScene b = RandomBoxScene(rng);
  const Eigen::Vector4d projected = ProjectedBox(CarSize(), KittiLike(), b.T_w_c, b.T_w_o);
  const Eigen::Vector4d offset(3.0, -6.0, 1.5, 9.0);
  std::array<double, 4> r_box{};
  ASSERT_TRUE(CuboidBoxError(CarSize(), KittiLike(), projected - offset, 1.5)(b.pose_w_c.data(), b.pose_w_o.data(),
                                                                             r_box.data()));
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(r_box[k], offset[k] / 1.5, 1e-8) << k;
  // Length along x: a car seen side-on (heading along the camera's x) is wider than tall in the image.
  const SE3d T_c_o(geometry::SO3d::Identity(), Eigen::Vector3d(0.0, 0.0, 10.0));
  const Eigen::Vector4d side_on = ProjectedBox(CarSize(), KittiLike(), SE3d(), T_c_o);
  ASSERT_TRUE(CuboidBoxError(CarSize(), KittiLike(), side_on, 1.0)(Params(SE3d()).data(), Params(T_c_o).data(),
                                                                   r_box.data()));
  for (double v : r_box) EXPECT_NEAR(v, 0.0, 1e-9);
  EXPECT_GT(side_on[2] - side_on[0], 2.0 * (side_on[3] - side_on[1]));
}

TEST(DynamicCostsTest, StereoMatchesMonoOnTheLeftImage) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < kTrials; ++trial) {
    const ObjectScene s = RandomObjectScene(rng);
    const Eigen::Vector2d uv = Project(KittiLike(), s.PointInCamera()) + Eigen::Vector2d(2.0, -1.5);
    const Eigen::Vector3d uvu(uv.x(), uv.y(), uv.x() - 30.0);
    const std::unique_ptr<ceres::CostFunction> mono(DynamicReprojectionError::Create(KittiLike(), uv, 0.8));
    const std::unique_ptr<ceres::CostFunction> stereo(
        RectifiedStereoDynamicReprojectionError::Create(KittiLike(), RightLike(), kBaseline, uvu, 0.8));
    const double* params[] = {s.pose_w_c.data(), s.pose_w_o.data(), s.p_o.data()};
    std::array<double, 2> r_mono{};
    std::array<double, 3> r_stereo{};
    std::array<double, 2 * 7> J_mono_c{}, J_mono_o{};
    std::array<double, 2 * 3> J_mono_p{};
    std::array<double, 3 * 7> J_stereo_c{}, J_stereo_o{};
    std::array<double, 3 * 3> J_stereo_p{};
    double* J_mono[] = {J_mono_c.data(), J_mono_o.data(), J_mono_p.data()};
    double* J_stereo[] = {J_stereo_c.data(), J_stereo_o.data(), J_stereo_p.data()};
    ASSERT_TRUE(mono->Evaluate(params, r_mono.data(), J_mono));
    ASSERT_TRUE(stereo->Evaluate(params, r_stereo.data(), J_stereo));
    EXPECT_DOUBLE_EQ(r_mono[0], r_stereo[0]);
    EXPECT_DOUBLE_EQ(r_mono[1], r_stereo[1]);
    // Row-major: the first two rows of the stereo Jacobians are the mono ones.
    for (int k = 0; k < 2 * 7; ++k) {
      EXPECT_DOUBLE_EQ(J_mono_c[k], J_stereo_c[k]);
      EXPECT_DOUBLE_EQ(J_mono_o[k], J_stereo_o[k]);
    }
    for (int k = 0; k < 2 * 3; ++k) EXPECT_DOUBLE_EQ(J_mono_p[k], J_stereo_p[k]);
  }
}

TEST(DynamicCostsTest, BehindTheCameraFailsEvaluation) {
  const SE3d T_w_c;
  const Pose pose_w_c = Params(T_w_c);
  // The object straddles the image plane: its centre is 1 m ahead, its rear corners 1.1 m behind.
  const Pose pose_w_o = Params(SE3d(geometry::SO3d::Exp(Eigen::Vector3d(0.0, -M_PI / 2.0, 0.0)),
                                    Eigen::Vector3d(0.0, 0.0, 1.0)));
  std::array<double, 4> r{};
  EXPECT_FALSE(CuboidBoxError(CarSize(), KittiLike(), Eigen::Vector4d(0, 0, 100, 100), 1.0)(pose_w_c.data(),
                                                                                            pose_w_o.data(), r.data()));
  const Eigen::Vector3d p_o(-2.1, 0.0, 0.0);  // the rear end, at z = -1.1 m
  EXPECT_FALSE(DynamicReprojectionError(KittiLike(), Eigen::Vector2d(600, 170))(pose_w_c.data(), pose_w_o.data(),
                                                                                p_o.data(), r.data()));
}

}  // namespace
}  // namespace dynoflow::optimization
