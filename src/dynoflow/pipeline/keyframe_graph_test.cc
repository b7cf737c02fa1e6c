#include "dynoflow/pipeline/keyframe_graph.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/kitti_rig.h"

namespace dynoflow::pipeline {
namespace {

using geometry::SE3d;
using geometry::SO3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// A rectified stereo rig driving 1 m a frame through static points; every second frame is a keyframe. The
// keyframes' poses are given with ~3 cm and ~0.1 deg of noise, the observations are exact plus 0.3 px.
struct Drive {
  odometry::BundleSetup setup;
  std::vector<Eigen::Vector3d> points;
  std::mt19937_64 rng{11};

  Drive() {
    setup.model = optimization::CameraModel::Stereo(test::KittiRig());
    std::uniform_real_distribution<double> x(-12, 12), y(-3, 1.5), z(5, 40);
    for (int i = 0; i < 400; ++i) points.emplace_back(x(rng), y(rng), z(rng));
  }
  static SE3d Truth(int k) { return SE3d(SO3d::Exp(Eigen::Vector3d(0, 0.01 * k, 0)), Eigen::Vector3d(0, 0, 1.0 * k)); }
  std::vector<odometry::StaticObservation> Observe(int k) {
    std::normal_distribution<double> noise(0.0, 0.3);
    std::vector<odometry::StaticObservation> out;
    const auto& K = setup.model.left;
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p_c = Truth(k).inverse() * points[i];
      if (p_c.z() < 1.0) continue;
      optimization::Observation obs;
      obs.uv = Eigen::Vector2d(K.fx * p_c.x() / p_c.z() + K.cx + noise(rng), K.fy * p_c.y() / p_c.z() + K.cy + noise(rng));
      if (obs.uv.x() < 0 || obs.uv.y() < 0 || obs.uv.x() > 1241 || obs.uv.y() > 374) continue;
      obs.uv_right = Eigen::Vector2d(setup.model.RightU(obs.uv.x(), p_c.z()) + noise(rng), obs.uv.y());
      out.push_back({LandmarkId(static_cast<int64_t>(i)), points[i], obs});
    }
    return out;
  }
};

TEST(KeyframeGraphTest, GlobalBundleAdjustmentRefinesKeyframesAndMovesTheFramesBetween) {
  Drive drive;
  KeyframeGraph graph;
  std::normal_distribution<double> t(0.0, 0.03), r(0.0, 0.002);
  std::vector<SE3d> given;
  constexpr int kFrames = 20;
  for (int k = 0; k < kFrames; ++k) {
    const bool keyframe = k % 2 == 0;
    SE3d T = Drive::Truth(k);
    if (k > 0) T = T * SE3d::Exp((Vector6d() << t(drive.rng), t(drive.rng), t(drive.rng), r(drive.rng), r(drive.rng), r(drive.rng)).finished());
    given.push_back(T);
    graph.Add(FrameId(k), T, keyframe, keyframe ? drive.Observe(k) : std::vector<odometry::StaticObservation>());
  }
  EXPECT_EQ(graph.num_keyframes(), 10u);
  GlobalBaOptions options;
  options.enabled = true;
  const GlobalRefinement refined = graph.Optimize(drive.setup, options);
  ASSERT_TRUE(refined.solved);
  EXPECT_EQ(refined.keyframes, 10);
  EXPECT_GT(refined.inliers, 0.95 * refined.observations);
  double error_given = 0.0, error_refined = 0.0;
  for (int k = 2; k < kFrames; k += 2) {
    error_given += (given[k].translation() - Drive::Truth(k).translation()).norm();
    error_refined += ((refined.corrections.at(FrameId(k)) * given[k]).translation() - Drive::Truth(k).translation()).norm();
  }
  EXPECT_LT(error_refined, 0.2 * error_given) << error_given << " -> " << error_refined;
  // A frame between keyframes keeps its pose relative to the keyframe before it.
  for (int k = 1; k < kFrames; k += 2) {
    const SE3d before = given[k - 1].inverse() * given[k];
    const SE3d after = (refined.corrections.at(FrameId(k - 1)) * given[k - 1]).inverse() *
                       (refined.corrections.at(FrameId(k)) * given[k]);
    EXPECT_LT((before.matrix() - after.matrix()).norm(), 1e-9) << "frame " << k;
  }
}

TEST(KeyframeGraphTest, OneKeyframeIsNotSolved) {
  Drive drive;
  KeyframeGraph graph;
  graph.Add(FrameId(0), SE3d(), true, drive.Observe(0));
  graph.Add(FrameId(1), Drive::Truth(1), false, {});
  const GlobalRefinement refined = graph.Optimize(drive.setup, GlobalBaOptions());
  EXPECT_FALSE(refined.solved);
  EXPECT_EQ(refined.corrections.size(), 2u);
  EXPECT_LT(refined.corrections.at(FrameId(1)).Log().norm(), 1e-12);
}

}  // namespace
}  // namespace dynoflow::pipeline
