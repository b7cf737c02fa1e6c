#include "dynoflow/odometry/visual_odometry.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_set>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "dynoflow/common/check.h"
#include "dynoflow/common/error.h"
#include "dynoflow/flow/flow_registry.h"
#include "dynoflow/flow/patch_alignment.h"
#include "dynoflow/geometry/triangulation.h"
#include "dynoflow/optimization/bundle_adjustment.h"

namespace dynoflow::odometry {
namespace {

using geometry::SE3d;

const OdometryOptions& Validated(const OdometryOptions& options) {
  const Status status = options.Validate();
  if (!status.ok()) throw InputError("invalid odometry options: " + status.message());
  return options;
}

OdometryMode Resolved(OdometryMode requested, const io::SequenceInfo& info) {
  Expected<OdometryMode> mode = ResolveMode(requested, info);
  if (!mode.ok()) throw InputError(info.path, mode.status().message());
  return *mode;
}

optimization::CameraModel MakeModel(OdometryMode mode, const io::SequenceInfo& info, const OdometryOptions& options) {
  switch (mode) {
    case OdometryMode::kStereo:
      return optimization::CameraModel::Stereo(*info.stereo);
    case OdometryMode::kRgbd:
      return optimization::CameraModel::VirtualStereo(info.left, options.landmarks.rgbd_virtual_baseline_m);
    default:
      return optimization::CameraModel::Mono(info.left);
  }
}

flow::PointTrackerOptions TrackerOptions(const OdometryOptions& options, OdometryMode mode) {
  flow::PointTrackerOptions tracker = options.tracker;
  tracker.stereo = mode == OdometryMode::kStereo;
  return tracker;
}

std::optional<geometry::StereoRig> TrackerRig(OdometryMode mode, const io::SequenceInfo& info) {
  return mode == OdometryMode::kStereo ? info.stereo : std::nullopt;
}

bool NeedsDenseFlow(const OdometryOptions& options) {
  return options.tracker.mode != flow::TemporalMode::kKlt;
}

std::unique_ptr<flow::DenseFlow> MakeFlow(const OdometryOptions& options) {
  if (!NeedsDenseFlow(options) || options.use_dataset_flow) return nullptr;
  return flow::CreateDenseFlow(options.flow_backend, options.flow);
}

Eigen::Vector3d Ray(const optimization::Intrinsics& K, const Eigen::Vector2d& uv) {
  return {(uv.x() - K.cx) / K.fx, (uv.y() - K.cy) / K.fy, 1.0};
}

double ReprojectionPx(const optimization::Intrinsics& K, const SE3d& T_w_c, const Eigen::Vector3d& p_w,
                      const Eigen::Vector2d& uv) {
  const Eigen::Vector3d p_c = T_w_c.inverse() * p_w;
  if (p_c.z() <= 0.0) return std::numeric_limits<double>::infinity();
  return (Eigen::Vector2d(K.fx * p_c.x() / p_c.z() + K.cx, K.fy * p_c.y() / p_c.z() + K.cy) - uv).norm();
}

// T_w_c from OpenCV's (rvec, tvec) = T_c_w, and back.
SE3d FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  return SE3d(R, t).inverse();
}

void ToRvecTvec(const SE3d& T_w_c, cv::Mat& rvec, cv::Mat& tvec) {
  const SE3d T_c_w = T_w_c.inverse();
  cv::Mat R_cv;
  cv::eigen2cv(T_c_w.rotationMatrix(), R_cv);
  cv::Rodrigues(R_cv, rvec);
  cv::eigen2cv(Eigen::Vector3d(T_c_w.translation()), tvec);
}

}  // namespace

VisualOdometry::VisualOdometry(const io::SequenceInfo& info, const OdometryOptions& options)
    : options_(Validated(options)),
      mode_(Resolved(options.mode, info)),
      info_(info),
      model_(MakeModel(mode_, info, options_)),
      flow_(MakeFlow(options_)),
      tracker_(TrackerOptions(options_, mode_), info.left, TrackerRig(mode_, info)),
      stereo_max_depth_m_(info.stereo ? options_.landmarks.stereo_max_depth_baselines * info.stereo->Baseline()
                                      : 0.0),
      estimate_cx_offset_(options_.stereo_cx_offset.estimate && mode_ == OdometryMode::kStereo &&
                          model_.kind == optimization::CameraModel::Kind::kRectifiedStereo) {}

VisualOdometry::~VisualOdometry() = default;

OdometryResult VisualOdometry::Process(const io::FrameInput& frame, const cv::Mat& dynamic_mask) {
  const auto start = std::chrono::steady_clock::now();
  OdometryResult result;
  result.id = frame.id;
  result.t_ns = frame.t_ns;
  TimingStats timings;

  const cv::Mat left = flow::ToGrey(frame.left);
  cv::Mat right;
  const std::string frame_name = "frame " + std::to_string(frame.id.value());
  if (mode_ == OdometryMode::kStereo) {
    if (frame.right.empty()) throw InputError(info_.path, frame_name + " has no right image");
    right = flow::ToGrey(frame.right);
  }
  if (mode_ == OdometryMode::kRgbd && frame.depth.empty()) {
    throw InputError(info_.path, frame_name + " has no depth image");
  }

  cv::Mat flow_fw, flow_bw;
  if (NeedsDenseFlow(options_) && !prev_left_.empty()) {
    ScopedTimer timer(timings, "flow");
    if (options_.use_dataset_flow) {
      flow_fw = prev_flow_fw_;
      flow_bw = options_.tracker.backward_flow ? frame.flow_bw : cv::Mat();
      if (flow_fw.empty() || (options_.tracker.backward_flow && flow_bw.empty())) {
        throw InputError(info_.path, frame_name +
                                         ": use_dataset_flow needs the forward flow of the previous frame and the "
                                         "backward flow of this one");
      }
    } else if (!options_.tracker.backward_flow) {
      flow_fw = flow_->Compute(prev_left_, left);
    } else {
      flow::FlowPair pair = flow_->ComputeForwardBackward(prev_left_, left);
      flow_fw = std::move(pair.forward);
      flow_bw = std::move(pair.backward);
    }
  }
  const flow::FrameTracks* tracks = nullptr;
  {
    ScopedTimer timer(timings, "tracking");
    tracks = &tracker_.Track(left, right, flow_fw, flow_bw);
  }
  result.tracker = tracker_.LastStats();
  result.flow_fw = flow_fw;
  result.flow_bw = flow_bw;
  result.tracks = *tracks;
  result.num_tracks = static_cast<int>(tracks->size());
  std::vector<Measurement> measurements;
  {
    ScopedTimer timer(timings, "measurements");
    measurements = Measure(*tracks, frame.depth);
    if (!dynamic_mask.empty()) result.num_dynamic = DropDynamic(dynamic_mask, measurements, result.num_forgotten);
  }

  std::vector<int64_t> estimate_inlier_tracks;
  bool first_frame = false;
  if (mode_ == OdometryMode::kMono && !initialized_) {
    TryInitializeMono(frame, left, measurements, result, timings);
  } else if (!initialized_) {
    first_frame = true;
    // The first frame defines the world.
    CreateMetricLandmarks(measurements, SE3d());
    window_.push_back(MakeKeyframe(frame.id, SE3d(), measurements, left));
    UpdateKeyframeCache();
    initialized_ = true;
    result.valid = true;
    result.keyframe = true;
    result.num_correspondences = static_cast<int>(landmarks_.size());
    FinishFrame(SE3d());
  } else {
    const SE3d T_pred = T_w_prev_ * T_prev_motion_;
    const PoseEstimate estimate = EstimatePose(measurements, T_pred, timings);
    result.T_w_c = estimate.T_w_c;
    result.valid = estimate.valid;
    result.num_correspondences = estimate.correspondences;
    result.pnp_inliers = estimate.pnp_inliers;
    result.inliers = estimate.inliers;
    estimate_inlier_tracks = estimate.inlier_tracks;
    ++frames_since_keyframe_;
    if (DecideKeyframe(measurements, estimate)) {
      if (mode_ != OdometryMode::kMono) {
        ScopedTimer timer(timings, "keyframe");
        CreateMetricLandmarks(measurements, estimate.T_w_c);
      }
      // An invalid frame still becomes a keyframe when tracking is lost, so that new landmarks let the
      // next frames recover; it reports its constant-velocity pose whatever the window BA makes of it.
      AddKeyframeAndOptimize(MakeKeyframe(frame.id, estimate.T_w_c, measurements, left), result, timings);
      if (result.valid) result.T_w_c = window_.back().T_w_c;
      result.keyframe = true;
      PruneLandmarks(measurements);
    }
    FinishFrame(result.T_w_c);
  }

  if (result.valid) {
    // The first frame rests on every landmark it created; later frames on their motion-only BA's inliers.
    std::unordered_set<int64_t> inliers(estimate_inlier_tracks.begin(), estimate_inlier_tracks.end());
    for (const Measurement& m : measurements) {
      const auto it = landmarks_.find(m.track);
      if (it == landmarks_.end() || (!first_frame && !inliers.contains(m.track))) continue;
      result.static_observations.push_back({it->second.id, it->second.p_w, m.obs});
    }
    if (result.keyframe) {
      for (const Measurement& m : measurements) {
        const auto it = landmarks_.find(m.track);
        if (it != landmarks_.end()) result.keyframe_observations.push_back({it->second.id, it->second.p_w, m.obs});
      }
    }
  }

  prev_left_ = left.clone();
  prev_flow_fw_ = frame.flow_fw;
  result.num_landmarks = static_cast<int>(landmarks_.size());
  result.stereo_cx_offset_px = stereo_cx_offset_px_;
  timings.Add("total", MillisecondsSince(start));
  timings_.Merge(timings);
  result.timings = std::move(timings);
  return result;
}

std::vector<VisualOdometry::Measurement> VisualOdometry::Measure(const flow::FrameTracks& tracks,
                                                                 const cv::Mat& depth) const {
  std::vector<Measurement> measurements(tracks.size());
  for (size_t i = 0; i < tracks.size(); ++i) {
    Measurement& m = measurements[i];
    m.track = tracks.ids[i];
    m.uv_raw = tracks.uv[i].cast<double>();
    m.obs.uv = UndistortPixel(info_.left, m.uv_raw);
    if (mode_ == OdometryMode::kStereo && tracks.uv_right[i]) {
      const Eigen::Vector2d uv_right = tracks.uv_right[i]->cast<double>();
      m.p_c = StereoPoint(*info_.stereo, m.uv_raw, uv_right, options_.landmarks, stereo_cx_offset_px_);
      // Matches without a plausible depth (e.g. negative disparity) are not used at all; far matches
      // only seed the landmark and the optimiser sees a monocular point.
      if (m.p_c && m.p_c->z() <= stereo_max_depth_m_) {
        m.obs.uv_right = UndistortPixel(info_.stereo->right, uv_right);
      }
    } else if (mode_ == OdometryMode::kRgbd) {
      m.p_c = DepthPoint(info_.left, depth, m.uv_raw, options_.landmarks);
      if (m.p_c) m.obs.uv_right = Eigen::Vector2d(model_.RightU(m.obs.uv.x(), m.p_c->z()), m.obs.uv.y());
    }
  }
  return measurements;
}

optimization::CameraModel BundleSetup::CurrentModel() const {
  const bool offset = model.kind == optimization::CameraModel::Kind::kRectifiedStereo && stereo_cx_offset_px != 0.0;
  return offset ? model.WithRightCxOffset(stereo_cx_offset_px) : model;
}

BundleSetup VisualOdometry::GlobalBundleSetup() const {
  BundleSetup setup;
  setup.model = model_;
  setup.stereo_cx_offset_px = stereo_cx_offset_px_;
  setup.offset.estimate = estimate_cx_offset_;
  setup.offset.absolute_sigma_px = options_.stereo_cx_offset.absolute_sigma_px;
  return setup;
}

std::vector<std::pair<LandmarkId, Eigen::Vector3d>> VisualOdometry::Landmarks() const {
  std::vector<std::pair<LandmarkId, Eigen::Vector3d>> out;
  out.reserve(landmarks_.size());
  for (const auto& entry : landmarks_) out.emplace_back(entry.second.id, entry.second.p_w);
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

int VisualOdometry::DropDynamic(const cv::Mat& dynamic_mask, std::vector<Measurement>& measurements,
                                int& forgotten) {
  DYNOFLOW_CHECK(dynamic_mask.cols == info_.left.width && dynamic_mask.rows == info_.left.height)
      << "dynamic mask of size " << dynamic_mask.size() << " for images of " << info_.left.width << "x"
      << info_.left.height;
  DYNOFLOW_CHECK(dynamic_mask.type() == CV_8UC1 || dynamic_mask.type() == CV_32SC1)
      << "dynamic mask must be CV_8U or CV_32S, got type " << dynamic_mask.type();
  const auto on_mask = [&](const Measurement& m) {
    const int x = std::clamp(static_cast<int>(std::lround(m.uv_raw.x())), 0, dynamic_mask.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(m.uv_raw.y())), 0, dynamic_mask.rows - 1);
    return dynamic_mask.type() == CV_8UC1 ? dynamic_mask.at<uint8_t>(y, x) != 0 : dynamic_mask.at<int32_t>(y, x) != 0;
  };
  std::vector<int64_t> dropped;
  std::erase_if(measurements, [&](const Measurement& m) {
    if (!on_mask(m)) return false;
    dropped.push_back(m.track);
    return true;
  });
  forgotten = ForgetTracks(dropped);
  return static_cast<int>(dropped.size());
}

int VisualOdometry::ForgetTracks(const std::vector<int64_t>& tracks) {
  int forgotten = 0;
  for (int64_t track : tracks) {
    if (landmarks_.erase(track) == 0) continue;
    ++forgotten;
    for (std::deque<Keyframe>* keyframes : {&window_, &link_candidates_}) {
      for (Keyframe& k : *keyframes) {
        k.tracks.erase(track);
        k.raw_uv.erase(track);
      }
    }
  }
  return forgotten;
}

VisualOdometry::PoseEstimate VisualOdometry::EstimatePose(const std::vector<Measurement>& measurements,
                                                          const SE3d& T_pred, TimingStats& timings) {
  PoseEstimate estimate;
  estimate.T_w_c = T_pred;
  std::vector<Eigen::Vector3d> p_w;
  std::vector<optimization::Observation> observations;
  std::vector<int64_t> tracks;
  for (const Measurement& m : measurements) {
    const auto it = landmarks_.find(m.track);
    if (it == landmarks_.end()) continue;
    p_w.push_back(it->second.p_w);
    observations.push_back(m.obs);
    tracks.push_back(m.track);
  }
  estimate.correspondences = static_cast<int>(p_w.size());
  if (p_w.empty()) return estimate;

  SE3d guess = T_pred;
  if (estimate.correspondences >= options_.pnp.min_correspondences) {
    ScopedTimer timer(timings, "pnp");
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (size_t i = 0; i < p_w.size(); ++i) {
      object.emplace_back(p_w[i].x(), p_w[i].y(), p_w[i].z());
      image.emplace_back(observations[i].uv.x(), observations[i].uv.y());
    }
    const optimization::Intrinsics& K = model_.left;
    const cv::Mat K_cv = (cv::Mat_<double>(3, 3) << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
    cv::Mat rvec, tvec;
    ToRvecTvec(T_pred, rvec, tvec);
    std::vector<int> inliers;
    cv::theRNG().state = options_.pnp.ransac_seed;
    const bool ok = cv::solvePnPRansac(object, image, K_cv, cv::noArray(), rvec, tvec, /*useExtrinsicGuess=*/true,
                                       options_.pnp.ransac_iterations,
                                       static_cast<float>(options_.pnp.ransac_threshold_px),
                                       options_.pnp.ransac_confidence, inliers, cv::SOLVEPNP_AP3P);
    if (ok && static_cast<int>(inliers.size()) >= options_.min_inliers) {
      guess = FromRvecTvec(rvec, tvec);
      estimate.pnp_inliers = static_cast<int>(inliers.size());
    }
  }

  ScopedTimer timer(timings, "motion_ba");
  const optimization::MotionOnlyResult ba =
      optimization::MotionOnlyBA(guess, model_, p_w, observations, options_.motion_ba, stereo_cx_offset_px_);
  estimate.inliers = ba.report.num_inliers;
  if (!ba.report.usable || estimate.inliers < options_.min_inliers) return estimate;
  estimate.valid = true;
  estimate.T_w_c = ba.T_w_c;
  // Outliers keep their landmarks: dropping them loses good far points whenever the pose is briefly off.
  for (size_t i = 0; i < tracks.size(); ++i) {
    if (ba.report.inliers[i]) estimate.inlier_tracks.push_back(tracks[i]);
  }
  return estimate;
}

void VisualOdometry::CreateMetricLandmarks(const std::vector<Measurement>& measurements, const SE3d& T_w_c) {
  for (const Measurement& m : measurements) {
    if (!m.p_c || landmarks_.count(m.track)) continue;
    landmarks_[m.track] = Landmark{LandmarkId(next_landmark_id_++), T_w_c * *m.p_c};
  }
}

void VisualOdometry::CreateMonoLandmarks(const Keyframe& keyframe) {
  const optimization::Intrinsics& K = model_.left;
  const double min_parallax_rad = options_.mono_min_parallax_deg * std::numbers::pi / 180.0;
  const double max_error_px = options_.window_ba.outlier_threshold_px;
  for (const auto& [track, obs] : keyframe.tracks) {
    if (landmarks_.count(track)) continue;
    // The oldest keyframe that saw the track gives the widest baseline.
    const Keyframe* first = nullptr;
    for (const Keyframe& kf : window_) {
      if (&kf != &keyframe && kf.tracks.count(track)) {
        first = &kf;
        break;
      }
    }
    if (first == nullptr) continue;
    const Eigen::Vector2d& uv_first = first->tracks.at(track).uv;
    const geometry::TriangulatedPoint point = geometry::TriangulateTwoView(
        first->T_w_c, Ray(K, uv_first), keyframe.T_w_c, Ray(K, obs.uv), min_parallax_rad);
    if (!point.ok() || ReprojectionPx(K, first->T_w_c, point.p_w, uv_first) > max_error_px ||
        ReprojectionPx(K, keyframe.T_w_c, point.p_w, obs.uv) > max_error_px) {
      continue;
    }
    landmarks_[track] = Landmark{LandmarkId(next_landmark_id_++), point.p_w};
  }
}

void VisualOdometry::TryInitializeMono(const io::FrameInput& frame, const cv::Mat& left,
                                       const std::vector<Measurement>& measurements,
                                       OdometryResult& result, TimingStats& timings) {
  result.T_w_c = SE3d();
  if (!mono_reference_) {
    // The reference frame is the world: its pose is known by definition.
    mono_reference_ = MakeKeyframe(frame.id, SE3d(), measurements, left);
    frames_since_keyframe_ = 0;
    result.valid = true;
    return;
  }
  ++frames_since_keyframe_;
  std::vector<Eigen::Vector2d> uv_ref, uv_cur;
  std::vector<int64_t> tracks;
  std::vector<double> parallax;
  for (const Measurement& m : measurements) {
    const auto it = mono_reference_->tracks.find(m.track);
    if (it == mono_reference_->tracks.end()) continue;
    uv_ref.push_back(it->second.uv);
    uv_cur.push_back(m.obs.uv);
    tracks.push_back(m.track);
    parallax.push_back((m.obs.uv - it->second.uv).norm());
  }
  if (static_cast<int>(tracks.size()) < options_.mono_init.min_points) {
    // Too little of the reference is left: start again from this frame (the world moves with it).
    mono_reference_ = MakeKeyframe(frame.id, SE3d(), measurements, left);
    frames_since_keyframe_ = 0;
    return;
  }
  std::nth_element(parallax.begin(), parallax.begin() + parallax.size() / 2, parallax.end());
  if (parallax[parallax.size() / 2] < options_.mono_init.min_parallax_px) return;

  TwoViewInitResult init;
  {
    ScopedTimer timer(timings, "mono_init");
    init = InitializeTwoView(model_.left, uv_ref, uv_cur, options_.mono_init);
  }
  if (!init.ok) return;
  for (size_t i = 0; i < tracks.size(); ++i) {
    if (init.p_ref[i]) landmarks_[tracks[i]] = Landmark{LandmarkId(next_landmark_id_++), *init.p_ref[i]};
  }
  window_.push_back(*mono_reference_);
  window_.push_back(MakeKeyframe(frame.id, init.T_ref_cur, measurements, left));
  mono_reference_.reset();
  RunWindowBA(result, timings);
  UpdateKeyframeCache();
  initialized_ = true;
  // Constant velocity over the frames since the reference (which is the identity).
  T_w_prev_ = window_.back().T_w_c;
  T_prev_motion_ = SE3d::Exp(T_w_prev_.Log() / static_cast<double>(frames_since_keyframe_));
  frames_since_keyframe_ = 0;
  result.T_w_c = T_w_prev_;
  result.valid = true;
  result.keyframe = true;
  result.num_correspondences = init.num_triangulated;
  PruneLandmarks(measurements);
}

VisualOdometry::Keyframe VisualOdometry::MakeKeyframe(FrameId id, const SE3d& T_w_c,
                                                      const std::vector<Measurement>& measurements,
                                                      const cv::Mat& left) const {
  Keyframe keyframe;
  keyframe.id = id;
  keyframe.T_w_c = T_w_c;
  for (const Measurement& m : measurements) keyframe.tracks[m.track] = m.obs;
  if (options_.frame_graph.largest_flow_link) {
    keyframe.left = left.clone();
    for (const Measurement& m : measurements) keyframe.raw_uv[m.track] = m.uv_raw;
  }
  return keyframe;
}

TrackObservations VisualOdometry::LinkObservations(const Keyframe& newest, const Keyframe& link) const {
  TrackObservations out;
  const flow::PatchAlignmentOptions align;
  for (const auto& [track, uv_link] : link.raw_uv) {
    const auto it = newest.raw_uv.find(track);
    if (it == newest.raw_uv.end() || !landmarks_.contains(track) || !link.tracks.contains(track) ||
        !newest.tracks.contains(track)) {
      continue;
    }
    const std::optional<flow::LssdPatch> patch =
        flow::LssdPatch::Create(newest.left, it->second.cast<float>(), options_.tracker.patch_radius);
    if (!patch) continue;
    const flow::PatchAlignmentResult aligned = patch->Align(link.left, flow::PatchPose{uv_link.cast<float>(), 0.0f}, align);
    if (!aligned.converged) continue;
    optimization::Observation refined;
    refined.uv = UndistortPixel(info_.left, aligned.pose.centre.cast<double>());
    out[track] = refined;
  }
  return out;
}

bool VisualOdometry::DecideKeyframe(const std::vector<Measurement>& measurements, const PoseEstimate& estimate) const {
  std::vector<int64_t> ids;
  std::vector<Eigen::Vector2d> uv;
  for (const Measurement& m : measurements) {
    ids.push_back(m.track);
    uv.push_back(m.obs.uv);
  }
  const KeyframeCues cues = ComputeKeyframeCues(keyframe_uv_, keyframe_landmark_tracks_, ids, uv,
                                                estimate.inlier_tracks, frames_since_keyframe_);
  return IsKeyframe(cues, options_.keyframe);
}

void VisualOdometry::AddKeyframeAndOptimize(Keyframe keyframe, OdometryResult& result, TimingStats& timings) {
  window_.push_back(std::move(keyframe));
  while (static_cast<int>(window_.size()) > options_.window_size) {
    if (options_.frame_graph.largest_flow_link) link_candidates_.push_back(std::move(window_.front()));
    window_.pop_front();
  }
  while (static_cast<int>(link_candidates_.size()) > options_.frame_graph.candidate_keyframes) {
    link_candidates_.pop_front();
  }
  if (mode_ == OdometryMode::kMono) {
    ScopedTimer timer(timings, "keyframe");
    CreateMonoLandmarks(window_.back());
  }
  RunWindowBA(result, timings);
  UpdateKeyframeCache();
  frames_since_keyframe_ = 0;
}

void VisualOdometry::RunWindowBA(OdometryResult& result, TimingStats& timings) {
  if (window_.size() < 2) return;
  ScopedTimer timer(timings, "window_ba");
  // Stereo and RGB-D fix the gauge with the oldest pose; monocular also needs the scale, so it fixes the
  // two oldest once the window has a third keyframe.
  const size_t num_fixed = mode_ == OdometryMode::kMono && window_.size() >= 3 ? 2 : 1;
  // The window's keyframes, then the frame graph's link when there is one: the earlier keyframe with its
  // observations measured directly against the newest keyframe (its pose is refined with the window's).
  std::vector<Keyframe*> keyframes;
  for (Keyframe& k : window_) keyframes.push_back(&k);
  Keyframe link_keyframe;
  Keyframe* linked = nullptr;
  if (!link_candidates_.empty()) {
    std::vector<const TrackObservations*> candidates;
    for (const Keyframe& k : link_candidates_) candidates.push_back(&k.tracks);
    const std::optional<size_t> link =
        LargestFlowLink(window_.back().tracks, candidates, [&](int64_t track) { return landmarks_.count(track) > 0; },
                        options_.frame_graph.min_shared_landmarks);
    if (link) {
      linked = &link_candidates_[*link];
      link_keyframe.id = linked->id;
      link_keyframe.T_w_c = linked->T_w_c;
      link_keyframe.tracks = LinkObservations(window_.back(), *linked);
      keyframes.push_back(&link_keyframe);
      result.window_link = linked->id;
    }
  }
  optimization::WindowProblem problem;
  std::unordered_map<int64_t, int> views;
  for (size_t k = 0; k < keyframes.size(); ++k) {
    problem.frames.push_back({keyframes[k]->id, keyframes[k]->T_w_c, k < num_fixed});
    for (const auto& [track, obs] : keyframes[k]->tracks) {
      if (landmarks_.count(track)) ++views[track];
    }
  }
  // A landmark seen by one keyframe only fits its observation exactly and tells nothing about the poses.
  std::vector<int64_t> landmark_tracks;
  for (const auto& [track, count] : views) {
    if (count < 2) continue;
    const Landmark& lm = landmarks_.at(track);
    problem.landmarks.push_back({lm.id, lm.p_w, false});
    landmark_tracks.push_back(track);
  }
  std::vector<std::pair<size_t, int64_t>> observation_keys;  // (keyframe index, track)
  for (size_t k = 0; k < keyframes.size(); ++k) {
    for (const auto& [track, obs] : keyframes[k]->tracks) {
      const auto it = landmarks_.find(track);
      if (it == landmarks_.end() || views.at(track) < 2) continue;
      problem.observations.push_back({keyframes[k]->id, it->second.id, obs});
      observation_keys.emplace_back(k, track);
    }
  }
  problem.stereo_cx_offset_px = stereo_cx_offset_px_;
  optimization::StereoCxOffsetOptions offset;
  offset.estimate = estimate_cx_offset_;
  offset.absolute_sigma_px = options_.stereo_cx_offset.absolute_sigma_px;
  // The earlier windows' information about the offset, widened by the random walk: the prior of this one.
  const double walk_variance = std::pow(options_.stereo_cx_offset.random_walk_sigma_px, 2);
  const double prior_information =
      stereo_cx_offset_information_ > 0.0 ? 1.0 / (1.0 / stereo_cx_offset_information_ + walk_variance) : 0.0;
  offset.step_sigma_px =
      prior_information > 0.0 ? 1.0 / std::sqrt(prior_information) : std::numeric_limits<double>::infinity();
  const optimization::WindowResult ba = optimization::WindowBA(problem, model_, options_.window_ba, offset);
  result.window_observations = ba.report.num_observations;
  result.window_inliers = ba.report.num_inliers;
  if (!ba.report.usable) return;
  if (estimate_cx_offset_) {
    stereo_cx_offset_px_ = ba.stereo_cx_offset_px;
    stereo_cx_offset_information_ = prior_information + ba.report.stereo_cx_offset_information;
  }
  for (size_t k = 0; k < window_.size(); ++k) window_[k].T_w_c = ba.frames[k].T_w_c;
  if (linked) linked->T_w_c = ba.frames.back().T_w_c;
  for (size_t i = 0; i < landmark_tracks.size(); ++i) landmarks_.at(landmark_tracks[i]).p_w = ba.landmarks[i].p_w;
  // An outlier observation leaves its keyframe (it would only be rejected again); the landmark stays.
  for (size_t i = 0; i < observation_keys.size(); ++i) {
    if (!ba.report.inliers[i]) keyframes[observation_keys[i].first]->tracks.erase(observation_keys[i].second);
  }
}

void VisualOdometry::UpdateKeyframeCache() {
  keyframe_uv_.clear();
  keyframe_landmark_tracks_.clear();
  for (const auto& [track, obs] : window_.back().tracks) {
    keyframe_uv_[track] = obs.uv;
    if (landmarks_.count(track)) keyframe_landmark_tracks_.push_back(track);
  }
}

void VisualOdometry::PruneLandmarks(const std::vector<Measurement>& measurements) {
  std::unordered_set<int64_t> used;
  for (const Measurement& m : measurements) used.insert(m.track);
  for (const Keyframe& kf : window_) {
    for (const auto& entry : kf.tracks) used.insert(entry.first);
  }
  std::erase_if(landmarks_, [&](const auto& entry) { return used.count(entry.first) == 0; });
}

void VisualOdometry::FinishFrame(const SE3d& T_w_c) {
  T_prev_motion_ = T_w_prev_.inverse() * T_w_c;
  T_w_prev_ = T_w_c;
}

}  // namespace dynoflow::odometry
