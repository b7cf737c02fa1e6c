#include "dynoflow/optimization/object_bundle.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "dynoflow/optimization/pose_errors_test.h"
#include "tests/support/kitti_rig.h"

namespace dynoflow::optimization {
namespace {

using geometry::SE3d;
using geometry::SO3d;

using test::Perturb;
using test::RotationErrorRad;
using test::TranslationError;

Eigen::Vector2d Project(const Intrinsics& K, const Eigen::Vector3d& p_c) {
  return {K.fx * p_c.x() / p_c.z() + K.cx, K.fy * p_c.y() / p_c.z() + K.cy};
}

// Everything a synthetic window needs: ground truth of the cameras, the static points, one box-shaped object
// (poses per frame, points on its faces with their outward normals) and the image size.
struct Scene {
  CameraModel model;
  int width = 0;
  int height = 0;
  std::vector<SE3d> cameras;
  std::vector<Eigen::Vector3d> landmarks;
  std::vector<Eigen::Vector3d> landmark_normals;  // unit, world frame; zero when the point is not on a plane
  CuboidSize size;
  std::vector<SE3d> object;  // T_w_o per frame
  std::vector<Eigen::Vector3d> object_points;
  std::vector<Eigen::Vector3d> object_normals;  // outward unit normals of their faces, object frame
};

const ObjectId kObject(3);
FrameId Frame(size_t k) { return FrameId(100 + static_cast<int64_t>(k)); }

bool InImage(const Scene& s, const Eigen::Vector2d& uv) {
  return uv.x() >= 0.0 && uv.x() <= s.width - 1.0 && uv.y() >= 0.0 && uv.y() <= s.height - 1.0;
}

// Where camera k sees the world point p_w: nullopt outside the image or closer than 0.3 m.
std::optional<Eigen::Vector3d> Visible(const Scene& s, size_t k, const Eigen::Vector3d& p_w) {
  const Eigen::Vector3d p_c = s.cameras[k].inverse() * p_w;
  if (p_c.z() < 0.3 || !InImage(s, Project(s.model.left, p_c))) return std::nullopt;
  return p_c;
}

// An object point is seen where its face turns towards the camera (by more than ~6 degrees from grazing).
std::optional<Eigen::Vector3d> VisibleObjectPoint(const Scene& s, size_t k, size_t i) {
  const Eigen::Vector3d p_w = s.object[k] * s.object_points[i];
  const Eigen::Vector3d to_camera = (s.cameras[k].translation() - p_w).normalized();
  if ((s.object[k].so3() * s.object_normals[i]).dot(to_camera) < 0.1) return std::nullopt;
  return Visible(s, k, p_w);
}

// The (stereo) observation of the camera point p_c with Gaussian pixel noise.
Observation Observe(const CameraModel& model, const Eigen::Vector3d& p_c, double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Observation obs;
  obs.uv = Project(model.left, p_c) + noise_px * Eigen::Vector2d(n(rng), n(rng));
  if (model.kind == CameraModel::Kind::kRectifiedStereo) {
    // Rectified: the right v equals the left one.
    obs.uv_right = Eigen::Vector2d(
        Project(model.right, p_c - Eigen::Vector3d(model.baseline_m, 0, 0)).x() + noise_px * n(rng), obs.uv.y());
  }
  return obs;
}

// Points on the faces of the box, points_per_face on each of the 6, with the faces' outward normals.
void AddBoxPoints(Scene& s, int points_per_face, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.45, 0.45);
  const Eigen::Vector3d extent(s.size.length, s.size.height, s.size.width);
  for (int axis = 0; axis < 3; ++axis) {
    for (double side : {-1.0, 1.0}) {
      for (int i = 0; i < points_per_face; ++i) {
        Eigen::Vector3d p(u(rng) * extent.x(), u(rng) * extent.y(), u(rng) * extent.z());
        p[axis] = 0.5 * side * extent[axis];
        s.object_points.push_back(p);
        s.object_normals.push_back(side * Eigen::Vector3d::Unit(axis));
      }
    }
  }
}

// The object moves at a constant body-frame motion H per frame: T_w_o(k) = T_w_o(0) H^k.
void AddObjectTrack(Scene& s, const SE3d& T_w_o0, const SE3d& H) {
  s.object = {T_w_o0};
  for (size_t k = 1; k < s.cameras.size(); ++k) s.object.push_back(s.object.back() * H);
}

using dynoflow::test::KittiRig;

// The body-frame motion per frame of the car in DrivingScene: 0.9 m forward, turning at 0.03 rad.
SE3d CarMotion() {
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.9, 0.0, 0.0, 0.0, 0.03, 0.0;
  return SE3d::Exp(xi);
}

// A car ahead_m in front of the first camera and right_m to its right, heading (object x) along the world
// z: a rotation of -90 degrees about the (down) y axis.
SE3d CarAhead(double ahead_m, double right_m = 2.5) {
  return SE3d(SO3d::Exp(Eigen::Vector3d(0.0, -M_PI / 2.0, 0.0)), Eigen::Vector3d(right_m, 0.9, ahead_m));
}

// A KITTI-like stereo rig driving forward 1 m per frame over 6 frames, turning slightly; 300 static points
// 4 to 40 m ahead; a car-sized box (4.2 x 1.5 x 1.8 m) starting at T_w_o0 (8 m ahead by default) and moving
// by `motion` per frame in its own frame.
Scene DrivingScene(int points_per_face, std::mt19937& rng, const SE3d& motion = CarMotion(),
                   const SE3d& T_w_o0 = CarAhead(8.0)) {
  Scene s;
  const geometry::StereoRig rig = KittiRig();
  s.model = CameraModel::Stereo(rig);
  s.width = rig.left.width;
  s.height = rig.left.height;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> xi;
    xi << 0.02 * k, 0.0, 1.0 * k, 0.0, 0.005 * k, 0.0;
    s.cameras.push_back(SE3d::Exp(xi));
  }
  std::uniform_real_distribution<double> depth(4.0, 40.0);
  std::uniform_real_distribution<double> u(0.0, s.width - 1.0);
  std::uniform_real_distribution<double> v(0.0, s.height - 1.0);
  for (int i = 0; i < 300; ++i) {
    s.landmarks.push_back(rig.left.Unproject(Eigen::Vector2d(u(rng), v(rng)), depth(rng)));
    s.landmark_normals.push_back(Eigen::Vector3d::Zero());
  }
  s.size = {4.2, 1.5, 1.8};
  AddObjectTrack(s, T_w_o0, motion);
  AddBoxPoints(s, points_per_face, rng);
  return s;
}

// How the window starts: which blocks are fixed and how far the free ones start from the truth.
struct Start {
  double camera_rot_rad = 0.01, camera_trans_m = 0.1;
  double object_rot_rad = 0.03, object_trans_m = 0.3;
  double landmark_depth_fraction = 0.03;  // relative depth error of the static points (as from stereo)
  double object_point_m = 0.1;            // position error of the object points
  int fixed_cameras = 1;
  bool fix_first_object_pose = true;  // the object's gauge
  bool fix_points = false;            // landmarks and object points known (e.g. from an earlier window)
  bool static_points = true;
  bool object_points = true;
};

ObjectWindowProblem MakeProblem(const Scene& s, const Start& start, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  ObjectWindowProblem p;
  for (size_t k = 0; k < s.cameras.size(); ++k) {
    const bool fixed = static_cast<int>(k) < start.fixed_cameras;
    p.frames.push_back(
        {Frame(k), fixed ? s.cameras[k] : Perturb(s.cameras[k], start.camera_rot_rad, start.camera_trans_m, rng),
         fixed});
  }
  if (start.static_points) {
    for (size_t i = 0; i < s.landmarks.size(); ++i) {
      const Eigen::Vector3d& p_w = s.landmarks[i];
      // Depth error along the first camera's ray.
      const Eigen::Vector3d start_p =
          start.fix_points
              ? p_w
              : s.cameras[0] * ((s.cameras[0].inverse() * p_w) * (1.0 + start.landmark_depth_fraction * n(rng)));
      p.landmarks.push_back({LandmarkId(static_cast<int64_t>(i)), start_p, start.fix_points});
    }
  }
  for (size_t k = 0; k < s.object.size(); ++k) {
    const bool fixed = k == 0 && start.fix_first_object_pose;
    p.object_poses.push_back(
        {kObject, Frame(k), fixed ? s.object[k] : Perturb(s.object[k], start.object_rot_rad, start.object_trans_m, rng),
         fixed});
  }
  if (start.object_points) {
    for (size_t i = 0; i < s.object_points.size(); ++i) {
      Eigen::Vector3d noise = Eigen::Vector3d::Zero();
      if (!start.fix_points) noise = start.object_point_m * Eigen::Vector3d(n(rng), n(rng), n(rng));
      p.object_points.push_back({kObject, LandmarkId(static_cast<int64_t>(i)), s.object_points[i] + noise,
                                 start.fix_points});
    }
  }
  return p;
}

// Stereo observations of every visible static and object point, with noise_px of pixel noise.
void AddReprojections(const Scene& s, double noise_px, ObjectWindowProblem& p, std::mt19937& rng) {
  for (size_t k = 0; k < s.cameras.size(); ++k) {
    for (size_t i = 0; i < p.landmarks.size(); ++i) {
      if (const auto p_c = Visible(s, k, s.landmarks[i])) {
        p.observations.push_back({Frame(k), p.landmarks[i].id, Observe(s.model, *p_c, noise_px, rng)});
      }
    }
    for (size_t i = 0; i < p.object_points.size(); ++i) {
      if (const auto p_c = VisibleObjectPoint(s, k, i)) {
        p.dynamic_observations.push_back({Frame(k), kObject, p.object_points[i].id,
                                          Observe(s.model, *p_c, noise_px, rng)});
      }
    }
  }
}

// The box of the projected cuboid at every frame where it lies inside the image (a detector's box of a
// truncated object is not the cuboid's), with noise_px of noise on each side.
void AddBoxes(const Scene& s, double noise_px, ObjectWindowProblem& p, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise_px);
  for (size_t k = 0; k < s.cameras.size(); ++k) {
    Eigen::Vector4d box(1e9, 1e9, -1e9, -1e9);
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d p_o(((corner & 1) ? 0.5 : -0.5) * s.size.length,
                                ((corner & 2) ? 0.5 : -0.5) * s.size.height,
                                ((corner & 4) ? 0.5 : -0.5) * s.size.width);
      const Eigen::Vector2d uv = Project(s.model.left, s.cameras[k].inverse() * s.object[k] * p_o);
      box.head<2>() = box.head<2>().cwiseMin(uv);
      box.tail<2>() = box.tail<2>().cwiseMax(uv);
    }
    if (!InImage(s, box.head<2>()) || !InImage(s, box.tail<2>())) continue;
    for (int c = 0; c < 4; ++c) box[c] += n(rng);
    p.boxes.push_back({Frame(k), kObject, box, s.size, SE3d()});
  }
}

struct PoseErrors {
  double camera_trans_m = 0.0;  // mean over the free cameras
  double camera_rot_rad = 0.0;
  double object_trans_m = 0.0;  // mean over the free object poses
  double object_rot_rad = 0.0;
};

PoseErrors Errors(const Scene& s, const std::vector<WindowFrame>& frames, const std::vector<ObjectPose>& poses) {
  PoseErrors e;
  int cameras = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (frames[k].fixed) continue;
    e.camera_trans_m += TranslationError(frames[k].T_w_c, s.cameras[k]);
    e.camera_rot_rad += RotationErrorRad(frames[k].T_w_c, s.cameras[k]);
    ++cameras;
  }
  int objects = 0;
  for (size_t k = 0; k < poses.size(); ++k) {
    if (poses[k].fixed) continue;
    e.object_trans_m += TranslationError(poses[k].T_w_o, s.object[k]);
    e.object_rot_rad += RotationErrorRad(poses[k].T_w_o, s.object[k]);
    ++objects;
  }
  if (cameras > 0) {
    e.camera_trans_m /= cameras;
    e.camera_rot_rad /= cameras;
  }
  if (objects > 0) {
    e.object_trans_m /= objects;
    e.object_rot_rad /= objects;
  }
  return e;
}

PoseErrors Errors(const Scene& s, const ObjectWindowProblem& p) { return Errors(s, p.frames, p.object_poses); }
PoseErrors Errors(const Scene& s, const ObjectWindowResult& r) { return Errors(s, r.frames, r.object_poses); }

// The problem started from the truth: the solve then ends at the estimate the noise allows (the noise floor).
ObjectWindowProblem AtTruth(const Scene& s, ObjectWindowProblem p) {
  for (size_t k = 0; k < p.frames.size(); ++k) p.frames[k].T_w_c = s.cameras[k];
  for (size_t i = 0; i < p.landmarks.size(); ++i) p.landmarks[i].p_w = s.landmarks[i];
  for (size_t k = 0; k < p.object_poses.size(); ++k) p.object_poses[k].T_w_o = s.object[k];
  for (size_t i = 0; i < p.object_points.size(); ++i) p.object_points[i].p_o = s.object_points[i];
  return p;
}

ObjectBundleOptions StereoOptions() {
  ObjectBundleOptions options;
  options.pixel_sigma_px = 0.5;  // the simulated noise
  options.loss.scale_px = 1.0;   // Huber beyond 2 sigma
  options.max_iterations = 50;
  return options;
}

// The full problem: 6 stereo frames (the first fixed), ~300 static points and a car 8 m ahead with 90 points
// on its faces (~25 seen per frame), 0.5 px noise; its first pose fixed (the object's gauge). Measured:
// before, cameras 14.5 cm / 0.016 rad and object 47 cm / 0.040 rad (means over the free poses); after,
// cameras 1.6 mm / 1.3e-4 rad and object 9.8 mm / 3.7e-3 rad, the same to 1e-4 m as the solve started at
// the truth, which is the error the noise allows (stereo depth at 8 m is good to ~10 cm per observation).
TEST(ObjectWindowBATest, StereoRecoversCamerasAndObjectFromPerturbedStart) {
  std::mt19937 rng(21);
  const Scene s = DrivingScene(15, rng);
  ObjectWindowProblem p = MakeProblem(s, Start(), rng);
  AddReprojections(s, 0.5, p, rng);
  ASSERT_GT(p.dynamic_observations.size(), 100u);
  ObjectBundleOptions options = StereoOptions();
  // Converged far enough to compare with the solve started at the truth.
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.max_iterations = 100;
  const ObjectWindowResult result = ObjectWindowBA(p, s.model, options);
  const ObjectWindowResult reference = ObjectWindowBA(AtTruth(s, p), s.model, options);
  ASSERT_TRUE(result.report.usable) << result.report.message;
  ASSERT_TRUE(reference.report.usable);
  const PoseErrors before = Errors(s, p);
  const PoseErrors after = Errors(s, result);
  const PoseErrors noise_floor = Errors(s, reference);
  EXPECT_LT(result.final_cost, 0.05 * result.report.initial_cost);
  EXPECT_LT(after.camera_trans_m, 0.1 * before.camera_trans_m);
  EXPECT_LT(after.camera_rot_rad, 0.1 * before.camera_rot_rad);
  EXPECT_LT(after.object_trans_m, 0.1 * before.object_trans_m);
  EXPECT_LT(after.object_rot_rad, 0.2 * before.object_rot_rad);
  EXPECT_LT(after.camera_trans_m, 0.005);
  EXPECT_LT(after.object_trans_m, 0.02);
  EXPECT_LT(after.object_rot_rad, 0.01);
  // The same minimum as the solve started at the truth, i.e. at the noise level.
  for (size_t k = 0; k < s.cameras.size(); ++k) {
    EXPECT_LT(TranslationError(result.frames[k].T_w_c, reference.frames[k].T_w_c), 1e-4) << "frame " << k;
    EXPECT_LT(TranslationError(result.object_poses[k].T_w_o, reference.object_poses[k].T_w_o), 1e-4) << "frame " << k;
  }
  EXPECT_NEAR(after.object_trans_m, noise_floor.object_trans_m, 1e-4);
  EXPECT_NEAR(after.camera_trans_m, noise_floor.camera_trans_m, 1e-4);
  // Residuals at the noise level: (almost) everything is an inlier.
  const auto count = [](const std::vector<bool>& flags) { return std::count(flags.begin(), flags.end(), true); };
  EXPECT_GT(count(result.dynamic_inliers), 0.9 * static_cast<double>(result.dynamic_inliers.size()));
  EXPECT_GT(count(result.static_inliers), 0.9 * static_cast<double>(result.static_inliers.size()));
  EXPECT_EQ(result.report.num_inliers, count(result.dynamic_inliers) + count(result.static_inliers));
  EXPECT_EQ(result.report.num_observations,
            static_cast<int>(p.observations.size() + p.dynamic_observations.size()));

  // SPARSE_SCHUR finds the same solution.
  ObjectBundleOptions sparse = options;
  sparse.dense_schur_max_poses = 1;
  const ObjectWindowResult sparse_result = ObjectWindowBA(p, s.model, sparse);
  for (size_t k = 0; k < s.cameras.size(); ++k) {
    EXPECT_LT(TranslationError(result.frames[k].T_w_c, sparse_result.frames[k].T_w_c), 1e-5);
    EXPECT_LT(TranslationError(result.object_poses[k].T_w_o, sparse_result.object_poses[k].T_w_o), 1e-5);
  }
}

TEST(ObjectWindowBATest, FixedBlocksStayExactlyFixed) {
  std::mt19937 rng(22);
  const Scene s = DrivingScene(10, rng);
  Start start;
  start.fixed_cameras = 1;
  ObjectWindowProblem p = MakeProblem(s, start, rng);
  // The given first pose is off the truth: it stays where it is, bit for bit, and so do fixed points.
  p.frames[0].T_w_c = Perturb(s.cameras[0], 0.01, 0.1, rng);
  p.landmarks[5].fixed = true;
  p.object_points[2].fixed = true;
  AddReprojections(s, 0.5, p, rng);
  const ObjectWindowResult result = ObjectWindowBA(p, s.model, StereoOptions());
  ASSERT_TRUE(result.report.usable);
  EXPECT_EQ(result.frames[0].T_w_c.translation(), p.frames[0].T_w_c.translation());
  EXPECT_EQ(result.frames[0].T_w_c.quaternion().coeffs(), p.frames[0].T_w_c.quaternion().coeffs());
  EXPECT_EQ(result.object_poses[0].T_w_o.translation(), p.object_poses[0].T_w_o.translation());
  EXPECT_EQ(result.object_poses[0].T_w_o.quaternion().coeffs(), p.object_poses[0].T_w_o.quaternion().coeffs());
  EXPECT_EQ(result.landmarks[5].p_w, p.landmarks[5].p_w);
  EXPECT_EQ(result.object_points[2].p_o, p.object_points[2].p_o);
  // The free ones moved.
  EXPECT_GT(TranslationError(result.frames[1].T_w_c, p.frames[1].T_w_c), 1e-3);
  EXPECT_GT(TranslationError(result.object_poses[1].T_w_o, p.object_poses[1].T_w_o), 1e-3);
}

// Few points on the object (two per face, 22 observations in the window) and 2 px noise: the object poses
// are poorly determined frame by frame; the constant-velocity prior (true here) ties them together.
// Measured: from 57 cm / 0.050 rad, without the prior 29 cm / 0.14 rad, with it 7.9 cm / 0.028 rad.
TEST(ObjectWindowBATest, MotionPriorHelpsWithFewNoisyObjectObservations) {
  std::mt19937 rng(23);
  const Scene s = DrivingScene(2, rng);
  Start start;
  start.fixed_cameras = 6;  // the cameras known: only the object is estimated
  start.static_points = false;
  ObjectWindowProblem p = MakeProblem(s, start, rng);
  AddReprojections(s, 2.0, p, rng);
  ObjectBundleOptions options;
  options.pixel_sigma_px = 2.0;
  options.loss.type = LossType::kTrivial;
  options.max_iterations = 100;
  const ObjectWindowResult without = ObjectWindowBA(p, s.model, options);
  options.motion_sigma_rot_rad = 0.005;
  options.motion_sigma_trans_m = 0.05;
  const ObjectWindowResult with = ObjectWindowBA(p, s.model, options);
  ASSERT_TRUE(without.report.usable);
  ASSERT_TRUE(with.report.usable);
  const PoseErrors e_without = Errors(s, without);
  const PoseErrors e_with = Errors(s, with);
  EXPECT_LT(e_with.object_trans_m, 0.5 * e_without.object_trans_m);
  EXPECT_LT(e_with.object_rot_rad, 0.5 * e_without.object_rot_rad);
}

// The angle (rad) at camera k between the rays to the estimated and the true object centre.
double BearingErrorRad(const Scene& s, size_t k, const SE3d& T_w_o) {
  const Eigen::Vector3d estimated = s.cameras[k].inverse() * T_w_o.translation();
  const Eigen::Vector3d truth = s.cameras[k].inverse() * s.object[k].translation();
  return std::acos(std::clamp(estimated.normalized().dot(truth.normalized()), -1.0, 1.0));
}

double MeanBearingErrorRad(const Scene& s, const std::vector<ObjectPose>& poses) {
  double sum = 0.0;
  for (size_t k = 0; k < poses.size(); ++k) sum += BearingErrorRad(s, k, poses[k].T_w_o);
  return sum / static_cast<double>(poses.size());
}

// No points: the detection boxes alone (1 px noise) move perturbed object poses towards the truth. A box
// measures 4 of the 6 degrees of freedom of its pose: the direction to the object, and its extents, which a
// change of distance, heading and pitch can trade against each other. So one box per pose of a moving
// object fixes the direction to it: measured, the mean bearing error falls from 0.022 rad to 0.0019 rad
// (over seeds 24 to 35 always by 8 to 28 times), while the distance stays loose (47 cm -> 43 cm here).
// The next test fixes the rest with several views of one pose.
TEST(ObjectWindowBATest, BoxCostAlonePullsTheObjectPoseToTheTruth) {
  std::mt19937 rng(24);
  // 12 m ahead: the boxes stay inside the image.
  const Scene s = DrivingScene(0, rng, CarMotion(), CarAhead(12.0));
  Start start;
  start.fixed_cameras = 6;
  start.static_points = false;
  start.object_points = false;
  start.fix_first_object_pose = false;
  start.object_rot_rad = 0.02;
  ObjectWindowProblem p = MakeProblem(s, start, rng);
  AddBoxes(s, 1.0, p, rng);
  ASSERT_EQ(p.boxes.size(), 6u);
  ObjectBundleOptions options;
  // Off by default: nothing to optimise.
  const ObjectWindowResult off = ObjectWindowBA(p, s.model, options);
  EXPECT_EQ(off.report.message, "nothing to optimise");
  EXPECT_EQ(std::count(off.box_inliers.begin(), off.box_inliers.end(), true), 0);

  options.box_sigma_px = 1.0;
  const ObjectWindowResult result = ObjectWindowBA(p, s.model, options);
  ASSERT_TRUE(result.report.usable) << result.report.message;
  const double bearing_before = MeanBearingErrorRad(s, p.object_poses);
  const double bearing_after = MeanBearingErrorRad(s, result.object_poses);
  EXPECT_LT(bearing_after, 0.2 * bearing_before);
  EXPECT_EQ(std::count(result.box_inliers.begin(), result.box_inliers.end(), true), 6);
}

// A parked car seen from the driving camera: its 6 poses are tied to one by identity motion priors, and its
// 6 boxes from viewpoints 5 m apart locate it, the depth by triangulation of the bearings. A weak cue: over
// the seeds 28 to 39 the solution (converged, at the cost the noise predicts) was 1.5 mm to 30 cm from the
// truth, median 4 cm; this seed gives a typical 4.6 cm and 0.005 rad, from 49 cm and 0.039 rad.
TEST(ObjectWindowBATest, BoxesFromAMovingCameraLocateAParkedObject) {
  std::mt19937 rng(29);
  // Parked 4 m to the right, 14 m ahead at the start and 9 m at the end: the bearing to it turns by 8
  // degrees, and the boxes stay inside the image.
  const Scene s = DrivingScene(0, rng, SE3d(), CarAhead(14.0, 4.0));
  Start start;
  start.fixed_cameras = 6;
  start.static_points = false;
  start.object_points = false;
  start.fix_first_object_pose = false;
  start.object_rot_rad = 0.02;
  ObjectWindowProblem p = MakeProblem(s, start, rng);
  AddBoxes(s, 1.0, p, rng);
  ASSERT_EQ(p.boxes.size(), 6u);
  for (size_t k = 0; k + 1 < s.object.size(); ++k) {
    p.motion_priors.push_back({kObject, Frame(k), Frame(k + 1), SE3d(), 1e-3, 1e-3});
  }
  ObjectBundleOptions options;
  options.box_sigma_px = 1.0;
  options.max_iterations = 200;
  options.function_tolerance = 1e-10;
  const ObjectWindowResult result = ObjectWindowBA(p, s.model, options);
  ASSERT_TRUE(result.report.usable) << result.report.message;
  const PoseErrors before = Errors(s, p);
  const PoseErrors after = Errors(s, result);
  EXPECT_LT(after.object_trans_m, 0.3 * before.object_trans_m);
  EXPECT_LT(after.object_rot_rad, 0.5 * before.object_rot_rad);
}

// An RGB-D camera (TUM-like, as virtual stereo) looking down at a floor, a wall and a side wall, and a
// box (0.8 x 0.5 x 0.6 m) sliding and turning on the floor 3 m ahead, its top, rear and one side in view.
// Every static and object point is known (fixed): only point-to-plane terms (1312 of them), from depth with
// 5 mm noise and exact normals, estimate the camera and object poses. Measured: cameras from 9.8 cm /
// 0.033 rad to 2.9 mm / 7.8e-4 rad, the object from 12 cm / 0.071 rad to 1.4 mm / 3.0e-3 rad.
TEST(ObjectWindowBATest, PointToPlaneAloneRecoversTheObjectPose) {
  std::mt19937 rng(25);
  Scene s;
  geometry::PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 525.0;
  cam.cx = 319.5;
  cam.cy = 239.5;
  s.model = CameraModel::VirtualStereo(cam, 0.08);
  s.width = cam.width;
  s.height = cam.height;
  for (int k = 0; k < 6; ++k) {
    s.cameras.push_back(SE3d(SO3d::Exp(Eigen::Vector3d(-0.35, 0.02 * k, 0.0)), Eigen::Vector3d(0.05 * k, 0.0, 0.0)));
  }
  std::uniform_real_distribution<double> a(0.0, 1.0);
  // The floor y = 1.2 (normal up, -y), the wall z = 5 (normal -z) and the side wall x = -1.5 (normal +x).
  for (int i = 0; i < 200; ++i) {
    const int plane = i % 3;
    if (plane == 0) {
      s.landmarks.emplace_back(-1.5 + 3.0 * a(rng), 1.2, 1.0 + 4.0 * a(rng));
      s.landmark_normals.emplace_back(0.0, -1.0, 0.0);
    } else if (plane == 1) {
      s.landmarks.emplace_back(-1.5 + 3.0 * a(rng), -1.0 + 2.2 * a(rng), 5.0);
      s.landmark_normals.emplace_back(0.0, 0.0, -1.0);
    } else {
      s.landmarks.emplace_back(-1.5, -1.0 + 2.2 * a(rng), 1.0 + 4.0 * a(rng));
      s.landmark_normals.emplace_back(1.0, 0.0, 0.0);
    }
  }
  s.size = {0.8, 0.5, 0.6};
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.08, 0.0, 0.0, 0.0, 0.05, 0.0;
  AddObjectTrack(s, SE3d(SO3d::Exp(Eigen::Vector3d(0.0, 0.8, 0.0)), Eigen::Vector3d(0.4, 0.95, 2.5)), SE3d::Exp(xi));
  AddBoxPoints(s, 30, rng);

  Start start;
  start.fix_points = true;
  start.fix_first_object_pose = false;  // the known points fix the object frame
  start.camera_rot_rad = 0.02;
  start.camera_trans_m = 0.05;
  start.object_rot_rad = 0.05;
  start.object_trans_m = 0.1;
  ObjectWindowProblem p = MakeProblem(s, start, rng);
  std::normal_distribution<double> depth_noise(0.0, 0.005);
  // The depth image's point: along the ray, at the measured depth.
  const auto measure = [&](const Eigen::Vector3d& p_c) { return p_c * (1.0 + depth_noise(rng) / p_c.z()); };
  for (size_t k = 0; k < s.cameras.size(); ++k) {
    const SO3d R_c_w = s.cameras[k].so3().inverse();
    for (size_t i = 0; i < s.landmarks.size(); ++i) {
      if (const auto p_c = Visible(s, k, s.landmarks[i])) {
        p.point_to_plane.push_back(
            {Frame(k), std::nullopt, p.landmarks[i].id, measure(*p_c), R_c_w * s.landmark_normals[i]});
      }
    }
    for (size_t i = 0; i < s.object_points.size(); ++i) {
      if (const auto p_c = VisibleObjectPoint(s, k, i)) {
        p.point_to_plane.push_back({Frame(k), kObject, p.object_points[i].id, measure(*p_c),
                                    R_c_w * (s.object[k].so3() * s.object_normals[i])});
      }
    }
  }
  ObjectBundleOptions options;
  options.point_to_plane_sigma_m = 0.005;
  options.loss.type = LossType::kTrivial;
  options.max_iterations = 50;
  const ObjectWindowResult result = ObjectWindowBA(p, s.model, options);
  ASSERT_TRUE(result.report.usable) << result.report.message;
  const PoseErrors before = Errors(s, p);
  const PoseErrors after = Errors(s, result);
  EXPECT_LT(after.object_trans_m, 0.05 * before.object_trans_m);
  EXPECT_LT(after.object_rot_rad, 0.1 * before.object_rot_rad);
  EXPECT_LT(after.object_trans_m, 0.005);
  EXPECT_LT(after.object_rot_rad, 0.005);
  EXPECT_LT(after.camera_trans_m, 0.005);
  EXPECT_LT(after.camera_rot_rad, 0.002);
  const auto inliers = std::count(result.point_to_plane_inliers.begin(), result.point_to_plane_inliers.end(), true);
  EXPECT_GT(inliers, 0.9 * static_cast<double>(p.point_to_plane.size()));
  // The 2D:3D ratio only reweighs: with nothing else in the problem the minimum stays where it is.
  options.reprojection_to_point_to_plane_ratio = 4.0;
  const ObjectWindowResult reweighed = ObjectWindowBA(p, s.model, options);
  EXPECT_NEAR(reweighed.final_cost, result.final_cost / 4.0, 1e-3 * result.final_cost);
  for (size_t k = 0; k < s.object.size(); ++k) {
    EXPECT_LT(TranslationError(reweighed.object_poses[k].T_w_o, result.object_poses[k].T_w_o), 1e-4);
  }
}

// Gross mismatches (every tenth dynamic observation off by 19 px) are flagged; the good ones are not.
// Measured: no outlier flagged as an inlier, 130 of the 134 good observations inliers, the object pose
// 2.0 cm / 0.0074 rad off (9.8 mm / 0.0037 rad without the outliers) under the Huber loss.
TEST(ObjectWindowBATest, FlagsGrossDynamicOutliers) {
  std::mt19937 rng(26);
  const Scene s = DrivingScene(15, rng);
  ObjectWindowProblem p = MakeProblem(s, Start(), rng);
  AddReprojections(s, 0.5, p, rng);
  std::vector<bool> is_outlier(p.dynamic_observations.size(), false);
  for (size_t i = 0; i < p.dynamic_observations.size(); i += 10) {
    p.dynamic_observations[i].obs.uv += Eigen::Vector2d(15.0, -12.0);
    is_outlier[i] = true;
  }
  const ObjectWindowResult result = ObjectWindowBA(p, s.model, StereoOptions());
  ASSERT_TRUE(result.report.usable);
  int false_inliers = 0, true_inliers = 0, good = 0;
  for (size_t i = 0; i < is_outlier.size(); ++i) {
    if (is_outlier[i] && result.dynamic_inliers[i]) ++false_inliers;
    if (!is_outlier[i]) {
      ++good;
      if (result.dynamic_inliers[i]) ++true_inliers;
    }
  }
  EXPECT_EQ(false_inliers, 0);
  EXPECT_GT(true_inliers, 0.9 * good);
  EXPECT_LT(Errors(s, result).object_trans_m, 0.05);
}

// At a window edge a pose whose neighbours are gone follows the expected motion from the last one.
TEST(ObjectWindowBATest, MotionPriorAtTheWindowEdge) {
  ObjectWindowProblem p;
  p.frames = {{Frame(0), SE3d(), true}, {Frame(1), SE3d(), true}};
  const SE3d T_w_o0(SO3d::Exp(Eigen::Vector3d(0.1, -0.4, 0.2)), Eigen::Vector3d(1.0, 0.5, 9.0));
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.8, 0.02, -0.01, 0.0, 0.04, 0.01;
  const SE3d H = SE3d::Exp(xi);
  p.object_poses = {{kObject, Frame(0), T_w_o0, true}, {kObject, Frame(1), T_w_o0, false}};
  p.motion_priors = {{kObject, Frame(0), Frame(1), H, 0.01, 0.1}};
  ObjectBundleOptions options;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  const ObjectWindowResult result = ObjectWindowBA(p, CameraModel::Mono(KittiRig().left), options);
  ASSERT_TRUE(result.report.usable);
  EXPECT_LT(TranslationError(result.object_poses[1].T_w_o, T_w_o0 * H), 1e-8);
  EXPECT_LT(RotationErrorRad(result.object_poses[1].T_w_o, T_w_o0 * H), 1e-8);
  EXPECT_EQ(result.report.num_observations, 0);
}

TEST(ObjectWindowBATest, InconsistentIdsAreProgrammerErrors) {
  // Ceres' earlier solves left threads around: re-execute the binary for each death test.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  std::mt19937 rng(27);
  const Scene s = DrivingScene(2, rng);
  ObjectWindowProblem p = MakeProblem(s, Start(), rng);
  AddReprojections(s, 0.5, p, rng);
  const ObjectBundleOptions options = StereoOptions();
  {
    ObjectWindowProblem bad = p;
    bad.frames.push_back(bad.frames[0]);
    EXPECT_DEATH(ObjectWindowBA(bad, s.model, options), "given twice");
  }
  {
    ObjectWindowProblem bad = p;
    bad.dynamic_observations[0].point = LandmarkId(9999);
    EXPECT_DEATH(ObjectWindowBA(bad, s.model, options), "unknown point");
  }
  {
    ObjectWindowProblem bad = p;
    bad.object_poses.pop_back();  // the last frame's observations of the object have no pose
    EXPECT_DEATH(ObjectWindowBA(bad, s.model, options), "no pose of object");
  }
  {
    ObjectWindowProblem bad = p;
    bad.object_poses[0].frame = FrameId(12345);
    EXPECT_DEATH(ObjectWindowBA(bad, s.model, options), "unknown frame");
  }
}

TEST(ObjectBundleOptionsTest, Validate) {
  ObjectBundleOptions options;
  EXPECT_TRUE(options.Validate().ok());
  EXPECT_FALSE(options.MotionPriorEnabled());
  EXPECT_FALSE(options.BoxesEnabled());
  options.motion_sigma_rot_rad = 0.01;  // one sigma without the other
  EXPECT_FALSE(options.Validate().ok());
  options.motion_sigma_trans_m = 0.1;
  EXPECT_TRUE(options.Validate().ok());
  EXPECT_TRUE(options.MotionPriorEnabled());
  options = ObjectBundleOptions();
  options.reprojection_to_point_to_plane_ratio = 0.0;
  EXPECT_FALSE(options.Validate().ok());
  options = ObjectBundleOptions();
  options.pixel_sigma_px = -1.0;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace dynoflow::optimization
