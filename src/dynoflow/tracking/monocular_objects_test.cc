#include "dynoflow/tracking/monocular_objects.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "dynoflow/tracking/size_priors.h"
#include "tests/support/kitti_rig.h"

namespace dynoflow::tracking {
namespace {

using Eigen::Vector3d;
using geometry::SE3d;
using geometry::SO3d;

// Points on the ground plane y = height (camera frame, y down) ahead of the camera, and others at least
// half the height above it (facades, cars).
std::vector<Vector3d> GroundPoints(double height, double scale, std::mt19937& rng) {
  std::uniform_real_distribution<double> x(-8, 8), z(4, 40), above(-1.0, 0.5);
  std::vector<Vector3d> points;
  for (int i = 0; i < 200; ++i) points.emplace_back(x(rng) * scale, height, z(rng) * scale);
  for (int i = 0; i < 60; ++i) points.emplace_back(x(rng) * scale, height * above(rng), z(rng) * scale);
  return points;
}

TEST(MonocularObjectsTest, CameraHeightFromGroundPoints) {
  std::mt19937 rng(1);
  const std::vector<Vector3d> points = GroundPoints(0.8, 0.5, rng);
  const std::optional<double> h = EstimateCameraHeight(points, Vector3d(0, -1, 0));
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(*h, 0.8, 1e-9);
  // A table top 0.5 below the camera holding more points than the floor: the floor is the ground.
  std::vector<Vector3d> room = points;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 300; ++i) room.emplace_back(u(rng), 0.5, 3.0 + u(rng));
  const std::optional<double> floor = EstimateCameraHeight(room, Vector3d(0, -1, 0));
  ASSERT_TRUE(floor.has_value());
  EXPECT_NEAR(*floor, 0.8, 1e-9);
  // Too few points below the camera: unknown.
  EXPECT_FALSE(EstimateCameraHeight({Vector3d(0, 1, 5), Vector3d(1, 1, 5)}, Vector3d(0, -1, 0)).has_value());
}

// A car 20 m ahead in the next lane, its 2D box the projection of its cuboid, seen by odometry whose unit
// is 2 m (the ground lies 0.825 units below the camera for a 1.65 m camera height): it is placed at half
// its metric distance, with half the prior's size, and a second frame gives it the same identity.
TEST(MonocularObjectsTest, CarFromItsBoxInOdometryUnits) {
  const geometry::PinholeCamera camera = test::KittiRig().left;
  const Vector3d size = ClassSizePrior(io::ObjectClass::kCar)->size;
  const SE3d T_c_o(GroundYawRotation(Vector3d(0, -1, 0), 0.3), Vector3d(3.0, 1.65 - size.z() / 2, 20.0));
  const cv::Rect2d box = *ProjectCuboid(T_c_o, size, camera);
  cv::Mat mask(camera.height, camera.width, CV_32S, cv::Scalar(0));
  mask(cv::Rect(cv::Point(static_cast<int>(std::round(box.x)), static_cast<int>(std::round(box.y))),
                cv::Point(static_cast<int>(std::round(box.x + box.width)),
                          static_cast<int>(std::round(box.y + box.height))))) = 7;
  std::mt19937 rng(2);
  const std::vector<Vector3d> ground = GroundPoints(0.825, 0.5, rng);

  MonocularObjectEstimator estimator(camera);
  EXPECT_FALSE(estimator.MetresPerUnit().has_value());
  const std::unordered_map<int64_t, io::ObjectClass> classes{{7, io::ObjectClass::kCar}};
  for (int k = 0; k < 2; ++k) {
    const auto objects = estimator.Process(mask, classes, SE3d(), k * 100'000'000, ground);
    ASSERT_EQ(objects.size(), 1u);
    const ObjectEstimate& e = objects[0];
    EXPECT_EQ(e.state.id, ObjectId(7));
    EXPECT_EQ(e.observation, k == 0 ? ObjectObservation::kNew : ObjectObservation::kTracked);
    EXPECT_TRUE(e.confirmed);
    ASSERT_TRUE(estimator.MetresPerUnit().has_value());
    EXPECT_NEAR(*estimator.MetresPerUnit(), 2.0, 1e-6);
    // The box's pixel rounding and the weak yaw of one box leave a few per cent of the distance.
    EXPECT_LT((e.state.T_w_o.translation() - T_c_o.translation() / 2.0).norm(), 0.05 * 10.0);
    EXPECT_LT((e.state.size - size / 2.0).norm(), 1e-9);
  }
  // Unknown classes have no size prior; they are not placed.
  EXPECT_TRUE(estimator.Process(mask, {}, SE3d(), 200'000'000, ground).empty());
}

TEST(MonocularObjectsTest, OptionsValidate) {
  EXPECT_TRUE(MonocularObjectOptions().Validate().ok());
  MonocularObjectOptions o;
  o.camera_height_m = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = MonocularObjectOptions();
  o.up_w = Vector3d(0, 2, 0);
  EXPECT_FALSE(o.Validate().ok());
  o = MonocularObjectOptions();
  o.ground.max_tilt_deg = 95;
  EXPECT_FALSE(o.Validate().ok());
}

}  // namespace
}  // namespace dynoflow::tracking
