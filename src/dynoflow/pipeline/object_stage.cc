#include "dynoflow/pipeline/object_stage.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

#include "dynoflow/flow/dense_flow.h"

#include "dynoflow/tracking/cuboid.h"
#include "dynoflow/tracking/track_output.h"

namespace dynoflow::pipeline {
namespace {

// SGBM sub-pixel disparity noise assumed by the object motion tests (px).
constexpr double kStereoDisparitySigmaPx = 0.5;
constexpr double kFlowSigmaPx = 0.5;
constexpr double kRgbdNoisePerM = 1.425e-3;  // Kinect-like structured light, sigma_z = k z^2
// Instance pixels followed per instance and frame (RANSAC and the refinement cost grow with them).
constexpr int kMaxFollowedPixels = 400;

tracking::ObjectEstimatorOptions EstimatorOptions(const io::SequenceInfo& info, odometry::OdometryMode mode) {
  tracking::ObjectEstimatorOptions options;
  if (mode == odometry::OdometryMode::kStereo) {
    options.noise = perception::NoiseModel::Stereo(kFlowSigmaPx, kStereoDisparitySigmaPx, info.left.fx,
                                                   info.stereo->Baseline());
  } else {
    options.noise = perception::NoiseModel::Rgbd(kFlowSigmaPx, kRgbdNoisePerM);
  }
  return options;
}

}  // namespace

ObjectStage::ObjectStage(const io::SequenceInfo& info, odometry::OdometryMode mode,
                         const flow::PointTrackerOptions& tracker)
    : info_(info), follow_(tracker), depth_(info, mode) {
  follow_.mode = flow::TemporalMode::kFlowWarpRefine;
  if (enabled()) estimator_.emplace(info.left, EstimatorOptions(info, mode));
}

std::vector<tracking::PixelTrack> ObjectStage::FollowInstancePixels(const cv::Mat& grey, const cv::Mat& flow_fw,
                                                                    const cv::Mat& flow_bw) const {
  std::vector<tracking::PixelTrack> tracks;
  if (prev_mask_.empty() || flow_fw.empty()) return tracks;
  flow::PointTrackerOptions follow = follow_;
  follow.backward_flow = follow.backward_flow && !flow_bw.empty();
  // Interior pixels: the whole patch around them lies on the same instance (min = max over the square).
  cv::Mat ids, lo, hi;
  prev_mask_.convertTo(ids, CV_32F);
  const cv::Mat square = cv::Mat::ones(2 * follow.patch_radius + 1, 2 * follow.patch_radius + 1, CV_8U);
  cv::erode(ids, lo, square);
  cv::dilate(ids, hi, square);
  std::map<int, int> interior;
  for (int y = 0; y < ids.rows; ++y) {
    for (int x = 0; x < ids.cols; ++x) {
      const int id = prev_mask_.at<int>(y, x);
      if (id > 0 && lo.at<float>(y, x) == hi.at<float>(y, x)) ++interior[id];
    }
  }
  std::map<int, int> step;
  for (const auto& [id, count] : interior) {
    step[id] = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(count) / kMaxFollowedPixels))));
  }
  for (int y = 0; y < ids.rows; ++y) {
    for (int x = 0; x < ids.cols; ++x) {
      const int id = prev_mask_.at<int>(y, x);
      if (id <= 0 || lo.at<float>(y, x) != hi.at<float>(y, x)) continue;
      const int s = step.at(id);
      if (x % s != 0 || y % s != 0) continue;
      const Eigen::Vector2f p(static_cast<float>(x), static_cast<float>(y));
      const flow::FollowResult r = flow::FollowFlow(prev_grey_, grey, p, flow_fw, flow_bw, follow);
      if (r.outcome == flow::FollowOutcome::kTracked) {
        tracks.push_back({TrackId(0), p.cast<double>(), r.uv.cast<double>()});
      }
    }
  }
  return tracks;
}

std::vector<tracking::ObjectEstimate> ObjectStage::Process(
    const io::FrameInput& frame, const cv::Mat& instance_mask,
    const std::unordered_map<int64_t, io::ObjectClass>& classes, const geometry::SE3d& T_w_c,
    std::vector<tracking::PixelTrack> tracks, const cv::Mat& flow_fw, const cv::Mat& flow_bw,
    TimingStats& timings) {
  if (!enabled() || instance_mask.empty()) {
    prev_mask_.release();
    return {};
  }
  const cv::Mat grey = flow::ToGrey(frame.left);
  tracking::ObjectFrameInput input;
  input.t_ns = frame.t_ns;
  input.instance_mask = instance_mask;
  input.T_w_c = T_w_c;
  // Point correspondences, not the raw dense flow: the front end's DIS flow is too smooth across object
  // borders (synthetic indoor, 60 frames: 0.130 m, 1.48 deg per frame with it as the correspondences), so
  // the instance pixels are followed away from their borders and refined by patch alignment.
  input.tracks = std::move(tracks);
  {
    ScopedTimer timer(timings, "object_tracks");
    std::vector<tracking::PixelTrack> followed = FollowInstancePixels(grey, flow_fw, flow_bw);
    input.tracks.insert(input.tracks.end(), followed.begin(), followed.end());
  }
  prev_grey_ = grey;
  prev_mask_ = instance_mask.clone();
  for (const auto& [id, cls] : classes) input.classes[ObjectId(id)] = cls;
  {
    ScopedTimer timer(timings, "object_depth");
    input.depth = depth_.Compute(frame);
  }
  std::vector<tracking::ObjectEstimate> objects;
  {
    ScopedTimer timer(timings, "objects");
    objects = estimator_->Process(input);
  }
  const geometry::SE3d T_c_w = T_w_c.inverse();
  const int64_t frame_index = frame.id.value();
  for (const tracking::ObjectEstimate& object : objects) {
    // Tentative objects may still turn their box; only confirmed ones are reported.
    if (!object.confirmed) continue;
    const int64_t id = object.state.id.value();
    if (std::find(seen_ids_.begin(), seen_ids_.end(), id) == seen_ids_.end()) {
      seen_ids_.push_back(id);
      ++num_objects_;
    }
    trajectories_.push_back(tracking::ToObjectTrajectoryRow(object.state, frame_index));
    const std::optional<cv::Rect2d> box =
        tracking::ProjectCuboid(T_c_w * object.state.T_w_o, object.state.size, info_.left);
    if (box) labels_.push_back(tracking::ToKittiLabel(object.state, T_c_w, frame_index, *box));
  }
  return objects;
}

}  // namespace dynoflow::pipeline
