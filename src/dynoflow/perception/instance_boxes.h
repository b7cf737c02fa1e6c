#pragma once
// The 2D boxes of an instance mask's instances, and how a box's motion between two frames carries a pixel
// of its instance: a guess for where a point is now when the dense flow lost it.

#include <map>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace dynoflow::perception {

// Each instance's box (the pixels of ids > 0) in `mask` (CV_32S), whose instances lie within `bounds`.
std::map<int, cv::Rect> InstanceBoxes(const cv::Mat& mask, const cv::Rect& bounds);

// Where pixel p of an instance whose box was `prev` lies now that its box is `cur` (both in an image of
// `image` size): the similarity between the boxes, scaled by their heights (by their widths where the image
// cuts a height; neither where it cuts both; within 0.5-2), and on each axis anchored at the side that the
// image does not cut (the middle when it cuts neither or both).
Eigen::Vector2f BoxMotionGuess(const Eigen::Vector2f& p, const cv::Rect& prev, const cv::Rect& cur,
                               const cv::Size& image);

}  // namespace dynoflow::perception
