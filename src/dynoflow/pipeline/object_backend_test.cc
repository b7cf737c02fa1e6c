#include "dynoflow/pipeline/object_backend.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace dynoflow::pipeline {
namespace {

using geometry::SE3d;
using geometry::SO3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// A KITTI-like rectified rig driving forward 1 m a frame past static points, with a car 12-20 m ahead
// driving 1.2 m a frame while it turns 0.02 rad a frame. Observations are exact plus 0.3 px of noise.
struct Scene {
  optimization::CameraModel model;
  std::vector<Eigen::Vector3d> landmarks;      // world
  std::vector<Eigen::Vector3d> object_points;  // body frame
  std::mt19937_64 rng{7};

  Scene() {
    geometry::StereoRig rig;
    rig.left.width = rig.right.width = 1242;
    rig.left.height = rig.right.height = 375;
    rig.left.fx = rig.left.fy = rig.right.fx = rig.right.fy = 718.856;
    rig.left.cx = rig.right.cx = 607.19;
    rig.left.cy = rig.right.cy = 185.22;
    rig.T_l_r = SE3d(SO3d(), Eigen::Vector3d(0.54, 0, 0));
    model = optimization::CameraModel::Stereo(rig);
    std::uniform_real_distribution<double> x(-15, 15), y(-3, 1.5), z(8, 60), u(-1, 1);
    for (int i = 0; i < 300; ++i) landmarks.emplace_back(x(rng), y(rng), z(rng));
    for (int i = 0; i < 150; ++i) object_points.emplace_back(2.0 * u(rng), 0.7 * u(rng), 0.9 * u(rng));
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
      if (const auto obs = Observe(p_c)) o.points.push_back({LandmarkId(static_cast<int64_t>(i)), *obs, p_c});
    }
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

TEST(ObjectBackendTest, WindowRefinesNoisyObjectPosesAndKeepsTheCamera) {
  Scene scene;
  ObjectBackendOptions options;
  options.enabled = true;
  ObjectBackend backend(options);
  constexpr int kFrames = 12;
  std::vector<SE3d> given, refined;
  double camera_error_given = 0.0, camera_error_refined = 0.0;
  for (int k = 0; k < kFrames; ++k) {
    BackendFrame f = scene.Frame(k, true);
    given.push_back(f.objects[0].T_w_b);
    const SE3d T_w_c_given = f.T_w_c;
    const BackendResult r = backend.Add(std::move(f), scene.model);
    ASSERT_TRUE(r.T_w_b.contains(ObjectId(5)));
    refined.push_back(r.T_w_b.at(ObjectId(5)));
    if (k >= 2) {
      EXPECT_TRUE(r.solved) << "frame " << k;
      EXPECT_EQ(r.objects_solved, 1) << "frame " << k;
      camera_error_given += (T_w_c_given.translation() - Scene::Camera(k).translation()).norm();
      camera_error_refined += (r.T_w_c.translation() - Scene::Camera(k).translation()).norm();
    }
  }
  // The first frames are not refined (no window yet); compare from frame 2 on.
  const auto [t_given, r_given] = MotionErrors({given.begin() + 2, given.end()}, 2);
  const auto [t_refined, r_refined] = MotionErrors({refined.begin() + 2, refined.end()}, 2);
  RecordProperty("motion_given_m", std::to_string(t_given));
  RecordProperty("motion_refined_m", std::to_string(t_refined));
  EXPECT_LT(t_refined, 0.3 * t_given) << t_given << " -> " << t_refined;
  EXPECT_LT(r_refined, 0.3 * r_given) << r_given << " -> " << r_refined;
  EXPECT_LT(camera_error_refined, camera_error_given);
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
}

}  // namespace
}  // namespace dynoflow::pipeline
