#include "dynoflow/pipeline/depth_source.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "dynoflow/common/check.h"
#include "dynoflow/flow/dense_flow.h"

namespace dynoflow::pipeline {

geometry::PinholeCamera ScaledCamera(const geometry::PinholeCamera& camera, double scale) {
  geometry::PinholeCamera c;
  c.width = static_cast<int>(std::lround(camera.width * scale));
  c.height = static_cast<int>(std::lround(camera.height * scale));
  c.fx = camera.fx * scale;
  c.fy = camera.fy * scale;
  c.cx = (camera.cx + 0.5) * scale - 0.5;
  c.cy = (camera.cy + 0.5) * scale - 0.5;
  return c;
}

DepthSource::DepthSource(const io::SequenceInfo& info, odometry::OdometryMode mode, double scale)
    : info_(info), mode_(mode), scale_(scale), camera_(ScaledCamera(info.left, scale)) {
  DYNOFLOW_CHECK(scale > 0.0 && scale <= 1.0) << "depth scale must be in (0, 1], got " << scale;
  if (mode == odometry::OdometryMode::kMono) {
    unavailable_reason_ = "monocular: no metric depth";
  } else if (mode == odometry::OdometryMode::kStereo && !info.stereo->IsRectified()) {
    unavailable_reason_ = "unrectified stereo: no dense disparity";
  }
  if (!available() || mode != odometry::OdometryMode::kStereo) return;
  // Disparities up to f b / 2 m; block 5, smoothness P1 = 8 * 25, P2 = 32 * 25 (OpenCV's recipe for grey).
  const int max_disparity = static_cast<int>(camera_.fx * info.stereo->Baseline() / 2.0);
  const int num_disparities = std::clamp((max_disparity + 15) / 16 * 16, 16, 256);
  stereo_ = cv::StereoSGBM::create(0, num_disparities, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2,
                                   cv::StereoSGBM::MODE_SGBM_3WAY);
}

cv::Mat DepthSource::Compute(const io::FrameInput& frame, std::optional<cv::Range> rows) const {
  DYNOFLOW_CHECK(available()) << "no dense depth: " << unavailable_reason_;
  const cv::Size size(camera_.width, camera_.height);
  if (mode_ == odometry::OdometryMode::kRgbd) {
    if (scale_ == 1.0) return frame.depth;
    cv::Mat depth;
    // Nearest: averaging would invent depths between the two sides of an edge.
    cv::resize(frame.depth, depth, size, 0, 0, cv::INTER_NEAREST);
    return depth;
  }
  cv::Mat left = flow::ToGrey(frame.left), right = flow::ToGrey(frame.right);
  if (scale_ != 1.0) {
    cv::resize(left, left, size, 0, 0, cv::INTER_AREA);
    cv::resize(right, right, size, 0, 0, cv::INTER_AREA);
  }
  cv::Mat depth(size, CV_32F, cv::Scalar(0));
  // The band matched: the rows asked for and a margin (SGBM's 3-way mode also aggregates vertically).
  constexpr int kMargin = 32;
  const int r0 = rows ? std::max(0, rows->start - kMargin) : 0;
  const int r1 = rows ? std::min(size.height, rows->end + kMargin) : size.height;
  if (rows && rows->empty()) return depth;
  cv::Mat disparity;
  stereo_->compute(left.rowRange(r0, r1), right.rowRange(r0, r1), disparity);  // CV_16S, 16 x d
  const double fb = camera_.fx * info_.stereo->Baseline();
  // The rectified principal points differ by cx_l - cx_r, which the disparity includes.
  const double cx_shift = (info_.stereo->left.cx - info_.stereo->right.cx) * scale_;
  for (int y = 0; y < disparity.rows; ++y) {
    const int16_t* d = disparity.ptr<int16_t>(y);
    float* z = depth.ptr<float>(r0 + y);
    for (int x = 0; x < disparity.cols; ++x) {
      const double disp = d[x] / 16.0 - cx_shift;
      if (d[x] > 0 && disp > 0.0) z[x] = static_cast<float>(fb / disp);
    }
  }
  return depth;
}

cv::Mat SharedFrameDepth::Get(const io::FrameInput& frame) {
  if (frame_ != frame.id) {
    depth_ = source_.Compute(frame);
    frame_ = frame.id;
  }
  return depth_;
}

}  // namespace dynoflow::pipeline
