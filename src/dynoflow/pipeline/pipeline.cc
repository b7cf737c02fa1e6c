#include "dynoflow/pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <type_traits>
#include <unordered_map>
#include <fstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "dynoflow/common/error.h"
#include "dynoflow/common/yaml_options.h"
#include "dynoflow/io/json_io.h"
#include "dynoflow/io/kitti_labels.h"
#include "dynoflow/io/object_io.h"
#include "dynoflow/io/point_cloud.h"
#include "dynoflow/io/trajectory.h"
#include "dynoflow/odometry/visual_odometry.h"
#include "dynoflow/pipeline/object_stage.h"

namespace dynoflow::pipeline {
namespace {

// Baseline: ground truth of frames 0 and 1, then constant velocity. Clearly not an estimator.
class ConstantVelocityBaseline final : public Frontend {
 public:
  std::string Name() const override { return "constant_velocity (baseline: extrapolates ground truth of frames 0-1)"; }

  FrameResult Track(const io::FrameInput& frame, const cv::Mat&, TimingStats& timings) override {
    ScopedTimer timer(timings, "frontend");
    FrameResult r{frame.id, frame.t_ns, {}, true};
    if (seen_ < 2) {
      if (!frame.T_w_c_gt) throw InputError(fmt::format("frame {}: the constant_velocity baseline needs ground-truth poses for frames 0 and 1", frame.id.value()));
      r.T_w_c = *frame.T_w_c_gt;
      if (seen_ == 1) {
        delta_ = last_.inverse() * r.T_w_c;
        dt_ns_ = frame.t_ns - last_t_;
      }
    } else {
      // Scale the per-frame motion by the time step so uneven frame rates stay consistent.
      const double s = dt_ns_ > 0 ? static_cast<double>(frame.t_ns - last_t_) / static_cast<double>(dt_ns_) : 1.0;
      r.T_w_c = last_ * geometry::SE3d::Exp(s * delta_.Log());
    }
    ++seen_;
    last_ = r.T_w_c;
    last_t_ = frame.t_ns;
    return r;
  }

 private:
  int seen_ = 0;
  geometry::SE3d last_;
  geometry::SE3d delta_;
  TimeNs last_t_ = 0;
  TimeNs dt_ns_ = 0;
};

// The optical-flow visual odometry on the static scene.
class VoFrontend final : public Frontend {
 public:
  VoFrontend(const io::SequenceInfo& info, const PipelineOptions& options) : odometry_(info, options.odometry) {}

  std::string Name() const override { return "vo (" + odometry::ToString(odometry_.mode()) + ")"; }

  FrameResult Track(const io::FrameInput& frame, const cv::Mat& dynamic_mask, TimingStats& timings) override {
    const odometry::OdometryResult r = odometry_.Process(frame, dynamic_mask);
    // The odometry's stages, its "total" as "frontend" (the pipeline's "total" is the whole frame).
    for (const std::string& stage : r.timings.Stages()) {
      const StageTiming t = r.timings.Get(stage);
      timings.Add(stage == "total" ? "frontend" : stage, t.total_ms);
    }
    last_flow_ = r.flow_fw;
    last_flow_bw_ = r.flow_bw;
    last_statics_ = r.static_observations;
    last_keyframe_observations_ = r.keyframe_observations;
    last_tracks_.clear();
    std::unordered_map<int64_t, Eigen::Vector2d> uv;
    for (size_t i = 0; i < r.tracks.size(); ++i) {
      const Eigen::Vector2d uv_cur = r.tracks.uv[i].cast<double>();
      uv[r.tracks.ids[i]] = uv_cur;
      const auto prev = prev_uv_.find(r.tracks.ids[i]);
      if (prev != prev_uv_.end()) last_tracks_.push_back({TrackId(r.tracks.ids[i]), prev->second, uv_cur});
    }
    prev_uv_ = std::move(uv);
    dynamic_sum_ += r.num_dynamic;
    ++frames_;
    keyframes_ += r.keyframe ? 1 : 0;
    tracks_sum_ += r.num_tracks;
    inliers_sum_ += r.inliers;
    return FrameResult{r.id, r.t_ns, r.T_w_c, r.valid, r.keyframe};
  }

  std::vector<tracking::PixelTrack> LastTracks() const override { return last_tracks_; }
  cv::Mat LastFlow() const override { return last_flow_; }
  cv::Mat LastBackwardFlow() const override { return last_flow_bw_; }
  std::vector<odometry::StaticObservation> LastStaticObservations() const override { return last_statics_; }
  std::vector<odometry::StaticObservation> LastKeyframeObservations() const override {
    return last_keyframe_observations_;
  }
  std::optional<odometry::BundleSetup> GlobalBundleSetup() const override { return odometry_.GlobalBundleSetup(); }
  std::vector<std::pair<LandmarkId, Eigen::Vector3d>> StaticMap() const override { return odometry_.Landmarks(); }

  nlohmann::json Stats() const override {
    const double n = std::max(1.0, static_cast<double>(frames_));
    return {{"mode", odometry::ToString(odometry_.mode())},
            {"keyframes", keyframes_},
            {"mean_tracks_per_frame", tracks_sum_ / n},
            {"mean_inliers_per_frame", inliers_sum_ / n},
            {"mean_dynamic_tracks_per_frame", dynamic_sum_ / n},
            {"mean_track_length_frames", odometry_.MeanTrackLength()},
            // Online calibration of a rectified rig's disparity offset (0 when not estimated).
            {"stereo_cx_offset_px", odometry_.StereoCxOffset()}};
  }

 private:
  odometry::VisualOdometry odometry_;
  std::vector<tracking::PixelTrack> last_tracks_;
  cv::Mat last_flow_, last_flow_bw_;
  std::vector<odometry::StaticObservation> last_statics_;
  std::vector<odometry::StaticObservation> last_keyframe_observations_;
  std::unordered_map<int64_t, Eigen::Vector2d> prev_uv_;  // last frame's track positions by id
  int64_t frames_ = 0;
  int64_t keyframes_ = 0;
  double tracks_sum_ = 0.0;
  double inliers_sum_ = 0.0;
  double dynamic_sum_ = 0.0;
};

// The YAML form of the options, for reading (YamlOptionsReader) and writing (YamlOptionsWriter).
template <typename V>
void VisitPipeline(V& v, PipelineOptions& o) {
  auto pipeline = v.Section("pipeline");
  pipeline.Field("frontend", o.frontend);
  pipeline.Field("masks", o.masks);
  pipeline.Field("detector", o.detector);
  pipeline.Field("detector_score_threshold", o.detector_score_threshold);
  pipeline.Field("detections", o.detections);
  pipeline.Field("objects", o.objects);
  auto agnostic = v.Section("class_agnostic");
  ClassAgnosticOptions& c = o.class_agnostic;
  agnostic.Field("scale", c.scale);
  agnostic.Field("flow_sigma_px", c.flow_sigma_px);
  agnostic.Field("flow_sigma_rel", c.flow_sigma_rel);
  agnostic.Field("disparity_sigma_px", c.disparity_sigma_px);
  agnostic.Field("rgbd_k_per_m", c.rgbd_k_per_m);
  agnostic.Field("outlier_probability", c.outlier_probability);
  agnostic.Field("min_ratio", c.min_ratio);
  agnostic.Field("min_area_px", c.min_area_px);
  agnostic.Field("min_gradient", c.min_gradient);
  agnostic.Field("open_radius_px", c.open_radius_px);
  agnostic.Field("margin_px", c.margin_px);
  agnostic.Field("max_fb_error_px", c.max_fb_error_px);
  auto mono = v.Section("monocular_objects");
  mono.Field("camera_height_m", o.monocular_objects.camera_height_m);
  mono.Field("min_box_px", o.monocular_objects.min_box_px);
  mono.Field("min_heading_displacement_m", o.monocular_objects.min_heading_displacement_m);
  auto statics = v.Section("static_instances");
  StaticInstanceOptions& si = o.static_instances;
  statics.Field("enabled", si.enabled);
  statics.Field("min_pixels", si.min_pixels);
  statics.Field("moving_fraction", si.moving_fraction);
  statics.Field("static_frames", si.static_frames);
  statics.Field("moving_frames", si.moving_frames);
  auto backend = v.Section("backend");
  ObjectBackendOptions& b = o.backend;
  backend.Field("enabled", b.enabled);
  backend.Field("window_frames", b.window_frames);
  backend.Field("dynamic_points", b.dynamic_points);
  backend.Field("refine_landmarks", b.refine_landmarks);
  backend.Field("refine_cameras", b.refine_cameras);
  backend.Field("pixel_sigma_px", b.pixel_sigma_px);
  backend.Field("robust_scale_px", b.robust_scale_px);
  backend.Field("motion_sigma_rot_rad", b.motion_sigma_rot_rad);
  backend.Field("motion_sigma_trans_m", b.motion_sigma_trans_m);
  backend.Field("estimator_sigma_rot_rad", b.estimator_sigma_rot_rad);
  backend.Field("estimator_sigma_trans_m", b.estimator_sigma_trans_m);
  backend.Field("max_iterations", b.max_iterations);
  backend.Field("min_object_points", b.min_object_points);
  backend.Field("object_depth", b.object_depth);
  backend.Field("reprojection_to_point_to_plane_ratio", b.reprojection_to_point_to_plane_ratio);
  backend.Field("point_to_plane_sigma_m", b.point_to_plane_sigma_m);
  backend.Field("box_sigma_px", b.box_sigma_px);
  auto global = v.Section("global_ba");
  global.Field("enabled", o.global_ba.enabled);
  global.Field("max_iterations", o.global_ba.max_iterations);
  global.Field("outlier_threshold_px", o.global_ba.outlier_threshold_px);
  auto odometry = v.Section("odometry");
  if constexpr (std::is_same_v<V, YamlOptionsReader>) {
    o.odometry = odometry::ReadOdometryOptions(odometry, o.odometry);
  } else {
    odometry::WriteOdometryOptions(odometry, o.odometry);
  }
}

}  // namespace

nlohmann::json Frontend::Stats() const { return nlohmann::json::object(); }

const std::vector<std::string>& FrontendNames() {
  static const std::vector<std::string> names = {"vo", "constant_velocity"};
  return names;
}

Status PipelineOptions::Validate() const {
  if (std::find(MaskSourceNames().begin(), MaskSourceNames().end(), masks) == MaskSourceNames().end()) {
    return Status::Error(fmt::format("unknown masks '{}' (available: {})", masks, fmt::join(MaskSourceNames(), ", ")));
  }
  if (std::find(perception::DetectorNames().begin(), perception::DetectorNames().end(), detector) ==
      perception::DetectorNames().end()) {
    return Status::Error(fmt::format("unknown detector '{}' (available: {})", detector,
                                     fmt::join(perception::DetectorNames(), ", ")));
  }
  if (!(detector_score_threshold >= 0.0f && detector_score_threshold <= 1.0f)) {
    return Status::Error(fmt::format("detector_score_threshold must be in [0, 1], got {}", detector_score_threshold));
  }
  if (Status s = class_agnostic.Validate(); !s.ok()) return Status::Error("class_agnostic: " + s.message());
  if (Status s = static_instances.Validate(); !s.ok()) return Status::Error("static_instances: " + s.message());
  if (Status s = backend.Validate(); !s.ok()) return Status::Error("backend: " + s.message());
  if (backend.enabled && !objects) return Status::Error("backend.enabled needs the object stage: pipeline.objects=true");
  if (Status s = global_ba.Validate(); !s.ok()) return Status::Error("global_ba: " + s.message());
  if (masks == "detector" && detector == "file" && detections.empty()) {
    return Status::Error("the file detector needs its detections: --set pipeline.detections=FILE");
  }
  if (masks == "ignore" && odometry.tracker.mode == flow::TemporalMode::kKlt) {
    return Status::Error("masks ignore needs the dense flow of a flow-based tracker mode, not klt");
  }
  if (std::find(FrontendNames().begin(), FrontendNames().end(), frontend) == FrontendNames().end()) {
    return Status::Error(fmt::format("unknown frontend '{}' (available: {})", frontend, fmt::join(FrontendNames(), ", ")));
  }
  if (Status s = odometry.Validate(); !s.ok()) return Status::Error("odometry: " + s.message());
  return Status::Ok();
}

PipelineOptions LoadPipelineOptions(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  const std::string source = file.empty() ? "command line" : file.string();
  YamlOptionsReader reader = file.empty() ? YamlOptionsReader::Empty(source) : YamlOptionsReader(file);
  for (const std::string& entry : overrides) {
    const size_t eq = entry.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError("bad option override '" + entry + "' (expected section.key=value)");
    }
    reader.Override(entry.substr(0, eq), entry.substr(eq + 1));
  }
  PipelineOptions o;
  VisitPipeline(reader, o);
  reader.CheckAllKeysUsed();
  if (const Status s = o.Validate(); !s.ok()) throw InputError(source, "invalid options: " + s.message());
  return o;
}

void SavePipelineOptions(const std::filesystem::path& file, const PipelineOptions& options) {
  PipelineOptions o = options;
  YamlOptionsWriter writer;
  VisitPipeline(writer, o);
  writer.Save(file);
}

std::unique_ptr<Frontend> CreateFrontend(const PipelineOptions& options, const io::SequenceInfo& info) {
  if (const Status s = options.Validate(); !s.ok()) throw InputError(s.message());
  if (options.frontend == "constant_velocity") {
    if (!info.has_gt_poses) {
      throw InputError(info.path, "the constant_velocity baseline needs ground-truth poses for its first two frames");
    }
    return std::make_unique<ConstantVelocityBaseline>();
  }
  return std::make_unique<VoFrontend>(info, options);
}

Pipeline::Pipeline(const io::SequenceInfo& info, const PipelineOptions& options)
    : info_(info), options_(options), frontend_(CreateFrontend(options, info)) {
  if (options.frontend != "vo") return;  // the baseline neither uses masks nor follows objects
  const odometry::OdometryMode mode = *odometry::ResolveMode(options.odometry.mode, info);
  perception::DetectorOptions detector;
  detector.backend = options.detector;
  detector.score_threshold = options.detector_score_threshold;
  detector.detections_path = options.detections;
  if (info.dataset_type == "kitti_tracking") detector.frame_key = perception::FrameKey::kKittiFrameNumber;
  masks_ = CreateMaskSource(options.masks, detector, options.class_agnostic, options.static_instances, info, mode);
  if (options.objects) {
    objects_ = std::make_unique<ObjectStage>(info, mode, options.odometry.tracker, options.backend,
                                             options.monocular_objects);
  }
  if (options.global_ba.enabled) graph_.emplace();
}

Pipeline::~Pipeline() = default;

std::optional<GlobalRefinement> Pipeline::RefineGlobally() {
  const std::optional<odometry::BundleSetup> setup = frontend_->GlobalBundleSetup();
  if (!graph_ || !setup) return std::nullopt;
  ScopedTimer timer(timings_, "global_ba");
  GlobalRefinement refined = graph_->Optimize(*setup, options_.global_ba);
  for (const auto& [id, p_w] : refined.landmarks) {
    const auto it = static_map_.find(id);
    if (it != static_map_.end()) it->second = p_w;
  }
  return refined;
}

std::vector<Eigen::Vector3d> Pipeline::StaticMap() const {
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_map_.size());
  for (const auto& entry : static_map_) points.push_back(entry.second);
  return points;
}

nlohmann::json Pipeline::FrontendStats() const { return frontend_->Stats(); }

nlohmann::json Pipeline::MaskStats() const { return masks_ ? masks_->Stats() : nlohmann::json(); }

FrameResult Pipeline::Process(const io::FrameInput& frame) {
  ScopedTimer timer(timings_, "total");
  const cv::Mat dynamic_mask = masks_ ? masks_->TrackerMask(frame, timings_) : cv::Mat();
  // Where the source knows the instances already, their depth is matched while the front end runs.
  if (objects_ && masks_) objects_->PrefetchDepth(frame, masks_->InstanceHint());
  FrameResult r = frontend_->Track(frame, dynamic_mask, timings_);
  if (r.keyframe) {
    for (const auto& [id, p_w] : frontend_->StaticMap()) static_map_[id] = p_w;
  }
  InstanceMasks instances;
  if (masks_) instances = masks_->Instances(
        frame, {r.T_w_c, r.pose_valid, frontend_->LastFlow(), frontend_->LastBackwardFlow()}, timings_);
  if (graph_ && r.pose_valid) graph_->Add(r.id, r.T_w_c, r.keyframe, frontend_->LastKeyframeObservations());
  if (objects_ && r.pose_valid) {
    const std::optional<odometry::BundleSetup> setup = frontend_->GlobalBundleSetup();
    ObjectStage::Input input{instances.mask,
                             instances.classes,
                             r.T_w_c,
                             frontend_->LastTracks(),
                             frontend_->LastFlow(),
                             frontend_->LastBackwardFlow(),
                             frontend_->LastStaticObservations(),
                             setup ? std::optional(setup->CurrentModel()) : std::nullopt};
    const ObjectStage::Output out = objects_->Process(frame, std::move(input), timings_);
    r.T_w_c = out.T_w_c;
    r.num_objects = static_cast<int>(std::count_if(out.objects.begin(), out.objects.end(),
                                                   [](const tracking::ObjectEstimate& o) { return o.confirmed; }));
  }
  return r;
}

RunSummary RunSequence(const io::Dataset& dataset, const PipelineOptions& options, const RunOptions& run) {
  const auto start = std::chrono::steady_clock::now();
  const io::SequenceInfo& info = dataset.Info();
  Pipeline pipeline(info, options);
  std::filesystem::create_directories(run.out_dir);

  const size_t n = run.max_frames < 0 ? dataset.Size() : std::min(dataset.Size(), static_cast<size_t>(run.max_frames));
  RunSummary summary;
  io::Trajectory trajectory;
  io::Trajectory gt_trajectory;
  struct Pose {
    FrameId id;
    TimeNs t_ns = 0;
    geometry::SE3d T_w_c;
  };
  std::vector<Pose> poses;  // written once the run ends (after the global bundle adjustment, when on)
  // EuRoC ground truth is the body (IMU) pose: report T_w_b = T_w_c * T_c_b to match it.
  const bool body_frame = info.dataset_type == "euroc";
  const geometry::SE3d T_c_b = info.T_b_c.inverse();
  TimingStats io_timings;
  // Bad input in a frame (a missing or corrupt file) ends the run there: the frames before it are written,
  // then the error is raised.
  std::optional<std::string> failure;  // the message of the InputError that stopped the run
  for (size_t i = 0; i < n; ++i) {
    io::FrameInput frame;
    FrameResult r;
    try {
      {
        ScopedTimer timer(io_timings, "load");
        frame = dataset.Load(i);
      }
      r = pipeline.Process(frame);
    } catch (const InputError& e) {
      failure = e.what();
      break;
    }
    if (frame.T_w_c_gt) gt_trajectory.Add(frame.t_ns, body_frame ? *frame.T_w_c_gt * T_c_b : *frame.T_w_c_gt);
    ++summary.frames;
    if (r.pose_valid) {
      ++summary.valid_poses;
      poses.push_back({r.id, r.t_ns, r.T_w_c});
    }
    if (run.progress) run.progress(i + 1, n);
  }
  nlohmann::json global_ba;  // the global bundle adjustment's counts (null when off)
  if (const std::optional<GlobalRefinement> refined = pipeline.RefineGlobally()) {
    for (Pose& p : poses) p.T_w_c = refined->corrections.at(p.id) * p.T_w_c;
    if (ObjectStage* objects = pipeline.MutableObjects()) objects->Correct(refined->corrections);
    global_ba = {{"solved", refined->solved},
                         {"keyframes", refined->keyframes},
                         {"observations", refined->observations},
                         {"inliers", refined->inliers},
                         {"stereo_cx_offset_px", refined->stereo_cx_offset_px}};
  }
  for (const Pose& p : poses) trajectory.Add(p.t_ns, body_frame ? p.T_w_c * T_c_b : p.T_w_c);
  if (summary.valid_poses < summary.frames) {
    summary.warnings.push_back(fmt::format("{} of {} frames have no pose", summary.frames - summary.valid_poses, summary.frames));
  }
  if (failure) {
    summary.warnings.push_back(
        fmt::format("stopped at frame {} of {}: {}", summary.frames, n, *failure));
  }

  const auto out = [&](const std::string& name) {
    summary.written.push_back(name);
    return run.out_dir / name;
  };
  io::WriteTrajectory(out("camera_trajectory.tum"), trajectory, io::TrajectoryFormat::kTum);
  io::WriteTrajectory(out("camera_trajectory.kitti"), trajectory, io::TrajectoryFormat::kKitti);
  if (!gt_trajectory.empty()) {
    io::WriteTrajectory(out("gt_camera_trajectory.tum"), gt_trajectory, io::TrajectoryFormat::kTum);
  }
  SavePipelineOptions(out("config.yaml"), options);
  if (options.frontend == "vo") {
    const std::vector<Eigen::Vector3d> map = pipeline.StaticMap();
    summary.static_points = map.size();
    io::WritePly(out("static_map.ply"), map);
  }
  if (const ObjectStage* objects = pipeline.Objects()) {
    if (!objects->enabled()) {
      summary.warnings.push_back("no object trajectories: " + objects->DisabledReason());
    } else {
      summary.objects = objects->NumObjects();
      io::WriteObjectTrajectories(out("object_trajectories.csv"), objects->Trajectories());
      io::WriteKittiLabels(out("objects.txt"), objects->Labels());
    }
  }
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  summary.frontend = pipeline.FrontendName();
  summary.timings = pipeline.Timings();
  summary.timings.Merge(io_timings);
  const nlohmann::json j = {
      {"dataset", {{"type", info.dataset_type}, {"path", info.path.string()}, {"frames", info.num_frames}}},
      {"config", "config.yaml"},
      {"frontend", pipeline.FrontendName()},
      {"frontend_stats", pipeline.FrontendStats()},
      {"dynamic_masks", pipeline.MaskStats()},
      {"trajectory_frame", body_frame ? "body (IMU)" : "left camera"},
      {"counts",
       {{"frames", summary.frames},
        {"valid_poses", summary.valid_poses},
        {"objects", summary.objects},
        {"static_map_points", summary.static_points}}},
      {"timings_ms", summary.timings.ToJson()},
      {"global_ba", global_ba},
      {"wall_s", summary.wall_s},
      {"warnings", summary.warnings},
      {"error", failure ? nlohmann::json(*failure) : nlohmann::json()},
  };
  summary.written.push_back("summary.json");
  io::WriteJsonFile(run.out_dir / "summary.json", j);
  if (failure) throw RunStopped(*failure, summary.frames);
  return summary;
}

}  // namespace dynoflow::pipeline
