#include "dynoflow/perception/instance_boxes.h"

#include <gtest/gtest.h>

namespace dynoflow::perception {
namespace {

TEST(InstanceBoxesTest, OneBoxPerInstanceWithinTheBounds) {
  cv::Mat mask(40, 60, CV_32S, cv::Scalar(0));
  mask(cv::Rect(5, 6, 10, 8)).setTo(3);
  mask(cv::Rect(12, 10, 20, 15)).setTo(7);  // overlaps instance 3's box, drawn over it
  mask.at<int>(30, 50) = 9;
  const std::map<int, cv::Rect> boxes = InstanceBoxes(mask, cv::Rect(0, 0, 60, 40));
  ASSERT_EQ(boxes.size(), 3u);
  EXPECT_EQ(boxes.at(3), cv::Rect(5, 6, 10, 8));
  EXPECT_EQ(boxes.at(7), cv::Rect(12, 10, 20, 15));
  EXPECT_EQ(boxes.at(9), cv::Rect(50, 30, 1, 1));
  // Only the pixels within the bounds are looked at.
  EXPECT_EQ(InstanceBoxes(mask, cv::Rect(0, 0, 40, 28)).count(9), 0u);
}

TEST(InstanceBoxesTest, GuessFollowsTheBoxShiftAndScale) {
  const cv::Size image(320, 240);
  // Shifted by (25, -3): every pixel shifts with it.
  const cv::Rect prev(100, 100, 40, 20);
  const Eigen::Vector2f p(110.0f, 104.0f);
  const Eigen::Vector2f shifted = BoxMotionGuess(p, prev, prev + cv::Point(25, -3), image);
  EXPECT_NEAR(shifted.x(), 135.0f, 1e-4f);
  EXPECT_NEAR(shifted.y(), 101.0f, 1e-4f);
  // Grown 1.5x about its centre (120, 110): the pixel 10 px left of and 6 px above the centre is 15 and 9 px
  // from it.
  const Eigen::Vector2f grown = BoxMotionGuess(p, prev, cv::Rect(90, 95, 60, 30), image);
  EXPECT_NEAR(grown.x(), 105.0f, 1e-4f);
  EXPECT_NEAR(grown.y(), 101.0f, 1e-4f);
}

TEST(InstanceBoxesTest, GuessIsAnchoredAtTheSideTheImageDoesNotCut) {
  const cv::Size image(320, 240);
  // Leaving the image at the left, 10 px a frame: its right side moves with it, its width shrinks.
  const Eigen::Vector2f left =
      BoxMotionGuess({30.0f, 110.0f}, cv::Rect(0, 100, 50, 20), cv::Rect(0, 100, 40, 20), image);
  EXPECT_NEAR(left.x(), 20.0f, 1e-4f);
  EXPECT_NEAR(left.y(), 110.0f, 1e-4f);
  // Entering at the right while coming nearer: the height scales (20 -> 30 px about the middle row), the
  // left side anchors the columns.
  const Eigen::Vector2f right =
      BoxMotionGuess({310.0f, 110.0f}, cv::Rect(300, 100, 20, 20), cv::Rect(280, 95, 40, 30), image);
  EXPECT_NEAR(right.x(), 295.0f, 1e-4f);
  EXPECT_NEAR(right.y(), 110.0f, 1e-4f);
  // Cut at the top and the bottom: the width scales; cut everywhere: no scale.
  const Eigen::Vector2f tall =
      BoxMotionGuess({115.0f, 120.0f}, cv::Rect(100, 0, 20, 240), cv::Rect(90, 0, 40, 240), image);
  EXPECT_NEAR(tall.x(), 120.0f, 1e-4f);
  EXPECT_NEAR(tall.y(), 120.0f, 1e-4f);
  const cv::Rect whole(0, 0, 320, 240);
  const Eigen::Vector2f all = BoxMotionGuess({110.0f, 120.0f}, whole, whole, image);
  EXPECT_NEAR(all.x(), 110.0f, 1e-4f);
  EXPECT_NEAR(all.y(), 120.0f, 1e-4f);
}

}  // namespace
}  // namespace dynoflow::perception
