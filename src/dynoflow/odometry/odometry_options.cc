#include "dynoflow/odometry/odometry_options.h"

#include <cmath>
#include <map>

#include "dynoflow/common/error.h"

namespace dynoflow::odometry {
namespace {

const std::map<std::string, OdometryMode>& ModeNames() {
  static const std::map<std::string, OdometryMode> names = {{"auto", OdometryMode::kAuto},
                                                            {"stereo", OdometryMode::kStereo},
                                                            {"rgbd", OdometryMode::kRgbd},
                                                            {"mono", OdometryMode::kMono}};
  return names;
}

// One description of each options struct's YAML form, for reading (YamlOptionsReader) and writing
// (YamlOptionsWriter).
template <typename V>
void VisitDis(V v, flow::DisOptions& o) {
  if (v.Has("preset")) {  // a preset sets every field; the keys after it override single ones
    flow::DisPreset preset = flow::DisPreset::kMedium;
    v.Enum("preset", preset,
           {{"ultrafast", flow::DisPreset::kUltrafast}, {"fast", flow::DisPreset::kFast}, {"medium", flow::DisPreset::kMedium}});
    o = flow::DisOptions::FromPreset(preset);
  }
  v.Field("finest_scale", o.finest_scale);
  v.Field("patch_size", o.patch_size);
  v.Field("patch_stride", o.patch_stride);
  v.Field("gradient_descent_iterations", o.gradient_descent_iterations);
  v.Field("variational_refinement_iterations", o.variational_refinement_iterations);
  v.Field("variational_refinement_alpha", o.variational_refinement_alpha);
  v.Field("variational_refinement_gamma", o.variational_refinement_gamma);
  v.Field("variational_refinement_delta", o.variational_refinement_delta);
  v.Field("use_mean_normalization", o.use_mean_normalization);
  v.Field("use_spatial_propagation", o.use_spatial_propagation);
}

template <typename V>
void VisitTracker(V v, flow::PointTrackerOptions& o) {
  v.Enum("mode", o.mode,
         {{"klt", flow::TemporalMode::kKlt},
          {"flow_warp", flow::TemporalMode::kFlowWarp},
          {"flow_warp_refine", flow::TemporalMode::kFlowWarpRefine}});
  v.Enum("lookup", o.lookup, {{"bilinear", flow::FlowLookup::kBilinear}, {"nearest", flow::FlowLookup::kNearest}});
  v.Field("cell_size", o.cell_size);
  v.Field("fast_threshold", o.fast_threshold);
  v.Field("border", o.border);
  v.Field("fb_consistent_keypoints", o.fb_consistent_keypoints);
  v.Field("fb_threshold_px", o.fb_threshold_px);
  v.Field("backward_flow", o.backward_flow);
  v.Field("klt_levels", o.klt_levels);
  v.Field("klt_window", o.klt_window);
  v.Field("patch_radius", o.patch_radius);
  v.Field("refine_iterations", o.refine_iterations);
  v.Field("refine_max_residual", o.refine_max_residual);
  v.Field("epipolar_threshold_px", o.epipolar_threshold_px);
}

template <typename V>
void VisitBundle(V v, optimization::BundleOptions& o) {
  v.Enum("loss", o.loss.type,
         {{"trivial", optimization::LossType::kTrivial},
          {"huber", optimization::LossType::kHuber},
          {"cauchy", optimization::LossType::kCauchy}});
  v.Field("loss_scale_px", o.loss.scale_px);
  v.Field("max_iterations", o.max_iterations);
  v.Field("function_tolerance", o.function_tolerance);
  v.Field("parameter_tolerance", o.parameter_tolerance);
  v.Field("outlier_threshold_px", o.outlier_threshold_px);
  v.Field("outlier_rounds", o.outlier_rounds);
  v.Field("dense_schur_max_poses", o.dense_schur_max_poses);
  v.Field("num_threads", o.num_threads);
}

template <typename V>
void VisitOdometry(V& v, OdometryOptions& o) {
  v.Enum("mode", o.mode, ModeNames());
  v.Field("flow_backend", o.flow_backend);
  VisitDis(v.Section("flow").Section("dis"), o.flow.dis);
  v.Field("use_dataset_flow", o.use_dataset_flow);
  VisitTracker(v.Section("tracker"), o.tracker);
  {
    auto pnp = v.Section("pnp");
    pnp.Field("ransac_threshold_px", o.pnp.ransac_threshold_px);
    pnp.Field("ransac_iterations", o.pnp.ransac_iterations);
    pnp.Field("ransac_confidence", o.pnp.ransac_confidence);
    pnp.Field("ransac_seed", o.pnp.ransac_seed);
    pnp.Field("min_correspondences", o.pnp.min_correspondences);
  }
  v.Field("min_inliers", o.min_inliers);
  VisitBundle(v.Section("motion_ba"), o.motion_ba);
  {
    auto kf = v.Section("keyframe");
    kf.Field("min_parallax_px", o.keyframe.min_parallax_px);
    kf.Field("min_tracked_fraction", o.keyframe.min_tracked_fraction);
    kf.Field("max_interval", o.keyframe.max_interval);
  }
  v.Field("window_size", o.window_size);
  {
    auto graph = v.Section("frame_graph");
    graph.Field("largest_flow_link", o.frame_graph.largest_flow_link);
    graph.Field("candidate_keyframes", o.frame_graph.candidate_keyframes);
    graph.Field("min_shared_landmarks", o.frame_graph.min_shared_landmarks);
  }
  VisitBundle(v.Section("window_ba"), o.window_ba);
  {
    auto offset = v.Section("stereo_cx_offset");
    offset.Field("estimate", o.stereo_cx_offset.estimate);
    offset.Field("random_walk_sigma_px", o.stereo_cx_offset.random_walk_sigma_px);
    offset.Field("absolute_sigma_px", o.stereo_cx_offset.absolute_sigma_px);
  }
  {
    auto lm = v.Section("landmarks");
    lm.Field("min_depth_m", o.landmarks.min_depth_m);
    lm.Field("max_depth_m", o.landmarks.max_depth_m);
    lm.Field("stereo_max_depth_baselines", o.landmarks.stereo_max_depth_baselines);
    lm.Field("stereo_min_parallax_deg", o.landmarks.stereo_min_parallax_deg);
    lm.Field("rgbd_virtual_baseline_m", o.landmarks.rgbd_virtual_baseline_m);
  }
  {
    auto init = v.Section("mono_init");
    init.Field("min_parallax_px", o.mono_init.min_parallax_px);
    init.Field("ransac_threshold_px", o.mono_init.ransac_threshold_px);
    init.Field("ransac_confidence", o.mono_init.ransac_confidence);
    init.Field("min_points", o.mono_init.min_points);
    init.Field("min_point_parallax_deg", o.mono_init.min_point_parallax_deg);
    init.Field("max_reprojection_px", o.mono_init.max_reprojection_px);
  }
  v.Field("mono_min_parallax_deg", o.mono_min_parallax_deg);
}

}  // namespace

Expected<OdometryMode> ParseOdometryMode(const std::string& name) {
  const auto it = ModeNames().find(name);
  if (it != ModeNames().end()) return it->second;
  return Status::Error("unknown odometry mode '" + name + "' (expected auto, stereo, rgbd or mono)");
}

std::string ToString(OdometryMode mode) {
  switch (mode) {
    case OdometryMode::kAuto:
      return "auto";
    case OdometryMode::kStereo:
      return "stereo";
    case OdometryMode::kRgbd:
      return "rgbd";
    case OdometryMode::kMono:
      return "mono";
  }
  return "?";
}

Expected<OdometryMode> ResolveMode(OdometryMode requested, const io::SequenceInfo& info) {
  switch (requested) {
    case OdometryMode::kAuto:
      if (info.has_stereo()) return OdometryMode::kStereo;
      if (info.has_depth()) return OdometryMode::kRgbd;
      return OdometryMode::kMono;
    case OdometryMode::kStereo:
      if (!info.has_stereo()) return Status::Error("stereo odometry needs a stereo sequence");
      return requested;
    case OdometryMode::kRgbd:
      if (!info.has_depth()) return Status::Error("RGB-D odometry needs a sequence with depth");
      return requested;
    case OdometryMode::kMono:
      return requested;
  }
  return Status::Error("unknown odometry mode");
}

Status StereoCxOffsetCalibrationOptions::Validate() const {
  if (!(random_walk_sigma_px > 0.0 && std::isfinite(random_walk_sigma_px))) {
    return Status::Error("random_walk_sigma_px must be finite and > 0");
  }
  if (!(absolute_sigma_px > 0.0 && std::isfinite(absolute_sigma_px))) {
    return Status::Error("absolute_sigma_px must be finite and > 0");
  }
  return Status::Ok();
}

Status PnpOptions::Validate() const {
  if (!(ransac_threshold_px > 0.0)) return Status::Error("pnp ransac_threshold_px must be > 0");
  if (ransac_iterations < 1) return Status::Error("pnp ransac_iterations must be >= 1");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    return Status::Error("pnp ransac_confidence must be in (0, 1)");
  }
  if (min_correspondences < 6) return Status::Error("pnp min_correspondences must be >= 6");
  return Status::Ok();
}

OdometryOptions::OdometryOptions() {
  // Chosen on the KITTI, EuRoC and synthetic clips (see the odometry tests). DIS only seeds the tracker,
  // whose patch refinement gives the sub-pixel accuracy, so the ultrafast preset suffices; a larger patch
  // and a looser forward-backward gate keep tracks alive through the large flow of driving; 40 px cells
  // (about 250 tracks at 1242x375) keep the accuracy and the per-frame cost within 30 ms on one core.
  flow.dis = flow::DisOptions::FromPreset(flow::DisPreset::kUltrafast);
  tracker.cell_size = 40;
  tracker.patch_radius = 4;
  tracker.fb_threshold_px = 2.0;
  motion_ba.max_iterations = 5;
  motion_ba.outlier_threshold_px = 2.5;
  window_ba.max_iterations = 5;
  window_ba.outlier_threshold_px = 2.5;
}

Status OdometryOptions::Validate() const {
  const auto prefixed = [](const std::string& prefix, const Status& s) {
    return s.ok() ? s : Status::Error(prefix + s.message());
  };
  if (flow_backend.empty() && !use_dataset_flow) return Status::Error("flow_backend must name a backend");
  if (Status s = prefixed("flow.dis: ", flow.dis.Validate()); !s.ok()) return s;
  if (Status s = prefixed("tracker: ", tracker.Validate()); !s.ok()) return s;
  if (Status s = pnp.Validate(); !s.ok()) return s;
  if (min_inliers < 6) return Status::Error("min_inliers must be >= 6");
  if (Status s = prefixed("motion_ba: ", motion_ba.Validate()); !s.ok()) return s;
  if (Status s = keyframe.Validate(); !s.ok()) return s;
  if (window_size < 2) return Status::Error("window_size must be >= 2 keyframes");
  if (Status s = frame_graph.Validate(); !s.ok()) return s;
  if (Status s = prefixed("window_ba: ", window_ba.Validate()); !s.ok()) return s;
  if (Status s = prefixed("stereo_cx_offset: ", stereo_cx_offset.Validate()); !s.ok()) return s;
  if (Status s = landmarks.Validate(); !s.ok()) return s;
  if (Status s = mono_init.Validate(); !s.ok()) return s;
  if (!(mono_min_parallax_deg > 0.0)) return Status::Error("mono_min_parallax_deg must be > 0");
  return Status::Ok();
}

OdometryOptions ReadOdometryOptions(YamlOptionsReader& reader, const OdometryOptions& defaults) {
  OdometryOptions o = defaults;
  VisitOdometry(reader, o);
  return o;
}

void WriteOdometryOptions(YamlOptionsWriter& writer, const OdometryOptions& options) {
  OdometryOptions o = options;
  VisitOdometry(writer, o);
}

OdometryOptions LoadOdometryOptions(const std::filesystem::path& file) {
  YamlOptionsReader root(file);
  YamlOptionsReader reader = root.Section("odometry");
  const OdometryOptions options = ReadOdometryOptions(reader);
  reader.CheckAllKeysUsed();
  const Status status = options.Validate();
  if (!status.ok()) throw InputError(file, "invalid odometry options: " + status.message());
  return options;
}

}  // namespace dynoflow::odometry
