#pragma once
// Dense metric depth of the left image for the pipeline stages that need it per pixel (the object stage,
// class-agnostic motion segmentation): the RGB-D image, or SGBM disparities of a rectified stereo pair.
// Optionally at a reduced resolution (scale < 1), for stages that do not need every pixel.

#include <optional>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "dynoflow/geometry/camera.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/odometry/odometry_options.h"

namespace dynoflow::pipeline {

class DepthSource {
 public:
  // `mode` is the camera mode the odometry resolved to; `scale` in (0, 1] the output resolution relative to
  // the left image. Monocular and unrectified stereo have no dense depth here (available() is false and
  // UnavailableReason says why).
  DepthSource(const io::SequenceInfo& info, odometry::OdometryMode mode, double scale = 1.0);

  bool available() const { return unavailable_reason_.empty(); }
  const std::string& UnavailableReason() const { return unavailable_reason_; }
  double scale() const { return scale_; }
  // The left camera at the output resolution (no distortion: RGB-D and rectified stereo images are
  // treated as undistorted, like the odometry does for a rectified rig).
  const geometry::PinholeCamera& camera() const { return camera_; }

  // CV_32F metres at the output resolution, 0 = invalid. Requires available(). With `rows` (at the output
  // resolution) stereo depth is matched on those rows only, with a margin for the matcher's vertical
  // smoothing, and is 0 elsewhere; an empty range gives no depth at all.
  cv::Mat Compute(const io::FrameInput& frame, std::optional<cv::Range> rows = std::nullopt) const;

 private:
  io::SequenceInfo info_;
  odometry::OdometryMode mode_;
  double scale_;
  geometry::PinholeCamera camera_;
  std::string unavailable_reason_;
  cv::Ptr<cv::StereoMatcher> stereo_;
};

// One frame's depth for the stages that need it at the same resolution (a detector's box masks and the
// static-instance test): matched on the first call for a frame, the same matrix for the later calls for
// it, so that the frame is matched once. Callers only read the matrix.
class SharedFrameDepth {
 public:
  explicit SharedFrameDepth(DepthSource source) : source_(std::move(source)) {}
  const DepthSource& source() const { return source_; }
  // DepthSource::Compute(frame) over all rows; requires source().available().
  cv::Mat Get(const io::FrameInput& frame);

 private:
  DepthSource source_;
  std::optional<FrameId> frame_;
  cv::Mat depth_;
};

// The camera of `camera`'s images resized by `scale` (pixel centres stay pixel centres).
geometry::PinholeCamera ScaledCamera(const geometry::PinholeCamera& camera, double scale);

}  // namespace dynoflow::pipeline
