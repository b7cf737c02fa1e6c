#include "dynoflow/pipeline/depth_source.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tests/support/kitti_rig.h"

namespace dynoflow::pipeline {
namespace {

// A textured fronto-parallel plane seen by the KITTI-like rig with a constant disparity of 32 px
// (f b / 32 = 12.1 m).
struct PlaneScene {
  static constexpr int kDisparity = 32;
  io::SequenceInfo info;
  io::FrameInput frame;

  PlaneScene() {
    const geometry::StereoRig rig = test::KittiRig();
    info.left = rig.left;
    info.stereo = rig;
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> grey(0, 255);
    cv::Mat texture(rig.left.height / 4, (rig.left.width + 2 * kDisparity) / 4 + 1, CV_8U);
    for (int r = 0; r < texture.rows; ++r) {
      for (int c = 0; c < texture.cols; ++c) texture.at<uint8_t>(r, c) = static_cast<uint8_t>(grey(rng));
    }
    cv::Mat wide;
    cv::resize(texture, wide, cv::Size(texture.cols * 4, rig.left.height), 0, 0, cv::INTER_LINEAR);
    // The right image sees each point kDisparity px further left: right(x) = left(x + d).
    frame.left = wide.colRange(kDisparity, kDisparity + rig.left.width).clone();
    frame.right = wide.colRange(2 * kDisparity, 2 * kDisparity + rig.left.width).clone();
  }
};

TEST(DepthSourceTest, StereoDepthOfAPlaneAndOnlyTheRowsAskedFor) {
  const PlaneScene scene;
  const DepthSource source(scene.info, odometry::OdometryMode::kStereo);
  ASSERT_TRUE(source.available());
  const double z_true = scene.info.left.fx * 0.54 / PlaneScene::kDisparity;

  const cv::Mat full = source.Compute(scene.frame);
  ASSERT_EQ(full.type(), CV_32FC1);
  ASSERT_EQ(full.size(), cv::Size(1242, 375));
  const cv::Rect centre(400, 100, 400, 150);
  int valid = 0, close = 0;
  for (int r = centre.y; r < centre.y + centre.height; ++r) {
    for (int c = centre.x; c < centre.x + centre.width; ++c) {
      const float z = full.at<float>(r, c);
      if (z <= 0) continue;
      ++valid;
      if (std::abs(z - z_true) < 0.05 * z_true) ++close;
    }
  }
  EXPECT_GT(valid, 0.95 * centre.area());
  EXPECT_GT(close, 0.95 * valid);

  // Rows 150-200 only: depth there (as matched on a band with a margin), none elsewhere.
  const cv::Mat band = source.Compute(scene.frame, cv::Range(150, 200));
  ASSERT_EQ(band.size(), full.size());
  EXPECT_EQ(cv::countNonZero(band.rowRange(0, 110)), 0);
  EXPECT_EQ(cv::countNonZero(band.rowRange(240, 375)), 0);
  int same = 0, compared = 0;
  for (int r = 150; r < 200; ++r) {
    for (int c = centre.x; c < centre.x + centre.width; ++c) {
      if (full.at<float>(r, c) <= 0) continue;
      ++compared;
      if (std::abs(band.at<float>(r, c) - full.at<float>(r, c)) < 0.05 * z_true) ++same;
    }
  }
  EXPECT_GT(same, 0.95 * compared);
  EXPECT_EQ(cv::countNonZero(source.Compute(scene.frame, cv::Range(10, 10))), 0);
}

TEST(DepthSourceTest, SharedFrameDepthMatchesEachFrameOnce) {
  PlaneScene scene;
  SharedFrameDepth shared(DepthSource(scene.info, odometry::OdometryMode::kStereo, 0.5));
  const cv::Mat first = shared.Get(scene.frame);
  ASSERT_EQ(first.size(), cv::Size(621, 188));
  EXPECT_EQ(shared.Get(scene.frame).data, first.data);  // the same matrix, not matched again
  const cv::Mat own = shared.source().Compute(scene.frame);
  EXPECT_EQ(cv::norm(own, first, cv::NORM_INF), 0.0);
  scene.frame.id = FrameId(1);
  const cv::Mat next = shared.Get(scene.frame);
  EXPECT_NE(next.data, first.data);
  EXPECT_EQ(cv::norm(next, first, cv::NORM_INF), 0.0);  // the same images: the same depth
}

TEST(DepthSourceTest, MonocularAndUnrectifiedStereoHaveNoDepth) {
  PlaneScene scene;
  EXPECT_FALSE(DepthSource(scene.info, odometry::OdometryMode::kMono).available());
  scene.info.stereo->T_l_r =
      geometry::SE3d(geometry::SO3d::Exp(Eigen::Vector3d(0, 0.1, 0)), Eigen::Vector3d(0.54, 0, 0));
  const DepthSource unrectified(scene.info, odometry::OdometryMode::kStereo);
  EXPECT_FALSE(unrectified.available());
  EXPECT_NE(unrectified.UnavailableReason().find("unrectified"), std::string::npos);
}

}  // namespace
}  // namespace dynoflow::pipeline
