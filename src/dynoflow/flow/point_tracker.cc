#include "dynoflow/flow/point_tracker.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include <opencv2/video/tracking.hpp>

#include "dynoflow/common/check.h"
#include "dynoflow/flow/flow_lookup.h"
#include "dynoflow/flow/keypoints.h"
#include "dynoflow/flow/patch_alignment.h"
#include "dynoflow/geometry/so3.h"

namespace dynoflow::flow {
namespace {

cv::Point2f ToCv(const Eigen::Vector2f& p) { return {p.x(), p.y()}; }
Eigen::Vector2f ToEigen(const cv::Point2f& p) { return {p.x, p.y}; }

// Stops at klt_iterations or when an update is below 0.01 px (OpenCV's default epsilon).
cv::TermCriteria KltCriteria(const PointTrackerOptions& options) {
  return cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options.klt_iterations, 0.01);
}

// Whether uv lies at least `border` pixels inside an image of `cols` x `rows`.
bool InsideBorder(const Eigen::Vector2f& uv, int cols, int rows, int border) {
  const float b = static_cast<float>(border);
  return uv.x() >= b && uv.y() >= b && uv.x() <= cols - 1 - b && uv.y() <= rows - 1 - b;
}

std::optional<Eigen::Vector2f> LookupFlow(const cv::Mat& flow, const Eigen::Vector2f& p, FlowLookup lookup) {
  return lookup == FlowLookup::kBilinear ? BilinearFlowAt(flow, p) : NearestFlowAt(flow, p);
}

}  // namespace

Status PointTrackerOptions::Validate() const {
  if (cell_size < 1) return Status::Error("cell_size must be >= 1 px");
  if (fast_threshold < 1 || fast_threshold > 255) return Status::Error("fast_threshold must be in [1, 255]");
  if (border < 0) return Status::Error("border must be >= 0 px");
  if (!(fb_threshold_px > 0)) return Status::Error("fb_threshold_px must be > 0");
  if (klt_levels < 1) return Status::Error("klt_levels must be >= 1");
  if (klt_window < 3) return Status::Error("klt_window must be >= 3 px");
  if (klt_iterations < 1) return Status::Error("klt_iterations must be >= 1");
  if (patch_radius < 1) return Status::Error("patch_radius must be >= 1 px");
  if (refine_iterations < 1) return Status::Error("refine_iterations must be >= 1");
  if (!(refine_max_residual > 0)) return Status::Error("refine_max_residual must be > 0");
  if (!(epipolar_threshold_px > 0)) return Status::Error("epipolar_threshold_px must be > 0");
  if (!backward_flow && mode != TemporalMode::kFlowWarpRefine) {
    return Status::Error("backward_flow: false needs mode flow_warp_refine (the patch alignment checks back)");
  }
  if (!backward_flow && fb_consistent_keypoints) {
    return Status::Error("fb_consistent_keypoints needs backward_flow: true");
  }
  return Status::Ok();
}

PointTracker::PointTracker(const PointTrackerOptions& options, const geometry::PinholeCamera& left,
                           const std::optional<geometry::StereoRig>& rig)
    : options_(options), left_(left), rig_(rig) {
  const Status status = options_.Validate();
  DYNOFLOW_CHECK(status.ok()) << "invalid PointTrackerOptions: " << status.message();
  DYNOFLOW_CHECK(left_.width > 0 && left_.height > 0) << "the left camera needs an image size";
  DYNOFLOW_CHECK(!options_.stereo || rig_.has_value()) << "stereo tracking needs a StereoRig";
  if (rig_) {
    DYNOFLOW_CHECK(rig_->left.width == left_.width && rig_->left.height == left_.height)
        << "the rig's left camera and `left` differ in image size";
    rectified_ = rig_->IsRectified();
    E_l_r_ = geometry::Hat(rig_->T_l_r.translation()) * rig_->T_l_r.rotationMatrix();
  }
}

const FrameTracks& PointTracker::Track(const cv::Mat& left, const cv::Mat& right, const cv::Mat& flow_fw,
                                       const cv::Mat& flow_bw) {
  const cv::Size size(left_.width, left_.height);
  DYNOFLOW_CHECK(left.type() == CV_8UC1 && left.size() == size)
      << "left image must be 8-bit grey of " << size << ", got type " << left.type() << " of " << left.size();
  if (options_.stereo) {
    DYNOFLOW_CHECK(right.type() == CV_8UC1 && right.size() == cv::Size(rig_->right.width, rig_->right.height))
        << "right image must be 8-bit grey of the right camera's size";
  }
  const bool first = prev_left_.empty();
  const bool flow_mode = options_.mode != TemporalMode::kKlt;
  for (const cv::Mat* flow : {&flow_fw, &flow_bw}) {
    DYNOFLOW_CHECK(flow->empty() || (flow->type() == CV_32FC2 && flow->size() == size))
        << "flow must be CV_32FC2 of the image size";
  }
  DYNOFLOW_CHECK(first || !flow_mode || !flow_fw.empty()) << "the flow tracking modes need flow_fw";
  DYNOFLOW_CHECK(first || !flow_mode || !options_.backward_flow || !flow_bw.empty())
      << "the flow tracking modes need flow_bw unless backward_flow is false";

  stats_ = TrackerStats();
  if (options_.mode == TemporalMode::kKlt || options_.stereo) BuildPyramid(left, /*with_derivatives=*/true, pyramid_);

  std::vector<std::optional<Eigen::Vector2f>> stereo_offsets(current_.size());
  for (size_t i = 0; i < current_.size(); ++i) {
    if (current_.uv_right[i]) stereo_offsets[i] = *current_.uv_right[i] - current_.uv[i];
  }

  if (!first && current_.size() > 0) {
    std::vector<Eigen::Vector2f> next(current_.size());
    std::vector<FollowOutcome> outcome(current_.size(), FollowOutcome::kTracked);
    if (flow_mode) {
      TrackFlow(left, flow_fw, flow_bw, next, outcome);
    } else {
      TrackKlt(next, outcome);
    }
    size_t kept = 0;
    for (size_t i = 0; i < current_.size(); ++i) {
      switch (outcome[i]) {
        case FollowOutcome::kTracked:
          current_.ids[kept] = current_.ids[i];
          current_.uv[kept] = next[i];
          current_.ages[kept] = current_.ages[i] + 1;
          stereo_offsets[kept] = stereo_offsets[i];
          ++kept;
          continue;
        case FollowOutcome::kLost: ++stats_.lost; break;
        case FollowOutcome::kRejectedFb: ++stats_.rejected_fb; break;
        case FollowOutcome::kRejectedRefine: ++stats_.rejected_refine; break;
      }
      ++ended_tracks_;
      ended_length_sum_ += current_.ages[i];
    }
    current_.ids.resize(kept);
    current_.uv.resize(kept);
    current_.ages.resize(kept);
    stereo_offsets.resize(kept);
  }
  stats_.tracked = static_cast<int>(current_.size());

  Seed(left, flow_fw, flow_bw);
  stereo_offsets.resize(current_.size());
  current_.uv_right.assign(current_.size(), std::nullopt);
  if (options_.stereo) MatchStereo(right, stereo_offsets);

  left.copyTo(prev_left_);
  if (options_.mode == TemporalMode::kKlt) std::swap(prev_pyramid_, pyramid_);
  return current_;
}

double PointTracker::MeanTrackLength() const {
  const int64_t count = ended_tracks_ + static_cast<int64_t>(current_.size());
  if (count == 0) return 0.0;
  int64_t sum = ended_length_sum_;
  for (int age : current_.ages) sum += age;
  return static_cast<double>(sum) / static_cast<double>(count);
}

void PointTracker::BuildPyramid(const cv::Mat& image, bool with_derivatives, std::vector<cv::Mat>& pyramid) const {
  cv::buildOpticalFlowPyramid(image, pyramid, cv::Size(options_.klt_window, options_.klt_window),
                              options_.klt_levels - 1, with_derivatives);
}

bool PointTracker::InsideBorder(const Eigen::Vector2f& uv) const {
  return flow::InsideBorder(uv, left_.width, left_.height, options_.border);
}

void PointTracker::TrackKlt(std::vector<Eigen::Vector2f>& next, std::vector<FollowOutcome>& outcome) const {
  const cv::Size window(options_.klt_window, options_.klt_window);
  const int max_level = options_.klt_levels - 1;
  const cv::TermCriteria criteria = KltCriteria(options_);
  std::vector<cv::Point2f> from, to, back;
  for (const Eigen::Vector2f& p : current_.uv) from.push_back(ToCv(p));
  std::vector<uchar> status, back_status;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(prev_pyramid_, pyramid_, from, to, status, error, window, max_level, criteria);

  // Only the points that survived the forward pass are tracked back.
  std::vector<size_t> alive;
  std::vector<cv::Point2f> alive_to;
  for (size_t i = 0; i < from.size(); ++i) {
    next[i] = ToEigen(to[i]);
    if (!status[i] || !InsideBorder(next[i])) {
      outcome[i] = FollowOutcome::kLost;
    } else {
      alive.push_back(i);
      alive_to.push_back(to[i]);
    }
  }
  if (alive.empty()) return;
  cv::calcOpticalFlowPyrLK(pyramid_, prev_pyramid_, alive_to, back, back_status, error, window, max_level,
                           criteria);
  for (size_t k = 0; k < alive.size(); ++k) {
    const size_t i = alive[k];
    if (!back_status[k] || (ToEigen(back[k]) - current_.uv[i]).norm() > options_.fb_threshold_px) {
      outcome[i] = FollowOutcome::kRejectedFb;
    }
  }
}

FollowResult FollowFlow(const cv::Mat& prev, const cv::Mat& cur, const Eigen::Vector2f& p, const cv::Mat& flow_fw,
                        const cv::Mat& flow_bw, const PointTrackerOptions& options) {
  auto inside = [&](const Eigen::Vector2f& uv) { return InsideBorder(uv, cur.cols, cur.rows, options.border); };
  const bool refine = options.mode == TemporalMode::kFlowWarpRefine;
  PatchAlignmentOptions align;
  align.max_iterations = options.refine_iterations;
  align.max_rms_residual = static_cast<float>(options.refine_max_residual);
  // A patch is only trusted to move by about its own size from the flow's guess.
  align.max_shift_px = static_cast<float>(options.patch_radius);

  FollowResult r;
  const std::optional<Eigen::Vector2f> fw = LookupFlow(flow_fw, p, options.lookup);
  if (!fw || !inside(p + *fw)) return r;  // kLost
  Eigen::Vector2f q = p + *fw;
  float angle = 0.0f;
  if (refine) {
    const std::optional<LssdPatch> patch = LssdPatch::Create(prev, p, options.patch_radius);
    const PatchAlignmentResult result = patch ? patch->Align(cur, PatchPose{q, 0.0f}, align) : PatchAlignmentResult();
    if (!result.converged) {
      r.outcome = FollowOutcome::kRejectedRefine;
      return r;
    }
    q = result.pose.centre;
    angle = result.pose.angle;
    if (!inside(q)) return r;  // kLost
  }
  r.uv = q;
  r.outcome = FollowOutcome::kRejectedFb;

  // The backward guess: the backward flow, or the point's previous position itself.
  Eigen::Vector2f back = p;
  if (options.backward_flow) {
    const std::optional<Eigen::Vector2f> bw = LookupFlow(flow_bw, q, options.lookup);
    if (!bw) return r;
    back = q + *bw;
  }
  if (refine) {
    const std::optional<LssdPatch> patch = LssdPatch::Create(cur, q, options.patch_radius);
    const PatchAlignmentResult result =
        patch ? patch->Align(prev, PatchPose{back, -angle}, align) : PatchAlignmentResult();
    if (!result.converged) return r;
    back = result.pose.centre;
  }
  if ((back - p).norm() <= options.fb_threshold_px) r.outcome = FollowOutcome::kTracked;
  return r;
}

std::vector<FollowResult> FollowFromGuesses(const cv::Mat& prev, const cv::Mat& cur,
                                            const std::vector<Eigen::Vector2f>& points,
                                            const std::vector<Eigen::Vector2f>& guesses,
                                            const PointTrackerOptions& options) {
  DYNOFLOW_CHECK(points.size() == guesses.size()) << "one guess per point";
  DYNOFLOW_CHECK(prev.size() == cur.size() && prev.type() == CV_8UC1 && cur.type() == CV_8UC1)
      << "KLT needs two grey images of one size";
  std::vector<FollowResult> results(points.size());
  if (points.empty()) return results;
  // The window at the coarsest level reaches (window / 2) 2^(levels - 1) pixels beyond a point.
  const int max_level = options.klt_levels - 1;
  const int margin = (options.klt_window / 2 + 2) << max_level;
  float x0 = std::numeric_limits<float>::max(), y0 = x0, x1 = std::numeric_limits<float>::lowest(), y1 = x1;
  for (const std::vector<Eigen::Vector2f>* list : {&points, &guesses}) {
    for (const Eigen::Vector2f& p : *list) {
      x0 = std::min(x0, p.x());
      y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x());
      y1 = std::max(y1, p.y());
    }
  }
  const cv::Point low(static_cast<int>(std::floor(x0)) - margin, static_cast<int>(std::floor(y0)) - margin);
  const cv::Point high(static_cast<int>(std::ceil(x1)) + margin + 1, static_cast<int>(std::ceil(y1)) + margin + 1);
  const cv::Rect roi = cv::Rect(low, high) & cv::Rect(cv::Point(0, 0), cur.size());
  if (roi.empty()) return results;
  const cv::Size window(options.klt_window, options.klt_window);
  std::vector<cv::Mat> prev_pyramid, cur_pyramid;
  cv::buildOpticalFlowPyramid(prev(roi), prev_pyramid, window, max_level);
  cv::buildOpticalFlowPyramid(cur(roi), cur_pyramid, window, max_level);
  const Eigen::Vector2f offset(static_cast<float>(roi.x), static_cast<float>(roi.y));
  std::vector<cv::Point2f> from, to;
  for (size_t i = 0; i < points.size(); ++i) {
    from.push_back(ToCv(points[i] - offset));
    to.push_back(ToCv(guesses[i] - offset));
  }
  const cv::TermCriteria criteria = KltCriteria(options);
  std::vector<uchar> status, back_status;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(prev_pyramid, cur_pyramid, from, to, status, error, window, max_level, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  auto inside = [&](const Eigen::Vector2f& uv) { return InsideBorder(uv, cur.cols, cur.rows, options.border); };
  // Only the points that survived the forward pass are tracked back.
  std::vector<size_t> alive;
  std::vector<cv::Point2f> alive_to, back;
  for (size_t i = 0; i < points.size(); ++i) {
    results[i].uv = ToEigen(to[i]) + offset;
    if (!status[i] || !inside(results[i].uv)) continue;  // kLost
    results[i].outcome = FollowOutcome::kRejectedFb;
    alive.push_back(i);
    alive_to.push_back(to[i]);
    back.push_back(from[i]);
  }
  if (alive.empty()) return results;
  cv::calcOpticalFlowPyrLK(cur_pyramid, prev_pyramid, alive_to, back, back_status, error, window, max_level,
                           criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  for (size_t k = 0; k < alive.size(); ++k) {
    const size_t i = alive[k];
    if (back_status[k] && (ToEigen(back[k]) + offset - points[i]).norm() <= options.fb_threshold_px) {
      results[i].outcome = FollowOutcome::kTracked;
    }
  }
  return results;
}

void PointTracker::TrackFlow(const cv::Mat& left, const cv::Mat& flow_fw, const cv::Mat& flow_bw,
                             std::vector<Eigen::Vector2f>& next, std::vector<FollowOutcome>& outcome) const {
  for (size_t i = 0; i < current_.size(); ++i) {
    const FollowResult r = FollowFlow(prev_left_, left, current_.uv[i], flow_fw, flow_bw, options_);
    next[i] = r.uv;
    outcome[i] = r.outcome;
  }
}

void PointTracker::Seed(const cv::Mat& left, const cv::Mat& flow_fw, const cv::Mat& flow_bw) {
  GridKeypointOptions grid;
  grid.cell_size = options_.cell_size;
  grid.fast_threshold = options_.fast_threshold;
  grid.border = options_.border;
  std::function<bool(const Eigen::Vector2f&)> accept;
  if (options_.fb_consistent_keypoints && !flow_fw.empty() && !flow_bw.empty()) {
    // Round trip this frame -> previous -> this frame (the only flows known when seeding).
    accept = [&](const Eigen::Vector2f& p) {
      const std::optional<Eigen::Vector2f> bw = LookupFlow(flow_bw, p, options_.lookup);
      if (!bw) return false;
      const std::optional<Eigen::Vector2f> fw = LookupFlow(flow_fw, p + *bw, options_.lookup);
      return fw && (*bw + *fw).norm() <= options_.fb_threshold_px;
    };
  }
  const std::vector<Eigen::Vector2f> points = DetectGridKeypoints(left, current_.uv, grid, accept);
  for (const Eigen::Vector2f& p : points) {
    current_.ids.push_back(next_id_++);
    current_.uv.push_back(p);
    current_.ages.push_back(1);
  }
  stats_.new_points = static_cast<int>(points.size());
}

void PointTracker::MatchStereo(const cv::Mat& right, const std::vector<std::optional<Eigen::Vector2f>>& offsets) {
  if (current_.size() == 0) return;
  // KLT only differentiates the image it tracks from.
  BuildPyramid(right, /*with_derivatives=*/false, right_pyramid_);
  // Tracks without a previous match borrow the offset of the nearest track that has one, within the 3 x 3
  // cells around them: neighbours mostly lie at similar depths.
  const CellGrid grid(left_.width, left_.height, options_.cell_size);
  std::vector<std::vector<size_t>> matched_in_cell(grid.size());
  for (size_t i = 0; i < current_.size(); ++i) {
    if (offsets[i]) matched_in_cell[grid.Index(current_.uv[i])].push_back(i);
  }
  std::vector<cv::Point2f> from, to;
  for (size_t i = 0; i < current_.size(); ++i) {
    const Eigen::Vector2f& p = current_.uv[i];
    size_t source = i;
    if (!offsets[i]) {
      const int cx = grid.Col(p.x()), cy = grid.Row(p.y());
      float best = std::numeric_limits<float>::max();
      for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, grid.rows - 1); ++y) {
        for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, grid.cols - 1); ++x) {
          for (const size_t j : matched_in_cell[static_cast<size_t>(y) * grid.cols + x]) {
            const float d = (current_.uv[j] - p).squaredNorm();
            if (d < best) {
              best = d;
              source = j;
            }
          }
        }
      }
    }
    from.push_back(ToCv(p));
    to.push_back(ToCv(offsets[source] ? Eigen::Vector2f(p + *offsets[source]) : p));
  }
  std::vector<uchar> status;
  std::vector<float> error;
  const cv::Size window(options_.klt_window, options_.klt_window);
  cv::calcOpticalFlowPyrLK(pyramid_, right_pyramid_, from, to, status, error, window, options_.klt_levels - 1,
                           KltCriteria(options_), cv::OPTFLOW_USE_INITIAL_FLOW);
  const geometry::PinholeCamera& cam_r = rig_->right;
  for (size_t i = 0; i < current_.size(); ++i) {
    const Eigen::Vector2f uv_r = ToEigen(to[i]);
    if (!status[i] || !cam_r.InImage(uv_r.cast<double>())) continue;
    if (!PassesEpipolar(current_.uv[i], uv_r)) {
      ++stats_.rejected_epipolar;
      continue;
    }
    current_.uv_right[i] = uv_r;
    ++stats_.stereo_matched;
  }
}

bool PointTracker::PassesEpipolar(const Eigen::Vector2f& uv_left, const Eigen::Vector2f& uv_right) const {
  const geometry::PinholeCamera& cam_l = rig_->left;
  const geometry::PinholeCamera& cam_r = rig_->right;
  if (rectified_) {
    const double disparity = (uv_left.x() - cam_l.cx) - (uv_right.x() - cam_r.cx);
    return std::abs(uv_right.y() - uv_left.y()) <= options_.epipolar_threshold_px && disparity > 0;
  }
  // Distance of the left ray to the epipolar line of the right ray on the undistorted normalised plane,
  // scaled to pixels by the left focal length.
  const Eigen::Vector3d x_l = cam_l.Unproject(uv_left.cast<double>());
  const Eigen::Vector3d x_r = cam_r.Unproject(uv_right.cast<double>());
  const Eigen::Vector3d line = E_l_r_ * x_r;
  const double norm = line.head<2>().norm();
  if (norm == 0) return false;
  const double distance_px = std::abs(x_l.dot(line)) / norm * 0.5 * (cam_l.fx + cam_l.fy);
  return distance_px <= options_.epipolar_threshold_px;
}

}  // namespace dynoflow::flow
