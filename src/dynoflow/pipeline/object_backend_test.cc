#include "dynoflow/pipeline/object_backend.h"

#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/kitti_rig.h"

namespace dynoflow::pipeline {
namespace {

using geometry::SE3d;
using geometry::SO3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// A KITTI-like rectified rig driving forward 1 m a frame past static points, with a car 12-20 m ahead
// driving 1.2 m a frame while it turns 0.02 rad a frame; its box sits at kBodyBox in its body frame.
// Observations are exact plus 0.3 px of noise, its 2D boxes plus 1 px.
const SE3d kBodyBox(SO3d::Exp(Eigen::Vector3d(0, 0.1, 0)), Eigen::Vector3d(0.3, 0.0, -0.2));
constexpr optimization::CuboidSize kCarBox{4.0, 1.4, 1.8};  // length, height, width

struct Scene {
  optimization::CameraModel model;
  std::vector<Eigen::Vector3d> landmarks;      // world
  std::vector<Eigen::Vector3d> object_points;  // body frame
  std::vector<Eigen::Vector3d> object_normals;  // body frame, unit
  std::mt19937_64 rng{7};

  explicit Scene(int num_object_points = 150) {
    model = optimization::CameraModel::Stereo(test::KittiRig());
    std::uniform_real_distribution<double> x(-15, 15), y(-3, 1.5), z(8, 60), u(-1, 1);
    for (int i = 0; i < 300; ++i) landmarks.emplace_back(x(rng), y(rng), z(rng));
    // On the faces of a 4 x 1.4 x 1.8 m box, with the faces' outward normals.
    const Eigen::Vector3d half(2.0, 0.7, 0.9);
    for (int i = 0; i < num_object_points; ++i) {
      const int axis = i % 3;
      const double side = (i / 3) % 2 == 0 ? 1.0 : -1.0;
      Eigen::Vector3d p(half.x() * u(rng), half.y() * u(rng), half.z() * u(rng));
      p(axis) = side * half(axis);
      object_points.push_back(kBodyBox * p);
      object_normals.push_back(kBodyBox.so3() * (side * Eigen::Vector3d::Unit(axis)));
    }
  }
  static SE3d Camera(int k) { return SE3d(SO3d(), Eigen::Vector3d(0, 0, 1.0 * k)); }
  static SE3d Body(int k) {
    Vector6d xi;
    xi << 1.2, 0, 0, 0, 0.02, 0;
    const SE3d T0(SO3d::Exp(Eigen::Vector3d(0, -M_PI / 2, 0)), Eigen::Vector3d(1.5, 0.5, 12.0));
    return T0 * SE3d::Exp(xi * k);  // x (length) along the camera's z
  }
  std::optional<optimization::Observation> Observe(const Eigen::Vector3d& p_c) {
    if (p_c.z() < 1.0) return std::nullopt;
    std::normal_distribution<double> noise(0.0, 0.3);
    const auto& K = model.left;
    optimization::Observation obs;
    obs.uv = Eigen::Vector2d(K.fx * p_c.x() / p_c.z() + K.cx + noise(rng), K.fy * p_c.y() / p_c.z() + K.cy + noise(rng));
    if (obs.uv.x() < 0 || obs.uv.y() < 0 || obs.uv.x() > 1241 || obs.uv.y() > 374) return std::nullopt;
    obs.uv_right = Eigen::Vector2d(model.RightU(obs.uv.x(), p_c.z()) + noise(rng), obs.uv.y());
    return obs;
  }
  // The car's 2D box in frame k (x1, y1, x2, y2) with 1 px of noise; none when a corner leaves the image.
  std::optional<Eigen::Vector4d> Box(int k) {
    std::normal_distribution<double> noise(0.0, 1.0);
    const auto& K = model.left;
    Eigen::Vector4d box(1e9, 1e9, -1e9, -1e9);
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d c((corner & 1) ? 2.0 : -2.0, (corner & 2) ? 0.7 : -0.7, (corner & 4) ? 0.9 : -0.9);
      const Eigen::Vector3d p_c = Camera(k).inverse() * (Body(k) * (kBodyBox * c));
      const Eigen::Vector2d uv(K.fx * p_c.x() / p_c.z() + K.cx, K.fy * p_c.y() / p_c.z() + K.cy);
      if (p_c.z() < 1.0 || uv.x() < 0 || uv.y() < 0 || uv.x() > 1241 || uv.y() > 374) return std::nullopt;
      box = Eigen::Vector4d(std::min(box[0], uv.x()), std::min(box[1], uv.y()), std::max(box[2], uv.x()),
                            std::max(box[3], uv.y()));
    }
    for (int i = 0; i < 4; ++i) box[i] += noise(rng);
    return box;
  }
  // Frame k as the front end and the estimator would give it: cameras off by ~1 cm, the body pose by
  // ~8 cm and ~0.6 deg, independently per frame.
  BackendFrame Frame(int k, bool with_object) {
    std::normal_distribution<double> cam(0.0, 0.006), body_t(0.0, 0.05), body_r(0.0, 0.006);
    BackendFrame f;
    f.id = FrameId(k);
    const SE3d T_w_c = Camera(k);
    f.T_w_c = T_w_c * SE3d::Exp((Vector6d() << cam(rng), cam(rng), cam(rng), 0, 0, 0).finished());
    for (size_t i = 0; i < landmarks.size(); ++i) {
      if (const auto obs = Observe(T_w_c.inverse() * landmarks[i])) {
        f.statics.push_back({LandmarkId(static_cast<int64_t>(i)), landmarks[i], *obs});
      }
    }
    if (!with_object) return f;
    BackendObject o;
    o.id = ObjectId(5);
    o.T_w_b = Body(k) * SE3d::Exp((Vector6d() << body_t(rng), body_t(rng), body_t(rng), body_r(rng), body_r(rng),
                                   body_r(rng)).finished());
    for (size_t i = 0; i < object_points.size(); ++i) {
      const Eigen::Vector3d p_c = T_w_c.inverse() * (Body(k) * object_points[i]);
      if (const auto obs = Observe(p_c)) {
        const Eigen::Vector3d n_c = (T_w_c.so3().inverse() * Body(k).so3()) * object_normals[i];
        o.points.push_back({LandmarkId(static_cast<int64_t>(i)), *obs, p_c, n_c});
      }
    }
    if (const auto box = Box(k)) o.box = BackendBox{*box, kCarBox, kBodyBox};
    f.objects.push_back(o);
    return f;
  }
};

// RMS error of the body's step per frame (translation) and mean turn error, against the truth.
std::pair<double, double> MotionErrors(const std::vector<SE3d>& T_w_b, int first) {
  double sq = 0.0, rot = 0.0;
  for (size_t k = 1; k < T_w_b.size(); ++k) {
    const int f = first + static_cast<int>(k);
    const Eigen::Vector3d step = T_w_b[k].translation() - T_w_b[k - 1].translation();
    const Eigen::Vector3d step_gt = Scene::Body(f).translation() - Scene::Body(f - 1).translation();
    sq += (step - step_gt).squaredNorm();
    const SO3d turn = T_w_b[k].so3() * T_w_b[k - 1].so3().inverse();
    const SO3d turn_gt = Scene::Body(f).so3() * Scene::Body(f - 1).so3().inverse();
    rot += (turn.inverse() * turn_gt).Angle();
  }
  const double n = static_cast<double>(T_w_b.size() - 1);
  return {std::sqrt(sq / n), rot / n};
}

struct WindowErrors {
  double t_given = 0, r_given = 0, t_refined = 0, r_refined = 0;  // object motion per frame (m, rad)
  double camera_given = 0, camera_refined = 0;                    // summed camera position errors (m)
};

// Twelve frames of the scene through the backend with the object points' depth entering as `object_depth`,
// and the 2D boxes with `box_sigma_px` (0: not used).
WindowErrors RunWindow(const std::string& object_depth, double box_sigma_px = ObjectBackendOptions().box_sigma_px,
                       int num_object_points = 150) {
  Scene scene(num_object_points);
  ObjectBackendOptions options;
  options.enabled = true;
  options.object_depth = object_depth;
  options.box_sigma_px = box_sigma_px;
  ObjectBackend backend(options);
  constexpr int kFrames = 12;
  std::vector<SE3d> given, refined;
  WindowErrors e;
  for (int k = 0; k < kFrames; ++k) {
    BackendFrame f = scene.Frame(k, true);
    given.push_back(f.objects[0].T_w_b);
    const SE3d T_w_c_given = f.T_w_c;
    const BackendResult r = backend.Add(std::move(f), scene.model);
    EXPECT_TRUE(r.T_w_b.contains(ObjectId(5)));
    refined.push_back(r.T_w_b.at(ObjectId(5)));
    if (k >= 2) {
      EXPECT_TRUE(r.solved) << "frame " << k;
      EXPECT_EQ(r.objects_solved, 1) << "frame " << k;
      e.camera_given += (T_w_c_given.translation() - Scene::Camera(k).translation()).norm();
      e.camera_refined += (r.T_w_c.translation() - Scene::Camera(k).translation()).norm();
    }
  }
  // The first frames are not refined (no window yet); compare from frame 2 on.
  std::tie(e.t_given, e.r_given) = MotionErrors({given.begin() + 2, given.end()}, 2);
  std::tie(e.t_refined, e.r_refined) = MotionErrors({refined.begin() + 2, refined.end()}, 2);
  return e;
}

// With depth (the stereo right u, or point-to-plane terms) the window refines noisy per-frame object poses
// by more than 3x in motion and does not make the camera worse.
class ObjectBackendDepthTest : public testing::TestWithParam<std::string> {};

TEST_P(ObjectBackendDepthTest, WindowRefinesNoisyObjectPosesAndKeepsTheCamera) {
  const WindowErrors e = RunWindow(GetParam());
  EXPECT_LT(e.t_refined, 0.3 * e.t_given) << e.t_given << " -> " << e.t_refined;
  EXPECT_LT(e.r_refined, 0.3 * e.r_given) << e.r_given << " -> " << e.r_refined;
  EXPECT_LT(e.camera_refined, e.camera_given);
}

INSTANTIATE_TEST_SUITE_P(Depth, ObjectBackendDepthTest, testing::Values("reprojection", "point_to_plane"));

// Without depth (2D only) a car 12-20 m away keeps most of its rotation noise: the ablation's point.
TEST(ObjectBackendTest, TwoDimensionalOnlyIsWorseThanWithDepth) {
  const WindowErrors with_depth = RunWindow("reprojection");
  const WindowErrors two_d = RunWindow("none");
  EXPECT_GT(two_d.r_refined, 2.0 * with_depth.r_refined);
  EXPECT_GT(two_d.t_refined, 2.0 * with_depth.t_refined);
}

// The projected cuboid against the car's 2D boxes gives a 2D-only window on a car with few points (20) the
// distance it lacks (measured: 0.107 -> 0.065 m and 0.51 -> 0.41 deg per frame). With 150 points the
// reprojections alone already fix it and the boxes change little.
TEST(ObjectBackendTest, BoxesHelpTheTwoDimensionalWindow) {
  const WindowErrors two_d = RunWindow("none", 0.0, 20);
  const WindowErrors with_boxes = RunWindow("none", 1.0, 20);
  EXPECT_LT(with_boxes.t_refined, 0.7 * two_d.t_refined) << two_d.t_refined << " -> " << with_boxes.t_refined;
  EXPECT_LT(with_boxes.r_refined, two_d.r_refined) << two_d.r_refined << " -> " << with_boxes.r_refined;
}

TEST(ObjectBackendTest, WithoutDynamicPointsTheObjectsKeepTheirPoses) {
  Scene scene;
  ObjectBackendOptions options;
  options.enabled = true;
  options.dynamic_points = false;
  ObjectBackend backend(options);
  for (int k = 0; k < 5; ++k) {
    BackendFrame f = scene.Frame(k, true);
    const SE3d given = f.objects[0].T_w_b;
    const BackendResult r = backend.Add(std::move(f), scene.model);
    EXPECT_EQ(r.dynamic_observations, 0);
    EXPECT_EQ(r.objects_solved, 0);
    EXPECT_LT((r.T_w_b.at(ObjectId(5)).matrix() - given.matrix()).norm(), 1e-9) << "frame " << k;
    if (k >= 2) {
      EXPECT_TRUE(r.solved);
      EXPECT_GT(r.static_observations, 100);
    }
  }
}

TEST(ObjectBackendTest, OptionsValidate) {
  EXPECT_TRUE(ObjectBackendOptions().Validate().ok());
  ObjectBackendOptions o;
  o.window_frames = 1;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectBackendOptions();
  o.pixel_sigma_px = 0.0;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectBackendOptions();
  o.motion_sigma_rot_rad = -1.0;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectBackendOptions();
  o.motion_sigma_rot_rad = 0.0;  // the prior is on (both > 0) or off (both 0)
  EXPECT_FALSE(o.Validate().ok());
  o.motion_sigma_trans_m = 0.0;
  EXPECT_TRUE(o.Validate().ok());
  o = ObjectBackendOptions();
  o.box_sigma_px = -1.0;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectBackendOptions();
  o.object_depth = "lidar";
  EXPECT_FALSE(o.Validate().ok());
}

}  // namespace
}  // namespace dynoflow::pipeline
