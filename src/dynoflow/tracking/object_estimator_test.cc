#include "dynoflow/tracking/object_estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "dynoflow/eval/object_metrics.h"
#include "dynoflow/synth/generator.h"
#include "dynoflow/tracking/track_output.h"

namespace dynoflow::tracking {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using geometry::SE3d;
using geometry::SO3d;

constexpr TimeNs kDt = 100'000'000;  // 10 Hz
constexpr int kId = 5;

double AngleDeg(const SE3d& T) { return T.so3().Log().norm() * 180.0 / M_PI; }
SE3d Yaw(double rad, const Vector3d& t) { return SE3d(SO3d::Exp(Vector3d(0, rad, 0)), t); }

geometry::PinholeCamera MakeCamera() {
  geometry::PinholeCamera c;
  c.width = 320;
  c.height = 240;
  c.fx = c.fy = 300;
  c.cx = 159.5;
  c.cy = 119.5;
  return c;
}

// A 320 x 240 camera looking at one box (object kId, size l x h x w along its x, y, z) in front of a wall
// at 30 m depth (background, label 0). Depth and the flow of the box pixels are exact.
struct BoxScene {
  geometry::PinholeCamera camera = MakeCamera();
  Vector3d size_lwh{4.0, 1.6, 1.5};
  double wall_depth = 30.0;

  // Depth along the optical axis of the box's first hit by the ray of pixel uv, if any.
  std::optional<double> Hit(const SE3d& T_w_c, const SE3d& T_w_o, const Vector2d& uv) const {
    const SE3d T_o_c = T_w_o.inverse() * T_w_c;
    const Vector3d o = T_o_c.translation();
    const Vector3d d = T_o_c.so3() * camera.Unproject(uv);  // unit depth: the ray parameter is the depth
    const Vector3d half(size_lwh.x() / 2, size_lwh.z() / 2, size_lwh.y() / 2);
    double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (std::abs(d(i)) < 1e-12) {
        if (std::abs(o(i)) > half(i)) return std::nullopt;
        continue;
      }
      const double a = (-half(i) - o(i)) / d(i), b = (half(i) - o(i)) / d(i);
      t0 = std::max(t0, std::min(a, b));
      t1 = std::min(t1, std::max(a, b));
    }
    if (t1 < t0 || t0 <= 0) return std::nullopt;
    return t0;
  }

  // Where the box point seen at uv from the previous view is seen from the current one.
  std::optional<Vector2d> Follow(const Vector2d& uv, const SE3d& T_w_c_prev, const SE3d& T_w_o_prev,
                                 const SE3d& T_w_c, const SE3d& T_w_o) const {
    const auto z_prev = Hit(T_w_c_prev, T_w_o_prev, uv);
    if (!z_prev) return std::nullopt;
    const Vector3d p_o = T_w_o_prev.inverse() * (T_w_c_prev * camera.Unproject(uv, *z_prev));
    return camera.Project(T_w_c.inverse() * (T_w_o * p_o));
  }

  // Mask and depth at (T_w_c, T_w_o); with a previous view, the flow previous -> this view of the box.
  ObjectFrameInput Render(TimeNs t_ns, const SE3d& T_w_c, const SE3d& T_w_o, const SE3d* T_w_c_prev = nullptr,
                          const SE3d* T_w_o_prev = nullptr) const {
    ObjectFrameInput f;
    f.t_ns = t_ns;
    f.T_w_c = T_w_c;
    f.instance_mask = cv::Mat(camera.height, camera.width, CV_32S, cv::Scalar(0));
    f.depth = cv::Mat(camera.height, camera.width, CV_32F, cv::Scalar(wall_depth));
    if (T_w_c_prev) f.flow = cv::Mat(camera.height, camera.width, CV_32FC2, cv::Scalar::all(NAN));
    for (int r = 0; r < camera.height; ++r) {
      for (int c = 0; c < camera.width; ++c) {
        const Vector2d uv(c, r);
        if (const auto z = Hit(T_w_c, T_w_o, uv)) {
          f.instance_mask.at<int32_t>(r, c) = kId;
          f.depth.at<float>(r, c) = static_cast<float>(*z);
        }
        if (T_w_c_prev) {
          if (const auto uv_cur = Follow(uv, *T_w_c_prev, *T_w_o_prev, T_w_c, T_w_o)) {
            f.flow.at<cv::Vec2f>(r, c) = cv::Vec2f(static_cast<float>(uv_cur->x() - c),
                                                   static_cast<float>(uv_cur->y() - r));
          }
        }
      }
    }
    f.classes[ObjectId(kId)] = io::ObjectClass::kCar;
    return f;
  }
};

// Adds Gaussian depth noise of `scale` times the model's sigma to the object's pixels of `f`.
void AddDepthNoise(ObjectFrameInput& f, const perception::NoiseModel& noise, double scale, std::mt19937& rng) {
  std::normal_distribution<double> unit;
  for (int r = 0; r < f.depth.rows; ++r) {
    for (int c = 0; c < f.depth.cols; ++c) {
      if (f.instance_mask.at<int32_t>(r, c) != kId) continue;
      float& z = f.depth.at<float>(r, c);
      z = static_cast<float>(z + scale * noise.DepthSigma(z) * unit(rng));
    }
  }
}

ObjectEstimatorOptions BoxOptions() {
  ObjectEstimatorOptions o;
  o.up_w = Vector3d(0, -1, 0);
  return o;
}

TEST(ObjectEstimatorTest, OptionsValidate) {
  EXPECT_TRUE(ObjectEstimatorOptions().Validate().ok());
  ObjectEstimatorOptions o;
  o.noise = perception::NoiseModel::Monocular(0.5);
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.grid_step_px = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.min_depth_band_m = 2.0;
  o.max_depth_band_m = 1.0;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.up_w = Vector3d(0, -2, 0);
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.centre_shift_fraction = 1.5;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.moving_min_lr = o.stationary_max_lr - 1.0;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.box_noise_pull = -1.0;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.occluder_margin_px = -1;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.min_seen_vehicle_side_share = 1.5;
  EXPECT_FALSE(o.Validate().ok());
  o = ObjectEstimatorOptions();
  o.max_tilt_deg = 0.0;
  EXPECT_FALSE(o.Validate().ok());
}

// A box moved by a known motion, seen by a moving camera: the estimated world motion is that motion, from
// dense flow and from point tracks alike.
TEST(ObjectEstimatorTest, BoxMovedByKnownMotionGivesThatMotion) {
  const BoxScene scene;
  const SE3d T_w_c0 = SE3d();
  const SE3d T_w_c1 = Yaw(0.01, Vector3d(0.2, 0.0, 0.5));
  const SE3d T_w_o0 = Yaw(0.5, Vector3d(1.0, 0.5, 10.0));
  Vector6d xi_o;
  xi_o << 0.5, 0.0, 0.05, 0.0, 0.04, 0.0;  // 0.5 m forward, a little sideways, 0.04 rad yaw
  const SE3d T_w_o1 = T_w_o0 * SE3d::Exp(xi_o);
  const SE3d H_w_true = T_w_o1 * T_w_o0.inverse();

  const ObjectFrameInput f0 = scene.Render(0, T_w_c0, T_w_o0);
  ObjectFrameInput f1 = scene.Render(kDt, T_w_c1, T_w_o1, &T_w_c0, &T_w_o0);

  for (const bool use_tracks : {false, true}) {
    SCOPED_TRACE(use_tracks ? "point tracks" : "dense flow");
    ObjectFrameInput in1 = f1;
    if (use_tracks) {
      // Exact tracks from sub-pixel positions on a 3 px grid over the box, no dense flow.
      for (int r = 0; r < f0.instance_mask.rows; r += 3) {
        for (int c = 0; c < f0.instance_mask.cols; c += 3) {
          const Vector2d uv(c + 0.3, r + 0.3);
          if (const auto uv_cur = scene.Follow(uv, T_w_c0, T_w_o0, T_w_c1, T_w_o1)) {
            in1.tracks.push_back({TrackId(static_cast<int64_t>(in1.tracks.size())), uv, *uv_cur});
          }
        }
      }
      in1.flow = cv::Mat();
      ASSERT_GT(in1.tracks.size(), 100u);
    }
    ObjectEstimator estimator(scene.camera, BoxOptions());
    const auto e0 = estimator.Process(f0);
    ASSERT_EQ(e0.size(), 1u);
    EXPECT_EQ(e0[0].observation, ObjectObservation::kNew);
    EXPECT_FALSE(e0[0].H_w.has_value());
    const auto e1 = estimator.Process(in1);
    ASSERT_EQ(e1.size(), 1u);
    const ObjectEstimate& e = e1[0];
    EXPECT_EQ(e.observation, ObjectObservation::kTracked);
    ASSERT_TRUE(e.H_w.has_value());
    const SE3d err = *e.H_w * H_w_true.inverse();
    EXPECT_LT(err.translation().norm(), 2e-3);
    EXPECT_LT(AngleDeg(err), 0.02);
    EXPECT_NEAR(AngleDeg(*e.H_w), 0.04 * 180 / M_PI, 0.02);
    EXPECT_GT(e.num_inliers, 0.9 * e.num_correspondences);
    // The object-frame motion is the world motion seen from the previous object frame.
    ASSERT_TRUE(e.motion_o.has_value());
    const SE3d H_back = e0[0].state.T_w_o * *e.motion_o * e0[0].state.T_w_o.inverse();
    EXPECT_LT((H_back.matrix() - e.H_w->matrix()).norm(), 1e-9);
  }
}

// A car smaller than the class prior (3.0 x 1.5 m against 3.88 x 1.63 m). Seen from a corner, both side
// faces are seen whole and the box keeps the measured sides; seen face-on from behind, the length is hidden
// behind the back face and grown to the prior, away from the camera; with depth too noisy to trust at that
// range (stereo at 25 m), a corner view is completed as well.
TEST(ObjectEstimatorTest, SidesSeenWholeAreNotGrownToTheClassPrior) {
  BoxScene scene;
  scene.size_lwh = Vector3d(3.0, 1.5, 1.4);
  const auto first_box = [&](const SE3d& T_w_o, const perception::NoiseModel& noise) {
    ObjectEstimatorOptions o = BoxOptions();
    o.noise = noise;
    o.box_noise_pull = 0.0;  // the depth is exact here: nothing to pull (NoisyDepthDoesNotPullTheBox...)
    ObjectEstimator estimator(scene.camera, o);
    const auto e = estimator.Process(scene.Render(0, SE3d(), T_w_o));
    EXPECT_EQ(e.size(), 1u);
    return e.empty() ? ObjectState{} : e[0].state;
  };
  const perception::NoiseModel rgbd = ObjectEstimatorOptions().noise;

  const SE3d corner = Yaw(0.6, Vector3d(1.0, 0.5, 8.0));
  const ObjectState seen_whole = first_box(corner, rgbd);
  // The 1 % quantiles trim the far end of the obliquely seen short face (fewer points): up to ~0.1 m.
  EXPECT_NEAR(seen_whole.size.x(), 3.0, 0.15);
  EXPECT_NEAR(seen_whole.size.y(), 1.5, 0.15);
  EXPECT_LT(seen_whole.size.y(), 1.55);  // not the prior's 1.63
  EXPECT_LT((seen_whole.T_w_o.translation() - corner.translation()).norm(), 0.1);

  // From behind: the box x axis points away from the camera.
  const SE3d behind = Yaw(-M_PI / 2, Vector3d(0.0, 0.5, 8.0));
  const ObjectState face_on = first_box(behind, rgbd);
  EXPECT_NEAR(face_on.size.x(), 3.88, 0.05);
  EXPECT_NEAR(face_on.size.y(), 1.5, 0.1);
  // Grown away from the camera: the centre lies behind the back face at 8 - 1.5 m by half the prior.
  EXPECT_NEAR(face_on.T_w_o.translation().z(), 8.0 - 1.5 + 3.88 / 2, 0.1);

  // A car seen whole from that corner, but much shorter than a car: its length is taken as cut, unless
  // the share is off.
  scene.size_lwh = Vector3d(2.7, 1.5, 1.4);
  EXPECT_NEAR(first_box(corner, rgbd).size.x(), 3.88, 0.01);
  {
    ObjectEstimatorOptions o = BoxOptions();
    o.noise = rgbd;
    o.box_noise_pull = 0.0;
    o.min_seen_vehicle_side_share = 0.0;
    ObjectEstimator estimator(scene.camera, o);
    const auto e = estimator.Process(scene.Render(0, SE3d(), corner));
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NEAR(e[0].state.size.x(), 2.7, 0.15);
  }
  scene.size_lwh = Vector3d(3.0, 1.5, 1.4);

  const SE3d far_corner = Yaw(0.6, Vector3d(3.0, 0.5, 25.0));
  const ObjectState noisy = first_box(far_corner, perception::NoiseModel::Stereo(0.5, 0.5, scene.camera.fx, 0.54));
  EXPECT_NEAR(noisy.size.x(), 3.88, 0.05);
}

// A car 22 m ahead seen from behind through stereo depth noise (sigma 1.5 m there): the box quantiles of
// the raw points put its back face well in front of the car; pulled along their rays by three sigma, the
// points put it within a few centimetres.
TEST(ObjectEstimatorTest, NoisyDepthDoesNotPullTheBoxTowardsTheCamera) {
  const BoxScene scene;
  const SE3d behind = Yaw(-M_PI / 2, Vector3d(0.0, 0.5, 24.0));  // box x axis away from the camera
  const double back_face = 24.0 - scene.size_lwh.x() / 2;
  ObjectFrameInput f = scene.Render(0, SE3d(), behind);
  const perception::NoiseModel stereo = perception::NoiseModel::Stereo(0.5, 0.5, scene.camera.fx, 0.54);
  std::mt19937 rng(7);
  AddDepthNoise(f, stereo, 1.0, rng);
  const auto back_face_of = [&](double pull, bool noise_aware = false) {
    ObjectEstimatorOptions o = BoxOptions();
    o.noise = stereo;
    o.box_noise_pull = pull;
    o.noise_aware_extents = noise_aware;
    ObjectEstimator estimator(scene.camera, o);
    const auto e = estimator.Process(f);
    EXPECT_EQ(e.size(), 1u);
    return e.empty() ? 0.0 : e[0].state.T_w_o.translation().z() - e[0].state.size.x() / 2;
  };
  EXPECT_LT(back_face_of(0.0), back_face - 1.0);
  EXPECT_LT(back_face_of(2.0), back_face - 0.4);  // the Gaussian tails reach past 2 sigma
  EXPECT_NEAR(back_face_of(3.0), back_face, 0.2);
  // Through the noise, from this one view: the ends of a face seen head-on scatter about it by up to about
  // its noise (BlurredUniformEnds); across a sequence's views the stereo boxes are better this way
  // (docs/RESULTS.md), but not in one view of one face.
  EXPECT_LT(std::abs(back_face_of(0.0, true) - back_face), 1.5);
}

// A parked car seen from a corner through noisy stereo depth from a camera that drives towards it keeps
// the yaw of its faces; a car driving across the view takes its heading from its travel.
TEST(ObjectEstimatorTest, ParkedAndDrivingCarsGetTheirYaw) {
  const BoxScene scene;
  const perception::NoiseModel stereo = perception::NoiseModel::Stereo(0.5, 0.5, scene.camera.fx, 0.54);
  std::mt19937 rng(3);
  const auto yaw_error_deg = [&](const auto& pose, const auto& camera, double noise) {
    ObjectEstimatorOptions o = BoxOptions();
    o.noise = stereo;
    ObjectEstimator estimator(scene.camera, o);
    double error = 0.0;
    for (int k = 0; k < 10; ++k) {
      const SE3d T_w_c_prev = camera(k - 1), T_w_o_prev = pose(k - 1);
      ObjectFrameInput f = k == 0 ? scene.Render(0, camera(k), pose(k))
                                  : scene.Render(k * kDt, camera(k), pose(k), &T_w_c_prev, &T_w_o_prev);
      AddDepthNoise(f, stereo, noise, rng);
      const auto e = estimator.Process(f);
      if (e.size() != 1u) return 180.0;
      // The box x axis against the car's, modulo a half turn (a box has no front).
      const double a = std::abs((pose(k).so3().inverse() * e[0].state.T_w_o.so3()).Log().y()) * 180.0 / M_PI;
      error = std::min(a, 180.0 - a);
    }
    return error;
  };
  const SE3d parked = Yaw(0.6, Vector3d(1.5, 0.5, 10.0));
  EXPECT_LT(yaw_error_deg([&](int) { return parked; }, [](int k) { return SE3d(SO3d(), Vector3d(0, 0, 0.3 * k)); }, 1.0),
            10.0);
  EXPECT_LT(yaw_error_deg([](int k) { return Yaw(0.0, Vector3d(-3.0 + 0.3 * k, 0.5, 12.0)); },
                          [](int) { return SE3d(); }, 0.0),
            1.0);
}

// The heading follows the travel only once a tracked frame showed the motion clearly (a likelihood ratio
// above moving_min_lr): a box sliding sideways at 0.3 m a frame turns its x axis to its travel; with the
// evidence threshold out of reach its x axis stays along its longer side.
TEST(ObjectEstimatorTest, HeadingFollowsTheTravelOnlyOnceTheMotionWasClear) {
  const BoxScene scene;
  const SE3d T_w_c;
  const auto pose = [](int k) { return Yaw(0.0, Vector3d(-1.0, 0.5, 12.0 - 0.3 * k)); };  // along -z: sideways
  const auto x_axis_along_travel = [&](double moving_min_lr) {
    ObjectEstimatorOptions o = BoxOptions();
    o.moving_min_lr = moving_min_lr;
    ObjectEstimator estimator(scene.camera, o);
    std::optional<bool> along;
    for (int k = 0; k < 8; ++k) {
      const SE3d T_w_o = pose(k), T_w_o_prev = pose(k - 1);
      const auto e = estimator.Process(k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                              : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c, &T_w_o_prev));
      EXPECT_EQ(e.size(), 1u) << "frame " << k;
      if (e.size() != 1u) return along;
      EXPECT_FALSE(e[0].stationary) << "frame " << k;
      const Vector3d x_w = e[0].state.T_w_o.so3() * Vector3d::UnitX();
      along = std::abs(x_w.z()) > std::abs(x_w.x());
    }
    return along;
  };
  EXPECT_EQ(x_axis_along_travel(ObjectEstimatorOptions().moving_min_lr), std::optional<bool>(true));
  EXPECT_EQ(x_axis_along_travel(1e12), std::optional<bool>(false));
}

// A car whose lower half is hidden by a nearer object: it goes on behind the occluder, and its height is
// grown to the class prior beyond the occluded edge. An instance that only touches it from behind hides
// nothing.
TEST(ObjectEstimatorTest, ObjectHiddenByANearerOneGrowsBehindIt) {
  BoxScene scene;
  scene.size_lwh = Vector3d(4.0, 1.6, 1.0);  // lower than the prior (1.53 m): only its visible part counts
  const SE3d behind = Yaw(-M_PI / 2, Vector3d(0.0, 0.0, 10.0));
  const ObjectFrameInput f = scene.Render(0, SE3d(), behind);
  const auto height_with_lower_half_at = [&](float occluder_depth) {
    ObjectFrameInput in = f;
    in.instance_mask = f.instance_mask.clone();
    in.depth = f.depth.clone();
    const cv::Rect box = cv::boundingRect(in.instance_mask == kId);
    const cv::Rect lower(box.x - 5, box.y + box.height / 2, box.width + 10, box.height - box.height / 2 + 5);
    in.instance_mask(lower).setTo(kId + 1);
    in.depth(lower).setTo(occluder_depth);
    ObjectEstimator estimator(scene.camera, BoxOptions());
    for (const ObjectEstimate& e : estimator.Process(in)) {
      if (e.state.id == ObjectId(kId)) return e.state.size.z();
    }
    ADD_FAILURE() << "the car was not estimated";
    return 0.0;
  };
  EXPECT_NEAR(height_with_lower_half_at(20.0f), 0.5, 0.05);  // the other instance lies behind
  EXPECT_NEAR(height_with_lower_half_at(6.0f), 1.53, 0.05);   // in front: cut, grown to the prior
}

// A stereo matcher gives the pixels of a car next to a nearer one that one's depth. The car 14 m ahead is
// hidden on its left by a nearer car 0.3 m in front of its back face (within its depth band), whose depth
// bleeds 3 px into its mask: on those points its box reaches towards the camera, unless the samples that
// close to the nearer instance are dropped.
TEST(ObjectEstimatorTest, DepthOfANearerInstanceAtTheEdgeIsDropped) {
  BoxScene scene;
  const SE3d behind = Yaw(-M_PI / 2, Vector3d(0.0, 0.5, 14.0));
  const double back_face = 14.0 - scene.size_lwh.x() / 2;
  ObjectFrameInput f = scene.Render(0, SE3d(), behind);
  const cv::Rect box = cv::boundingRect(f.instance_mask == kId);
  const cv::Rect nearer(0, box.y - 5, box.x + box.width / 3, box.height + 10);
  f.instance_mask(nearer).setTo(kId + 1);
  f.depth(nearer).setTo(11.7f);
  f.depth(cv::Rect(nearer.br().x, box.y, 3, box.height)).setTo(11.7f);  // the bleeding
  const auto back_face_with_margin = [&](int margin) {
    ObjectEstimatorOptions o = BoxOptions();
    o.occluder_margin_px = margin;
    ObjectEstimator estimator(scene.camera, o);
    for (const ObjectEstimate& e : estimator.Process(f)) {
      if (e.state.id == ObjectId(kId)) return e.state.T_w_o.translation().z() - e.state.size.x() / 2;
    }
    ADD_FAILURE() << "the car was not estimated";
    return 0.0;
  };
  EXPECT_LT(back_face_with_margin(0), back_face - 0.25);
  EXPECT_NEAR(back_face_with_margin(4), back_face, 0.02);
}

// A parked car 40 m ahead and 8 m to the side along the road, seen through stereo depth noise: the noise
// stretches its points along the slanted rays, and their L-shape follows the rays; the camera's optical
// axis is the road's way.
TEST(ObjectEstimatorTest, NoisyVehicleIsBoxedAlongTheView) {
  const BoxScene scene;
  const perception::NoiseModel stereo = perception::NoiseModel::Stereo(0.5, 0.5, scene.camera.fx, 0.54);
  const SE3d parked = Yaw(-M_PI / 2, Vector3d(8.0, 0.5, 40.0));
  const auto worst_yaw_error_deg = [&](bool along_view) {
    double worst = 0.0;
    for (const unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
      std::mt19937 rng(seed);
      ObjectFrameInput f = scene.Render(0, SE3d(), parked);
      AddDepthNoise(f, stereo, 1.0, rng);
      ObjectEstimatorOptions o = BoxOptions();
      o.noise = stereo;
      o.noisy_vehicles_along_view = along_view;
      ObjectEstimator estimator(scene.camera, o);
      const auto e = estimator.Process(f);
      if (e.size() != 1u) return 180.0;
      const double a = std::abs((parked.so3().inverse() * e[0].state.T_w_o.so3()).Log().y()) * 180.0 / M_PI;
      worst = std::max(worst, std::min(a, 180.0 - a));
    }
    return worst;
  };
  EXPECT_GT(worst_yaw_error_deg(false), 10.0);
  EXPECT_LT(worst_yaw_error_deg(true), 1e-6);
}

// The 2D box of an object seen whole is its mask's outer edges; one cut by the image border or hidden in
// part by a nearer instance has none (its mask is not the object's silhouette).
TEST(ObjectEstimatorTest, ImageBoxOnlyForObjectsSeenWhole) {
  BoxScene scene;
  const ObjectFrameInput whole = scene.Render(0, SE3d(), Yaw(-M_PI / 2, Vector3d(0.0, 0.0, 10.0)));
  const auto box_of = [&](const ObjectFrameInput& in) -> std::optional<Eigen::Vector4d> {
    ObjectEstimator estimator(scene.camera, BoxOptions());
    for (const ObjectEstimate& e : estimator.Process(in)) {
      if (e.state.id == ObjectId(kId)) return e.image_box;
    }
    ADD_FAILURE() << "the car was not estimated";
    return std::nullopt;
  };
  const cv::Rect mask_box = cv::boundingRect(whole.instance_mask == kId);
  const std::optional<Eigen::Vector4d> box = box_of(whole);
  ASSERT_TRUE(box.has_value());
  EXPECT_DOUBLE_EQ((*box)[0], mask_box.x - 0.5);
  EXPECT_DOUBLE_EQ((*box)[1], mask_box.y - 0.5);
  EXPECT_DOUBLE_EQ((*box)[2], mask_box.x + mask_box.width - 0.5);
  EXPECT_DOUBLE_EQ((*box)[3], mask_box.y + mask_box.height - 0.5);
  // Cut by the left image border.
  EXPECT_FALSE(box_of(scene.Render(0, SE3d(), Yaw(-M_PI / 2, Vector3d(-5.5, 0.0, 10.0)))).has_value());
  // Its right part behind a nearer instance.
  ObjectFrameInput hidden = whole;
  hidden.instance_mask = whole.instance_mask.clone();
  hidden.depth = whole.depth.clone();
  const cv::Rect right(mask_box.x + mask_box.width / 2, mask_box.y - 5, mask_box.width, mask_box.height + 10);
  hidden.instance_mask(right).setTo(kId + 1);
  hidden.depth(right).setTo(6.0f);
  EXPECT_FALSE(box_of(hidden).has_value());
}

// A car that seems to turn faster than a car can (60 degrees in one 10 Hz frame, the kind of rotation ICP
// finds on the few points of a distant car) is predicted, not tracked; a person may turn that fast.
TEST(ObjectEstimatorTest, ImplausibleTurnOfAVehicleIsRejected) {
  const BoxScene scene;
  const SE3d T_w_c = SE3d();
  const SE3d T_w_o0 = Yaw(0.5, Vector3d(1.0, 0.5, 10.0));
  const SE3d T_w_o1 = T_w_o0 * Yaw(M_PI / 3.0, Vector3d::Zero());
  const ObjectFrameInput f0 = scene.Render(0, T_w_c, T_w_o0);
  ObjectFrameInput f1 = scene.Render(kDt, T_w_c, T_w_o1, &T_w_c, &T_w_o0);
  for (const io::ObjectClass cls : {io::ObjectClass::kCar, io::ObjectClass::kPedestrian}) {
    SCOPED_TRACE(io::ToString(cls));
    ObjectFrameInput in0 = f0, in1 = f1;
    in0.classes[ObjectId(kId)] = in1.classes[ObjectId(kId)] = cls;
    ObjectEstimatorOptions options = BoxOptions();
    options.max_turn_rate_rad_s = 12.0;  // a person: 1.2 rad in 0.1 s passes
    ObjectEstimator estimator(scene.camera, options);
    const auto e0 = estimator.Process(in0);
    ASSERT_EQ(e0.size(), 1u);
    const auto e1 = estimator.Process(in1);
    ASSERT_EQ(e1.size(), 1u);
    if (cls == io::ObjectClass::kCar) {
      EXPECT_EQ(e1[0].observation, ObjectObservation::kPredicted);
      EXPECT_LT(AngleDeg(e1[0].state.T_w_o * e0[0].state.T_w_o.inverse()), 1e-6);  // at rest so far
    } else {
      EXPECT_EQ(e1[0].observation, ObjectObservation::kTracked);
      ASSERT_TRUE(e1[0].H_w.has_value());
      EXPECT_NEAR(AngleDeg(*e1[0].H_w), 60.0, 0.5);
    }
  }
}

// Mask bleeding: a mask grown by 3 px onto the wall behind (20 m further) gives the same points and box as
// the exact mask, and without the depth band the box would swell.
TEST(ObjectEstimatorTest, MaskBleedingOntoBackgroundIsRejected) {
  const BoxScene scene;
  const SE3d T_w_c = SE3d();
  const SE3d T_w_o = Yaw(0.5, Vector3d(0.5, 0.5, 10.0));
  const ObjectFrameInput exact = scene.Render(0, T_w_c, T_w_o);
  ObjectFrameInput bled = exact;
  cv::Mat grown;
  cv::dilate(exact.instance_mask == kId, grown, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)));
  bled.instance_mask = exact.instance_mask.clone();
  bled.instance_mask.setTo(kId, grown);
  ASSERT_GT(cv::countNonZero(bled.instance_mask != exact.instance_mask), 300);

  ObjectEstimator a(scene.camera, BoxOptions()), b(scene.camera, BoxOptions());
  const auto ea = a.Process(exact), eb = b.Process(bled);
  ASSERT_EQ(ea.size(), 1u);
  ASSERT_EQ(eb.size(), 1u);
  EXPECT_EQ(ea[0].num_points, eb[0].num_points);
  EXPECT_LT((ea[0].state.T_w_o.translation() - eb[0].state.T_w_o.translation()).norm(), 1e-9);
  EXPECT_LT((ea[0].state.size - eb[0].state.size).norm(), 1e-9);
  // Every kept point lies on the box: within 1 cm of its true extent.
  const SE3d T_true_est = T_w_o.inverse() * eb[0].state.T_w_o;
  for (const Vector3d& p_o : eb[0].state.points_o) {
    const Vector3d q = T_true_est * p_o;
    EXPECT_LE(std::abs(q.x()), scene.size_lwh.x() / 2 + 0.01);
    EXPECT_LE(std::abs(q.y()), scene.size_lwh.z() / 2 + 0.01);
    EXPECT_LE(std::abs(q.z()), scene.size_lwh.y() / 2 + 0.01);
  }

  ObjectEstimatorOptions no_band = BoxOptions();
  no_band.min_depth_band_m = no_band.max_depth_band_m = 100.0;
  ObjectEstimator c(scene.camera, no_band);
  const auto ec = c.Process(bled);
  ASSERT_EQ(ec.size(), 1u);
  EXPECT_GT(ec[0].num_points, eb[0].num_points);
  EXPECT_GT(ec[0].state.size.maxCoeff(), eb[0].state.size.maxCoeff() + 1.0);
}

// A parked box seen from a camera that drives past it: zero motion, zero velocity, a constant pose.
TEST(ObjectEstimatorTest, StaticObjectHasZeroVelocity) {
  const BoxScene scene;
  const SE3d T_w_o = Yaw(0.3, Vector3d(2.0, 0.5, 14.0));
  ObjectEstimator estimator(scene.camera, BoxOptions());
  std::optional<SE3d> T_w_o_first;
  SE3d T_w_c_prev;
  for (int k = 0; k < 12; ++k) {
    const SE3d T_w_c = Yaw(-0.01 * k, Vector3d(0.0, 0.0, 0.6 * k));
    const ObjectFrameInput f = k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                      : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c_prev, &T_w_o);
    T_w_c_prev = T_w_c;
    const auto estimates = estimator.Process(f);
    ASSERT_EQ(estimates.size(), 1u) << "frame " << k;
    const ObjectEstimate& e = estimates[0];
    if (k == 0) {
      T_w_o_first = e.state.T_w_o;
      continue;
    }
    EXPECT_EQ(e.observation, ObjectObservation::kTracked) << "frame " << k;
    ASSERT_TRUE(e.H_w.has_value());
    EXPECT_LT(e.H_w->translation().norm(), 2e-3) << "frame " << k;
    EXPECT_LT(AngleDeg(*e.H_w), 0.01) << "frame " << k;
    EXPECT_LT(e.state.v_w.norm(), 0.02) << "frame " << k;
    EXPECT_LT(e.state.omega_w.norm(), 2e-3) << "frame " << k;
    // Held still from the second tracked frame on, the frame it is confirmed in (so that the object stage
    // writes its tentative frames at the held pose): exactly no motion.
    EXPECT_EQ(e.stationary, k >= 2) << "frame " << k;
    EXPECT_EQ(e.confirmed, k >= 2) << "frame " << k;
    if (e.stationary) {
      EXPECT_EQ(e.H_w->matrix(), Eigen::Matrix4d::Identity()) << "frame " << k;
    }
  }
}

// A parked box held still, then seen without correspondences through noisy depth: ICP refinds it, and it
// stays where it is held, with no motion (refound_keeps_hold); taking ICP's poses instead moves it by the
// noise.
TEST(ObjectEstimatorTest, HeldObjectThatIcpRefindsStaysHeld) {
  const BoxScene scene;
  const SE3d T_w_o = Yaw(0.3, Vector3d(2.0, 0.5, 14.0));
  const auto run = [&](bool keep_hold) {
    ObjectEstimatorOptions o = BoxOptions();
    o.refound_keeps_hold = keep_hold;
    ObjectEstimator estimator(scene.camera, o);
    std::mt19937 rng(7);
    SE3d T_w_c_prev;
    std::optional<SE3d> held;
    double max_moved = 0.0;
    for (int k = 0; k < 8; ++k) {
      const SE3d T_w_c = Yaw(-0.01 * k, Vector3d(0.0, 0.0, 0.4 * k));
      // Flow (correspondences) in frames 1-3, none from frame 4 on.
      ObjectFrameInput f = k == 0 || k >= 4 ? scene.Render(k * kDt, T_w_c, T_w_o)
                                            : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c_prev, &T_w_o);
      if (k >= 4) AddDepthNoise(f, o.noise, 1.0, rng);
      T_w_c_prev = T_w_c;
      const auto estimates = estimator.Process(f);
      EXPECT_EQ(estimates.size(), 1u) << "frame " << k;
      if (estimates.size() != 1u) return max_moved;
      const ObjectEstimate& e = estimates[0];
      if (k == 3) {
        EXPECT_TRUE(e.stationary);
        held = e.T_w_b;
      }
      if (k < 4) continue;
      EXPECT_EQ(e.observation, ObjectObservation::kRefound) << "frame " << k;
      EXPECT_TRUE(e.H_w.has_value()) << "frame " << k;
      if (e.H_w) max_moved = std::max(max_moved, e.H_w->translation().norm());
      if (keep_hold) {
        // The body stays; its box may still be refined in it.
        EXPECT_TRUE(e.stationary) << "frame " << k;
        EXPECT_LT((e.T_w_b.translation() - held->translation()).norm(), 1e-3) << "frame " << k;
      }
    }
    return max_moved;
  };
  EXPECT_EQ(run(true), 0.0);
  EXPECT_GT(run(false), 1e-3);
}

// A car that drives, stops for six frames and drives on is held still only while it stands: from its second
// still frame until the second frame it moves again (the first of those is still held), and its motion is
// measured whenever it is not held.
TEST(ObjectEstimatorTest, CarThatStopsIsHeldOnlyWhileItStands) {
  const BoxScene scene;
  const SE3d T_w_c = SE3d();
  // 0.3 m a frame (3 m/s) across the view at 12 m; still in frames 5-10.
  const auto travel = [](int k) { return 0.3 * (std::min(k, 4) + std::max(0, k - 10)); };
  const auto pose = [&](int k) { return Yaw(0.0, Vector3d(-3.0 + travel(k), 0.5, 12.0)); };
  ObjectEstimator estimator(scene.camera, BoxOptions());
  for (int k = 0; k < 15; ++k) {
    const SE3d T_w_o = pose(k), T_w_o_prev = pose(k - 1);
    const auto estimates = estimator.Process(k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                                    : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c, &T_w_o_prev));
    ASSERT_EQ(estimates.size(), 1u) << "frame " << k;
    const ObjectEstimate& e = estimates[0];
    if (k == 0) continue;
    ASSERT_EQ(e.observation, ObjectObservation::kTracked) << "frame " << k;
    ASSERT_TRUE(e.H_w.has_value());
    const bool held = k >= 6 && k <= 11;
    EXPECT_EQ(e.stationary, held) << "frame " << k;
    const double moved = e.H_w->translation().norm();
    if (held) {
      EXPECT_EQ(moved, 0.0) << "frame " << k;
    } else {
      EXPECT_NEAR(moved, travel(k) - travel(k - 1), 2e-3) << "frame " << k;
    }
  }
}

// The output pose is the motion filter's, and a measured pose counts as much as its depth is good: a car
// that stops dead, seen with Kinect-like noise at 8 m, stops in the output too; through stereo noise at
// 20 m (sigma_z 1.2 m) the filter carries some of its speed (0.3 m a frame) into the first still frame.
TEST(ObjectEstimatorTest, MeasuredPosesCountAsMuchAsTheirDepthIsGood) {
  const BoxScene scene;
  const SE3d T_w_c = SE3d();
  const auto moved_at_stop = [&](double depth, const perception::NoiseModel& noise) {
    // 0.3 m a frame across the view, still from frame 6 on.
    const auto pose = [&](int k) { return Yaw(0.0, Vector3d(-2.0 + 0.3 * std::min(k, 5), 0.5, depth)); };
    ObjectEstimatorOptions o = BoxOptions();
    o.noise = noise;
    ObjectEstimator estimator(scene.camera, o);
    SE3d previous;
    for (int k = 0; k <= 6; ++k) {
      const SE3d T_w_o = pose(k), T_w_o_prev = pose(k - 1);
      const auto e = estimator.Process(k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                              : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c, &T_w_o_prev));
      if (e.size() != 1u) return -1.0;
      if (k == 6) return (e[0].state.T_w_o.translation() - previous.translation()).norm();
      previous = e[0].state.T_w_o;
    }
    return -1.0;
  };
  const double near = moved_at_stop(8.0, ObjectEstimatorOptions().noise);
  const double far = moved_at_stop(20.0, perception::NoiseModel::Stereo(0.5, 0.5, scene.camera.fx, 0.54));
  EXPECT_GE(near, 0.0);
  EXPECT_LT(near, 0.01);
  EXPECT_GT(far, 0.015);  // 3 mm against 23 mm when written
}

// A moving box hidden for three frames is predicted, then re-found by its id and aligned to its model.
TEST(ObjectEstimatorTest, LostObjectIsPredictedAndRefound) {
  const BoxScene scene;
  const SE3d T_w_c = SE3d();
  auto pose = [](int k) { return Yaw(0.6 + 0.02 * k, Vector3d(-2.0 + 0.25 * k, 0.5, 12.0)); };
  ObjectEstimator estimator(scene.camera, BoxOptions());
  std::vector<SE3d> T_w_o_est(14);
  for (int k = 0; k < 14; ++k) {
    const SE3d T_w_o = pose(k), T_w_o_prev = pose(k - 1);
    ObjectFrameInput f = k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c, &T_w_o_prev);
    const bool hidden = k >= 6 && k <= 8;
    if (hidden) f.instance_mask.setTo(0);
    const auto estimates = estimator.Process(f);
    ASSERT_EQ(estimates.size(), 1u) << "frame " << k;
    const ObjectEstimate& e = estimates[0];
    T_w_o_est[k] = e.state.T_w_o;
    if (hidden) {
      EXPECT_EQ(e.observation, ObjectObservation::kPredicted) << "frame " << k;
    } else if (k == 9) {
      EXPECT_EQ(e.observation, ObjectObservation::kRefound);
    } else if (k > 0) {
      EXPECT_EQ(e.observation, ObjectObservation::kTracked) << "frame " << k;
    }
  }
  // The motion over the gap (frames 5 -> 9) and after it (9 -> 13) are those of the box: over the gap to
  // the accuracy of point-to-point ICP against 5 cm voxel means (~ voxel / box length = 0.7 deg at most);
  // translations within 5 cm (the box centre may move by 2 cm per frame while its extent is refined).
  for (const auto& [a, b, max_deg] : {std::tuple{5, 9, 0.5}, std::tuple{9, 13, 0.02}}) {
    const SE3d err = (T_w_o_est[b] * T_w_o_est[a].inverse()) * (pose(b) * pose(a).inverse()).inverse();
    EXPECT_LT(err.translation().norm(), 0.05) << a << " -> " << b;
    EXPECT_LT(AngleDeg(err), max_deg) << a << " -> " << b;
  }
}

// A bus (12 x 3.4 m side) crosses 10 m in front of the camera, seen a part at a time: its model keeps every
// part it was seen in (voxels coarse enough for a bus's prior to fit the model), so its points span its
// length and its box stays on it while it leaves the image.
TEST(ObjectEstimatorTest, ModelOfABusHoldsAllOfItsSide) {
  BoxScene scene;
  scene.size_lwh = Vector3d(12.0, 3.4, 2.5);
  const SE3d T_w_c = SE3d();
  auto pose = [](int k) { return Yaw(0.0, Vector3d(-9.0 + 0.7 * k, 0.0, 11.25)); };
  // At this camera's resolution a frame gives a few hundred samples of the side: a smaller model (1500
  // voxels) fills as the sequences' 6000 do at theirs.
  ObjectEstimatorOptions options = BoxOptions();
  options.max_model_points = 1500;
  ObjectEstimator estimator(scene.camera, options);
  ObjectEstimate last;
  for (int k = 0; k < 24; ++k) {
    const SE3d T_w_o = pose(k), T_w_o_prev = pose(k - 1);
    ObjectFrameInput f = k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c, &T_w_o_prev);
    f.classes[ObjectId(kId)] = io::ObjectClass::kBus;
    const auto estimates = estimator.Process(f);
    ASSERT_EQ(estimates.size(), 1u) << "frame " << k;
    last = estimates[0];
  }
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  for (const Vector3d& p : last.state.points_o) {
    x_min = std::min(x_min, p.x());
    x_max = std::max(x_max, p.x());
  }
  EXPECT_GT(x_max - x_min, 11.5);
  EXPECT_LT((last.state.T_w_o.translation() - pose(23).translation()).head<2>().norm(), 0.3);
}

// The box of LostObjectIsPredictedAndRefound comes back from behind an occluder rolled by 15 deg about its
// length: ICP aligns it, but an object on the ground does not tilt, so with planar motion that pose is an ICP
// failure and the object stays predicted; without, it is refound as it is.
TEST(ObjectEstimatorTest, RefoundPoseThatTiltsAGroundObjectIsNotTaken) {
  const BoxScene scene;
  const SE3d T_w_c = SE3d();
  auto pose = [](int k) {
    const SE3d T = Yaw(0.6 + 0.02 * k, Vector3d(-2.0 + 0.25 * k, 0.5, 12.0));
    return k < 9 ? T : T * SE3d(SO3d::Exp(Vector3d(15.0 * M_PI / 180.0, 0, 0)), Vector3d::Zero());
  };
  for (const bool planar : {true, false}) {
    SCOPED_TRACE(planar ? "planar motion" : "free motion");
    ObjectEstimatorOptions options = BoxOptions();
    options.planar_motion = planar;
    ObjectEstimator estimator(scene.camera, options);
    for (int k = 0; k < 10; ++k) {
      const SE3d T_w_o = pose(k), T_w_o_prev = pose(k - 1);
      ObjectFrameInput f = k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                  : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c, &T_w_o_prev);
      if (k >= 6 && k <= 8) f.instance_mask.setTo(0);
      const auto estimates = estimator.Process(f);
      ASSERT_EQ(estimates.size(), 1u) << "frame " << k;
      if (k == 9) {
        EXPECT_EQ(estimates[0].observation, planar ? ObjectObservation::kPredicted : ObjectObservation::kRefound);
      }
    }
  }
}

// A car seen in its second frame without correspondences, 4.5 m (more than its length) from where the
// motion filter, without a velocity yet, predicts it: its model is out of ICP's reach and the object is lost.
// Followed from that frame into the next, it moves rigidly and is started again there, where it is; then it
// is tracked.
TEST(ObjectEstimatorTest, LostObjectThatMovesRigidlyIsStartedAgain) {
  const BoxScene scene;
  const SE3d T_w_c = SE3d();
  const double x[] = {-5.5, -1.0, 1.5, 4.0};
  auto pose = [&](int k) { return Yaw(0.0, Vector3d(x[std::max(k, 0)], 0.5, 12.0)); };
  ObjectEstimator estimator(scene.camera, BoxOptions());
  for (int k = 0; k < 4; ++k) {
    const SE3d T_w_o = pose(k), T_w_o_prev = pose(k - 1);
    ObjectFrameInput f = k == 0 ? scene.Render(0, T_w_c, T_w_o)
                                : scene.Render(k * kDt, T_w_c, T_w_o, &T_w_c, &T_w_o_prev);
    if (k == 1) f.flow = cv::Mat();
    const auto estimates = estimator.Process(f);
    ASSERT_EQ(estimates.size(), 1u) << "frame " << k;
    const ObjectEstimate& e = estimates[0];
    const ObjectObservation expected[] = {ObjectObservation::kNew, ObjectObservation::kPredicted,
                                          ObjectObservation::kNew, ObjectObservation::kTracked};
    EXPECT_EQ(e.observation, expected[k]) << "frame " << k;
    if (k >= 2) {
      EXPECT_LT((e.state.T_w_o.translation() - T_w_o.translation()).norm(), 0.3) << "frame " << k;
    }
    if (k == 2) {
      EXPECT_FALSE(e.H_w.has_value());  // a new object has no motion yet
    }
    if (k == 3) {
      ASSERT_TRUE(e.H_w.has_value());
      EXPECT_LT((e.H_w->translation() - Vector3d(2.5, 0.0, 0.0)).norm(), 0.01);
    }
  }
}

// ---- Synthetic sequences with exact ground truth, scored with the eval module. ----

struct SequenceScores {
  eval::ObjectMetrics centre;  // matched by centre distance (2 m gate)
  eval::ObjectMetrics iou;     // matched by 3D IoU (0.25)
};

struct Sequence {
  geometry::PinholeCamera camera;
  std::optional<double> baseline_m;
  std::vector<io::FrameInput> frames;
};

const Sequence& Rendered(const std::string& preset, int frames, uint64_t seed) {
  static std::map<std::string, Sequence> cache;
  auto it = cache.find(preset);
  if (it == cache.end()) {
    synth::SynthOptions options;
    options.preset = preset;
    options.frames = frames;
    options.seed = seed;
    const synth::SceneGenerator generator(options);
    Sequence s;
    s.camera = generator.Info().left;
    if (generator.Info().stereo) s.baseline_m = generator.Info().stereo->Baseline();
    for (int k = 0; k < frames; ++k) s.frames.push_back(generator.Render(k));
    it = cache.emplace(preset, std::move(s)).first;
  }
  return it->second;
}

// Stereo-like depth: z = f b / (d + n) with disparity noise n ~ N(0, sigma_px), and a share of pixels invalid.
cv::Mat NoisyStereoDepth(const cv::Mat& depth, double fb, double sigma_px, double invalid_share, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, sigma_px);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  cv::Mat out = depth.clone();
  for (int r = 0; r < out.rows; ++r) {
    float* z = out.ptr<float>(r);
    for (int c = 0; c < out.cols; ++c) {
      if (!(z[c] > 0)) continue;
      const double d = fb / z[c] + n(rng);
      z[c] = (u(rng) < invalid_share || d <= 0.5) ? 0.0f : static_cast<float>(fb / d);
    }
  }
  return out;
}

SequenceScores RunSequence(const Sequence& seq, const ObjectEstimatorOptions& options,
                           const std::optional<double>& disparity_sigma_px = std::nullopt) {
  ObjectEstimator estimator(seq.camera, options);
  std::mt19937_64 rng(7);
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (size_t k = 0; k < seq.frames.size(); ++k) {
    const io::FrameInput& f = seq.frames[k];
    ObjectFrameInput in;
    in.t_ns = f.t_ns;
    in.instance_mask = f.instance_mask;
    in.depth = disparity_sigma_px
                   ? NoisyStereoDepth(f.depth, seq.camera.fx * *seq.baseline_m, *disparity_sigma_px, 0.05, rng)
                   : f.depth;
    in.T_w_c = *f.T_w_c_gt;
    if (k > 0) in.flow = seq.frames[k - 1].flow_fw;
    for (const io::ObjectGt& o : f.objects_gt) {
      in.classes[o.id] = o.cls;
      gt.push_back({static_cast<int64_t>(k), o.id.value(), o.cls, o.moving, *o.T_w_o, o.size});
    }
    for (const ObjectEstimate& e : estimator.Process(in)) {
      if (e.confirmed) est.push_back(ToObjectTrajectoryRow(e.state, static_cast<int64_t>(k)));
    }
  }
  SequenceScores s;
  eval::ObjectMetricsOptions centre;
  centre.criterion = eval::MatchCriterion::kCentreDistance;
  s.centre = eval::ComputeObjectMetrics(gt, est, centre);
  s.iou = eval::ComputeObjectMetrics(gt, est, eval::ObjectMetricsOptions{});
  return s;
}

void Report(const char* name, const SequenceScores& s) {
  std::printf("%s (centre-distance matching):\n%s", name, s.centre.FormatTable().c_str());
  const eval::ObjectMetrics& m = s.centre;
  std::printf("%s: %lld objects in medians: centre ATE %.4f m, motion %.4f m/frame, %.4f deg/frame; "
              "IoU-matched MOTA %.3f MOTP %.3f\n",
              name, static_cast<long long>(m.medians.num_objects), m.medians.centre_ate_m.value_or(NAN),
              m.medians.motion_trans_rmse_m.value_or(NAN), m.medians.motion_rot_mean_deg.value_or(NAN),
              s.iou.mot.mota.value_or(NAN), s.iou.mot.motp.value_or(NAN));
  ::testing::Test::RecordProperty("medians.centre_ate_m", std::to_string(m.medians.centre_ate_m.value_or(NAN)));
  ::testing::Test::RecordProperty("median_motion_m", std::to_string(m.medians.motion_trans_rmse_m.value_or(NAN)));
  ::testing::Test::RecordProperty("median_motion_deg", std::to_string(m.medians.motion_rot_mean_deg.value_or(NAN)));
}

// Objects seen in >= 20 frames that are matched in at least 80 % of them.
int64_t MostlyMatched(const eval::ObjectMetrics& m) {
  int64_t n = 0;
  for (const eval::ObjectErrors& o : m.objects) {
    if (o.num_frames >= m.min_frames_for_median && o.num_track_frames >= 0.8 * o.num_frames) ++n;
  }
  std::printf("objects matched in >= 80 %% of their frames: %lld of %lld\n", static_cast<long long>(n),
              static_cast<long long>(m.medians.num_objects));
  return n;
}

// The depth noise model of the estimator: disparity_sigma_px for stereo; exact depth is modelled as stereo
// with 0.05 px (RGB-D with a tenth of a Kinect's noise), what remains from sub-pixel depth interpolation.
ObjectEstimatorOptions SynthOptions(const Sequence& seq, double disparity_sigma_px = 0.05) {
  ObjectEstimatorOptions o;
  o.up_w = Vector3d(0, -1, 0);  // the generator's world has y down
  o.noise = seq.baseline_m ? perception::NoiseModel::Stereo(0.5, disparity_sigma_px, seq.camera.fx, *seq.baseline_m)
                           : perception::NoiseModel::Rgbd(0.5, 1.425e-4);
  return o;
}

TEST(ObjectEstimatorSynthTest, DrivingExactInputs) {
  const Sequence& seq = Rendered("driving", 40, 3);
  const SequenceScores s = RunSequence(seq, SynthOptions(seq));
  Report("driving exact", s);
  ASSERT_EQ(s.centre.medians.num_objects, 10);
  // Motion meets the system targets. The centre ATE does not (0.329 m reached, target 0.15 m): most of the
  // ten cars are parked 15-120 m ahead and seen only from behind or in front (a single face), so the box
  // centre rests on the class size prior (3.88 m vs 4.3-4.4 m cars) and on the yaw of a face seen edge-on.
  EXPECT_LE(*s.centre.medians.centre_ate_m, 0.36);
  EXPECT_LE(*s.centre.medians.motion_trans_rmse_m, 0.05);
  EXPECT_LE(*s.centre.medians.motion_rot_mean_deg, 0.3);
  EXPECT_GE(MostlyMatched(s.centre), 9);  // all but one (id 33, 1.6 m off, mostly beyond the 2 m gate)
}

TEST(ObjectEstimatorSynthTest, DrivingNoisyStereoDepth) {
  const Sequence& seq = Rendered("driving", 40, 3);
  const SequenceScores s = RunSequence(seq, SynthOptions(seq, 0.25), 0.25);
  Report("driving noisy depth", s);
  ASSERT_GE(s.centre.medians.num_objects, 9);
  // Reached, not the targets (0.47 m, 0.051 m/frame, 0.050 deg/frame; 1.27 m before the noisy views were
  // pulled along their rays): stereo depth noise grows with z^2 (0.25 px gives sigma_z = 0.26 m at 20 m,
  // 4 m at 80 m) and several cars here are 50-120 m away.
  EXPECT_LE(*s.centre.medians.centre_ate_m, 0.6);
  EXPECT_LE(*s.centre.medians.motion_trans_rmse_m, 0.15);
  EXPECT_LE(*s.centre.medians.motion_rot_mean_deg, 0.3);
  EXPECT_GE(MostlyMatched(s.centre), 6);
}

TEST(ObjectEstimatorSynthTest, IndoorExactInputs) {
  const Sequence& seq = Rendered("indoor", 45, 3);
  const SequenceScores s = RunSequence(seq, SynthOptions(seq));
  Report("indoor exact", s);
  ASSERT_EQ(s.centre.medians.num_objects, 3);
  EXPECT_LE(*s.centre.medians.centre_ate_m, 0.10);  // 0.081 m reached
  EXPECT_LE(*s.centre.medians.motion_trans_rmse_m, 0.05);
  EXPECT_LE(*s.centre.medians.motion_rot_mean_deg, 0.3);
  EXPECT_EQ(MostlyMatched(s.centre), 3);
}

}  // namespace
}  // namespace dynoflow::tracking
