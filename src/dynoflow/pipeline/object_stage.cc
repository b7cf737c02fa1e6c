#include "dynoflow/pipeline/object_stage.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "dynoflow/flow/dense_flow.h"
#include "dynoflow/perception/instance_boxes.h"
#include "dynoflow/perception/motion_segmentation.h"

#include "dynoflow/tracking/cuboid.h"
#include "dynoflow/tracking/track_output.h"

namespace dynoflow::pipeline {
namespace {

// SGBM sub-pixel disparity noise assumed by the object motion tests (px).
constexpr double kStereoDisparitySigmaPx = 0.5;
constexpr double kFlowSigmaPx = 0.5;
constexpr double kRgbdNoisePerM = 1.425e-3;  // Kinect-like structured light, sigma_z = k z^2
// Instance points per instance (RANSAC and the refinement cost grow with them), and of those, the oldest
// ones in the backend's window bundle adjustment.
constexpr int kMaxInstancePoints = 400;
constexpr int kMaxBackendPoints = 100;

tracking::ObjectEstimatorOptions EstimatorOptions(const io::SequenceInfo& info, odometry::OdometryMode mode) {
  tracking::ObjectEstimatorOptions options;
  if (mode == odometry::OdometryMode::kStereo) {
    options.noise = perception::NoiseModel::Stereo(kFlowSigmaPx, kStereoDisparitySigmaPx, info.left.fx,
                                                   info.stereo->Baseline());
    // SGBM (block 5, DepthSource) gives an object's pixels next to a nearer one that one's disparity, and
    // its depth noise grows with the square of the distance (docs/RESULTS.md, "The boxes through SGBM").
    options.occluder_margin_px = 4;
    options.background_margin_px = 2;
    options.noise_aware_extents = true;
  } else {
    options.noise = perception::NoiseModel::Rgbd(kFlowSigmaPx, kRgbdNoisePerM);
  }
  return options;
}

}  // namespace

ObjectStage::ObjectStage(const io::SequenceInfo& info, odometry::OdometryMode mode,
                         const flow::PointTrackerOptions& tracker, const ObjectBackendOptions& backend,
                         const tracking::MonocularObjectOptions& monocular)
    : info_(info), mode_(mode), follow_(tracker), backend_options_(backend), depth_(info, mode) {
  follow_.mode = flow::TemporalMode::kFlowWarpRefine;
  if (mode == odometry::OdometryMode::kMono) {
    monocular_.emplace(info.left, monocular);
    return;
  }
  if (!depth_.available()) return;
  estimator_.emplace(info.left, EstimatorOptions(info, mode));
  if (backend.enabled) backend_.emplace(backend);
}

cv::Mat ObjectStage::InteriorIds(const cv::Mat& mask, const cv::Rect& bounds) const {
  cv::Mat interior(mask.size(), CV_32S, cv::Scalar(0));
  // The whole patch around an interior pixel lies on the same instance (min = max over the square). Only
  // the instances' bounding box, grown by the patch radius, holds the squares of instance pixels.
  const int r = follow_.patch_radius;
  const cv::Rect roi = cv::Rect(bounds.x - r, bounds.y - r, bounds.width + 2 * r, bounds.height + 2 * r) &
                       cv::Rect(cv::Point(0, 0), mask.size());
  if (bounds.empty() || roi.empty()) return interior;
  cv::Mat ids, lo, hi;
  mask(roi).convertTo(ids, CV_32F);
  const cv::Mat square = cv::Mat::ones(2 * r + 1, 2 * r + 1, CV_8U);
  cv::erode(ids, lo, square);
  cv::dilate(ids, hi, square);
  for (int y = 0; y < roi.height; ++y) {
    const int* m = mask.ptr<int>(roi.y + y) + roi.x;
    const float* a = lo.ptr<float>(y);
    const float* b = hi.ptr<float>(y);
    int* out = interior.ptr<int>(roi.y + y) + roi.x;
    for (int x = 0; x < roi.width; ++x) {
      if (m[x] > 0 && a[x] == b[x]) out[x] = m[x];
    }
  }
  return interior;
}

void ObjectStage::SeedInstancePoints(const cv::Mat& interior) {
  // Pixels per instance (one lookup per run of equal ids along a row).
  std::map<int, int> count;
  for (int y = 0; y < interior.rows; ++y) {
    const int* row = interior.ptr<int>(y);
    int last = 0;
    int* n = nullptr;
    for (int x = 0; x < interior.cols; ++x) {
      const int id = row[x];
      if (id == 0) continue;
      if (id != last) {
        n = &count[id];
        last = id;
      }
      ++*n;
    }
  }
  std::map<int, int> step;
  for (const auto& [id, n] : count) {
    step[id] = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n) / kMaxInstancePoints))));
  }
  std::set<std::array<int, 3>> occupied;  // (instance, cell x, cell y)
  for (const InstancePoint& p : points_) {
    const auto s = step.find(p.object);
    if (s == step.end()) continue;
    occupied.insert({p.object, static_cast<int>(p.uv.x()) / s->second, static_cast<int>(p.uv.y()) / s->second});
  }
  for (int y = 0; y < interior.rows; ++y) {
    const int* row = interior.ptr<int>(y);
    int last = 0, s = 1;
    for (int x = 0; x < interior.cols; ++x) {
      const int id = row[x];
      if (id == 0) continue;
      if (id != last) {
        s = step.at(id);
        last = id;
      }
      if (x % s != 0 || y % s != 0 || !occupied.insert({id, x / s, y / s}).second) continue;
      points_.push_back({next_point_id_++, id, Eigen::Vector2f(static_cast<float>(x), static_cast<float>(y))});
    }
  }
}

std::vector<tracking::PixelTrack> ObjectStage::TrackInstancePoints(const cv::Mat& grey, const cv::Mat& mask,
                                                                   const cv::Rect& bounds, const cv::Mat& flow_fw,
                                                                   const cv::Mat& flow_bw) {
  const cv::Mat interior = InteriorIds(mask, bounds);
  const std::map<int, cv::Rect> boxes = perception::InstanceBoxes(mask, bounds);
  std::vector<tracking::PixelTrack> tracks;
  std::vector<InstancePoint> kept;
  if (!flow_fw.empty() && !prev_grey_.empty() && !prev_interior_.empty()) {
    // New points in the previous frame's empty cells first, so that every cell has a correspondence now.
    // Without the backend nothing needs a point for longer than a frame: a fresh grid each frame covers the
    // instance evenly, where followed points drift and bunch (synthetic, 60 frames, object motion error:
    // indoor 0.27 against 0.30 deg per frame, driving 0.76 against 0.97).
    if (!backend_) points_.clear();
    SeedInstancePoints(prev_interior_);
    flow::PointTrackerOptions follow = follow_;
    follow.backward_flow = follow.backward_flow && !flow_bw.empty();
    // Each point is followed on its own: in parallel, kept in order.
    std::vector<flow::FollowResult> followed(points_.size());
    tbb::parallel_for(size_t{0}, points_.size(), [&](size_t i) {
      followed[i] = flow::FollowFlow(prev_grey_, grey, points_[i].uv, flow_fw, flow_bw, follow);
    });
    const auto on_instance = [&](const InstancePoint& p, const flow::FollowResult& r) {
      if (r.outcome != flow::FollowOutcome::kTracked) return false;
      const int x = static_cast<int>(std::lround(r.uv.x())), y = static_cast<int>(std::lround(r.uv.y()));
      return x >= 0 && y >= 0 && x < mask.cols && y < mask.rows && mask.at<int>(y, x) == p.object;
    };
    // The points the flow did not carry onto their instance are followed again by KLT from where the
    // instance's box moved: DIS gives a small object that moves fast the background's flow (synthetic
    // driving, a car 25 m away crossing at 0.8 m a frame: 17-26 px wrong of 25-30).
    std::vector<size_t> again;
    std::vector<Eigen::Vector2f> from, guesses;
    for (size_t i = 0; i < points_.size(); ++i) {
      if (on_instance(points_[i], followed[i])) continue;
      const auto before = prev_boxes_.find(points_[i].object);
      const auto now = boxes.find(points_[i].object);
      if (before == prev_boxes_.end() || now == boxes.end()) continue;
      again.push_back(i);
      from.push_back(points_[i].uv);
      guesses.push_back(perception::BoxMotionGuess(points_[i].uv, before->second, now->second, mask.size()));
    }
    const std::vector<flow::FollowResult> refollowed = flow::FollowFromGuesses(prev_grey_, grey, from, guesses, follow);
    std::vector<bool> refound(points_.size(), false);
    for (size_t k = 0; k < again.size(); ++k) {
      followed[again[k]] = refollowed[k];
      refound[again[k]] = true;
    }
    for (size_t i = 0; i < points_.size(); ++i) {
      const InstancePoint& p = points_[i];
      const flow::FollowResult& r = followed[i];
      if (!on_instance(p, r)) continue;
      tracks.push_back({TrackId(p.id), p.uv.cast<double>(), r.uv.cast<double>()});
      // The backend's window holds on to points across frames, and those KLT found again at a border or on a
      // limb pull its solve (synthetic indoor: 0.12 -> 0.18 m, 0.38 -> 0.75 deg/frame when they were
      // kept): they serve this frame's motion only.
      if (!backend_ || !refound[i]) kept.push_back({p.id, p.object, r.uv});
    }
  }
  points_ = std::move(kept);
  prev_interior_ = interior;
  prev_boxes_ = boxes;
  return tracks;
}

std::optional<Eigen::Vector3d> ObjectStage::SurfaceNormal(const cv::Mat& depth, const Eigen::Vector2d& uv,
                                                         const Eigen::Vector3d& p_c) const {
  // From the points two pixels to either side, turned towards the camera.
  auto point = [&](const Eigen::Vector2d& q) -> std::optional<Eigen::Vector3d> {
    const std::optional<double> z = perception::InterpolateDepth(depth, q, estimator_->options().max_depth_step_rel);
    if (!z) return std::nullopt;
    return info_.left.Unproject(q, *z);
  };
  const auto l = point(uv - Eigen::Vector2d(2, 0)), r = point(uv + Eigen::Vector2d(2, 0));
  const auto u = point(uv - Eigen::Vector2d(0, 2)), d = point(uv + Eigen::Vector2d(0, 2));
  if (!l || !r || !u || !d) return std::nullopt;
  Eigen::Vector3d n = (*r - *l).cross(*d - *u);
  if (n.norm() < 1e-12) return std::nullopt;
  n.normalize();
  return n.dot(p_c) > 0.0 ? Eigen::Vector3d(-n) : n;
}

optimization::CameraModel ObjectStage::BackendModel(const optimization::CameraModel& model,
                                                    std::vector<odometry::StaticObservation>& statics) const {
  if (mode_ != odometry::OdometryMode::kRgbd) return model;
  // RGB-D enters the solve as a virtual stereo camera, whose baseline sets what a pixel of right-u error is
  // worth in depth: with the front end's 8 cm one pixel is 0.2 m at 3 m, and an object's depth would hardly
  // count. The backend takes the baseline at which one pixel sigma is the sensor's depth sigma k z^2 (at
  // every depth): b = sigma_px / (fx k). The static observations lose their right u: the landmarks are the
  // front end's, triangulated with its own depth weighting, and their left pixels fix the cameras.
  const double baseline = backend_options_.pixel_sigma_px / (model.left.fx * kRgbdNoisePerM);
  for (odometry::StaticObservation& s : statics) s.obs.uv_right.reset();
  return optimization::CameraModel::VirtualStereo(info_.left, baseline);
}

BackendFrame ObjectStage::MakeBackendFrame(const io::FrameInput& frame, const Input& input,
                                           const optimization::CameraModel& model, const cv::Mat& depth,
                                           const std::vector<tracking::ObjectEstimate>& objects) const {
  BackendFrame b;
  b.id = frame.id;
  b.T_w_c = input.T_w_c;
  b.statics = input.statics;
  std::map<int, size_t> index;  // instance id -> position in b.objects
  for (const tracking::ObjectEstimate& o : objects) {
    // Predicted and tentative objects have no points here: the backend carries their pose (and a new one
    // tells it that the body frame was reset).
    if (o.confirmed && o.observation != tracking::ObjectObservation::kPredicted) {
      index[static_cast<int>(o.state.id.value())] = b.objects.size();
    }
    BackendObject& object =
        b.objects.emplace_back(o.state.id, o.T_w_b, o.observation == tracking::ObjectObservation::kNew);
    if (o.image_box) {
      // ObjectState::size is (length, width, height).
      object.box = BackendBox{*o.image_box, {o.state.size.x(), o.state.size.z(), o.state.size.y()}, o.T_b_o};
    }
  }
  for (const InstancePoint& p : points_) {
    const auto it = index.find(p.object);
    if (it == index.end()) continue;
    std::vector<BackendPointObservation>& points = b.objects[it->second].points;
    if (static_cast<int>(points.size()) >= kMaxBackendPoints) continue;
    const Eigen::Vector2d uv = p.uv.cast<double>();
    const std::optional<double> z = perception::InterpolateDepth(depth, uv, estimator_->options().max_depth_step_rel);
    if (!z) continue;
    optimization::Observation obs;
    obs.uv = uv;
    obs.uv_right = Eigen::Vector2d(model.RightU(uv.x(), *z), uv.y());
    const Eigen::Vector3d p_c = info_.left.Unproject(uv, *z);
    points.push_back({LandmarkId(p.id), obs, p_c, mode_ == odometry::OdometryMode::kRgbd ? SurfaceNormal(depth, uv, p_c) : std::nullopt});
  }
  return b;
}

cv::Rect ObjectStage::InstanceBounds(const cv::Mat& mask) { return cv::boundingRect(mask > 0); }

void ObjectStage::PrefetchDepth(const io::FrameInput& frame, const cv::Mat& instance_hint) {
  if (prefetch_.valid()) prefetch_.wait();  // one matching at a time: the matcher keeps its buffers
  prefetch_ = {};
  if (mode_ != odometry::OdometryMode::kStereo || !depth_.available() || instance_hint.empty()) return;
  prefetch_frame_ = frame.id;
  prefetch_rows_ = Rows(InstanceBounds(instance_hint));
  // The task holds its own headers of the images (reference-counted, never written).
  prefetch_ = std::async(std::launch::async, [this, frame, rows = prefetch_rows_] { return depth_.Compute(frame, rows); });
}

cv::Mat ObjectStage::Depth(const io::FrameInput& frame, cv::Range rows) {
  if (prefetch_.valid()) {
    cv::Mat depth = prefetch_.get();
    if (prefetch_frame_ == frame.id && prefetch_rows_ == rows) return depth;
  }
  return depth_.Compute(frame, rows);
}

ObjectStage::Output ObjectStage::Process(const io::FrameInput& frame, Input input, TimingStats& timings) {
  Output out;
  out.T_w_c = input.T_w_c;
  if (!enabled() || input.instance_mask.empty()) {
    points_.clear();
    prev_grey_.release();
    prev_interior_.release();
    prev_boxes_.clear();
    return out;
  }
  if (monocular_) {
    ScopedTimer timer(timings, "objects");
    std::vector<Eigen::Vector3d> statics_c;
    statics_c.reserve(input.statics.size());
    const geometry::SE3d T_c_w = input.T_w_c.inverse();
    for (const odometry::StaticObservation& o : input.statics) statics_c.push_back(T_c_w * o.p_w);
    out.objects = monocular_->Process(input.instance_mask, input.classes, input.T_w_c, frame.t_ns, statics_c);
    Report(out.objects, T_c_w, frame.id.value());
    return out;
  }
  const cv::Mat grey = flow::ToGrey(frame.left);
  const cv::Rect bounds = InstanceBounds(input.instance_mask);
  tracking::ObjectFrameInput estimator_input;
  estimator_input.t_ns = frame.t_ns;
  estimator_input.instance_mask = input.instance_mask;
  estimator_input.T_w_c = input.T_w_c;
  // Point correspondences, not the raw dense flow: the front end's DIS flow is too smooth across object
  // borders (synthetic indoor, 60 frames: 0.130 m, 1.48 deg per frame with it as the correspondences), so
  // the instance points are followed away from their borders and refined by patch alignment.
  estimator_input.tracks = input.tracks;
  {
    ScopedTimer timer(timings, "object_tracks");
    const std::vector<tracking::PixelTrack> followed =
        TrackInstancePoints(grey, input.instance_mask, bounds, input.flow_fw, input.flow_bw);
    estimator_input.tracks.insert(estimator_input.tracks.end(), followed.begin(), followed.end());
  }
  prev_grey_ = grey;
  for (const auto& [id, cls] : input.classes) estimator_input.classes[ObjectId(id)] = cls;
  {
    ScopedTimer timer(timings, "object_depth");
    // Depth is needed on the instances only: stereo matching is limited to the rows they span.
    estimator_input.depth = Depth(frame, Rows(bounds));
  }
  {
    ScopedTimer timer(timings, "objects");
    out.objects = estimator_->Process(estimator_input);
  }
  if (backend_ && input.model) {
    ScopedTimer timer(timings, "object_backend");
    const optimization::CameraModel model = BackendModel(*input.model, input.statics);
    const BackendResult refined =
        backend_->Add(MakeBackendFrame(frame, input, model, estimator_input.depth, out.objects), model);
    out.T_w_c = refined.T_w_c;
    out.refined = refined.solved;
    for (tracking::ObjectEstimate& o : out.objects) {
      const auto it = refined.T_w_b.find(o.state.id);
      if (it == refined.T_w_b.end()) continue;
      o.T_w_b = it->second;
      o.state.T_w_o = o.T_w_b * o.T_b_o;
      o.cuboid.T_x_o = o.state.T_w_o;
    }
  }

  Report(out.objects, out.T_w_c.inverse(), frame.id.value());
  return out;
}

void ObjectStage::Report(const std::vector<tracking::ObjectEstimate>& objects, const geometry::SE3d& T_c_w,
                         int64_t frame_index) {
  // Tentatives that left the estimator were never confirmed: their frames go unreported.
  for (auto it = tentative_.begin(); it != tentative_.end();) {
    const bool alive = std::any_of(objects.begin(), objects.end(),
                                   [&](const tracking::ObjectEstimate& o) { return o.state.id.value() == it->first; });
    it = alive ? std::next(it) : tentative_.erase(it);
  }
  bool filled_in = false;
  for (const tracking::ObjectEstimate& object : objects) {
    // Only measured poses are reported: a predicted one (the object is hidden or left) is not an observation.
    if (object.observation == tracking::ObjectObservation::kPredicted) continue;
    const int64_t id = object.state.id.value();
    if (!object.confirmed) {
      // Tentative objects may still turn their box; they are reported once confirmed, with that box.
      tentative_[id].push_back({frame_index, T_c_w, object.T_w_b, object.state});
      continue;
    }
    if (std::find(seen_ids_.begin(), seen_ids_.end(), id) == seen_ids_.end()) {
      seen_ids_.push_back(id);
      ++num_objects_;
    }
    if (const auto it = tentative_.find(id); it != tentative_.end()) {
      for (TentativeFrame& f : it->second) {
        // An object held still at confirmation was measured not moving in those frames: their poses were
        // noise about the held one.
        if (object.stationary) {
          f.T_w_b = object.T_w_b;
          f.state.v_w.setZero();
          f.state.omega_w.setZero();
        }
        f.state.T_w_o = f.T_w_b * object.T_b_o;
        f.state.size = object.state.size;
        AddRow(f.state, f.T_c_w, f.frame);
      }
      tentative_.erase(it);
      filled_in = true;
    }
    AddRow(object.state, T_c_w, frame_index);
  }
  if (filled_in) {
    const auto by_frame = [](const auto& a, const auto& b) { return a.frame < b.frame; };
    std::stable_sort(trajectories_.begin(), trajectories_.end(), by_frame);
    std::stable_sort(labels_.begin(), labels_.end(), by_frame);
  }
}

void ObjectStage::AddRow(const tracking::ObjectState& state, const geometry::SE3d& T_c_w, int64_t frame_index) {
  trajectories_.push_back(tracking::ToObjectTrajectoryRow(state, frame_index));
  if (const std::optional<cv::Rect2d> box = tracking::ProjectCuboid(T_c_w * state.T_w_o, state.size, info_.left)) {
    labels_.push_back(tracking::ToKittiLabel(state, T_c_w, frame_index, *box));
  }
}

void ObjectStage::Correct(const std::map<FrameId, geometry::SE3d>& corrections) {
  for (io::ObjectTrajectoryRow& row : trajectories_) {
    const auto it = corrections.find(FrameId(row.frame));
    if (it == corrections.end()) continue;
    row.T_w_o = it->second * row.T_w_o;
    row.v_w = it->second.so3() * row.v_w;
    row.omega_w = it->second.so3() * row.omega_w;
  }
}

}  // namespace dynoflow::pipeline
