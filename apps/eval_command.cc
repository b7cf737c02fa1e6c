// dynoflow eval traj|objects|flow: accuracy of trajectories, object tracks and optical flow.

#include <filesystem>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "dynoflow/common/error.h"
#include "dynoflow/eval/flow_metrics.h"
#include "dynoflow/eval/object_metrics.h"
#include "dynoflow/eval/trajectory_metrics.h"
#include "dynoflow/io/image_io.h"
#include "dynoflow/io/json_io.h"
#include "dynoflow/io/kitti_labels.h"
#include "dynoflow/io/object_io.h"
#include "dynoflow/io/trajectory.h"

namespace dynoflow::apps {
namespace {

// Prints the table and, when asked, writes the JSON.
void Report(const std::string& table, const nlohmann::json& json, const std::string& json_out) {
  fmt::print("{}", table);
  if (!json_out.empty()) io::WriteJsonFile(json_out, json);
}

io::Trajectory LoadTrajectory(const std::string& file, const std::string& format, const std::string& times) {
  const io::TrajectoryFormat f =
      format.empty() ? io::DetectTrajectoryFormat(file) : io::ParseTrajectoryFormat(format);
  std::optional<std::filesystem::path> times_file;
  if (!times.empty()) times_file = times;
  return io::ReadTrajectory(file, f, times_file);
}

// A file itself, or `name` inside a folder.
std::filesystem::path FileOrInFolder(const std::string& path, const std::string& name) {
  const std::filesystem::path p(path);
  return std::filesystem::is_directory(p) ? p / name : p;
}

void AddTrajEvalCommand(CLI::App& eval) {
  auto* cmd = eval.add_subcommand("traj", "ATE, RPE and KITTI t_err/r_err of an estimated trajectory");
  struct Args {
    std::string gt, est, format, gt_format, est_format, gt_times, est_times, align = "se3", json;
    double max_dt_s = 0.01;
    double rpe_delta = 1.0;
    std::string rpe_unit = "frames";
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--gt", a->gt, "ground-truth trajectory file")->required();
  cmd->add_option("--est", a->est, "estimated trajectory file")->required();
  cmd->add_option("--format", a->format, "format of both files: tum, kitti, euroc or dynoflow (default: detected)");
  cmd->add_option("--gt-format", a->gt_format, "format of the ground truth (overrides --format)");
  cmd->add_option("--est-format", a->est_format, "format of the estimate (overrides --format)");
  cmd->add_option("--gt-times", a->gt_times, "times file (seconds per line) for a kitti/dynoflow ground truth");
  cmd->add_option("--est-times", a->est_times, "times file for a kitti/dynoflow estimate");
  cmd->add_option("--align", a->align, "se3, sim3 or none")->capture_default_str();
  cmd->add_option("--max-dt", a->max_dt_s, "maximum timestamp difference for association (s)")->capture_default_str();
  cmd->add_option("--rpe-delta", a->rpe_delta, "RPE pair spacing")->capture_default_str();
  cmd->add_option("--rpe-unit", a->rpe_unit, "RPE spacing unit: frames or m")->capture_default_str();
  cmd->add_option("--json", a->json, "write the metrics as JSON to this file");
  cmd->callback([a] {
    const io::Trajectory gt = LoadTrajectory(a->gt, a->gt_format.empty() ? a->format : a->gt_format, a->gt_times);
    const io::Trajectory est = LoadTrajectory(a->est, a->est_format.empty() ? a->format : a->est_format, a->est_times);
    eval::TrajectoryMetricsOptions o;
    o.alignment = eval::ParseAlignment(a->align);
    o.max_time_diff_ns = SecondsToNs(a->max_dt_s);
    o.rpe_delta.value = a->rpe_delta;
    if (a->rpe_unit == "frames") {
      o.rpe_delta.unit = eval::RpeDelta::Unit::kFrames;
    } else if (a->rpe_unit == "m") {
      o.rpe_delta.unit = eval::RpeDelta::Unit::kMeters;
    } else {
      throw InputError(fmt::format("--rpe-unit must be 'frames' or 'm', got '{}'", a->rpe_unit));
    }
    if (const Status s = o.Validate(); !s.ok()) throw InputError(s.message());
    const Expected<eval::TrajectoryMetrics> m = eval::ComputeTrajectoryMetrics(est, gt, o);
    if (!m.ok()) throw InputError(fmt::format("{} vs {}: {}", a->est, a->gt, m.status().message()));
    Report(m->FormatTable(), m->ToJson(), a->json);
  });
}

void AddObjectsEvalCommand(CLI::App& eval) {
  auto* cmd = eval.add_subcommand("objects", "Per-object pose and motion errors, 3D IoU detection scores, MOT metrics");
  struct Args {
    std::string gt, est, criterion = "iou3d", json, camera_align = "se3";
    double min_iou = 0.25;
    double max_distance_m = 2.0;
    int64_t min_frames = 20;
    double min_height_px = 0.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--gt", a->gt, "ground truth: objects_gt.csv, or a dynoflow sequence folder holding it")->required();
  cmd->add_option("--est", a->est, "estimate: object_trajectories.csv, or a run output folder holding it")->required();
  cmd->add_option("--criterion", a->criterion, "per-frame matching: iou3d or centre")->capture_default_str();
  cmd->add_option("--min-iou", a->min_iou, "3D IoU gate for matching")->capture_default_str();
  cmd->add_option("--max-distance", a->max_distance_m, "centre distance gate (m) for --criterion centre")->capture_default_str();
  cmd->add_option("--min-frames", a->min_frames, "objects seen fewer frames are left out of the medians")->capture_default_str();
  cmd->add_option("--min-height-px", a->min_height_px,
                  "as KITTI's tracking benchmark (25): ground-truth objects whose 2D box (object_pose.txt beside "
                  "objects_gt.csv) is shorter are don't care in that frame, and estimates whose 2D box (objects.txt "
                  "beside object_trajectories.csv) is at most this tall are left out unless matched; 0 = every "
                  "object counts")
      ->capture_default_str();
  cmd->add_option("--camera-align", a->camera_align,
                  "when --est is a run folder: map its world onto the ground truth's by aligning "
                  "camera_trajectory.tum to gt_camera_trajectory.tum (se3, sim3 or none)")
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the metrics as JSON to this file");
  cmd->callback([a] {
    if (!(a->min_height_px >= 0.0)) throw InputError(fmt::format("--min-height-px must be >= 0, got {}", a->min_height_px));
    // A run folder's objects live in the estimate's world (its first camera): the camera alignment maps them.
    std::optional<geometry::Sim3d> S_gt_est;
    const std::filesystem::path run(a->est);
    const eval::Alignment camera_alignment = eval::ParseAlignment(a->camera_align);
    if (std::filesystem::is_directory(run) && camera_alignment != eval::Alignment::kNone) {
      const io::Trajectory cam_gt = LoadTrajectory((run / "gt_camera_trajectory.tum").string(), "tum", "");
      const io::Trajectory cam_est = LoadTrajectory((run / "camera_trajectory.tum").string(), "tum", "");
      eval::TrajectoryMetricsOptions to;
      to.alignment = camera_alignment;
      const Expected<eval::TrajectoryMetrics> m = eval::ComputeTrajectoryMetrics(cam_est, cam_gt, to);
      if (!m.ok()) throw InputError(run, "camera alignment: " + m.status().message());
      S_gt_est = m->S_gt_est;
    }
    const std::filesystem::path gt_file = FileOrInFolder(a->gt, "objects_gt.csv");
    const auto gt = io::ReadObjectsGt(gt_file);
    const std::filesystem::path est_file = FileOrInFolder(a->est, "object_trajectories.csv");
    const auto est = io::ReadObjectTrajectories(est_file);
    eval::DontCare dont_care;
    if (a->min_height_px > 0.0) {
      dont_care = eval::DontCareBelowHeight(io::ReadObjectPoses(gt_file.parent_path() / "object_pose.txt"),
                                            io::ParseKittiLabels(est_file.parent_path() / "objects.txt"),
                                            a->min_height_px);
    }
    eval::ObjectMetricsOptions o;
    if (a->criterion == "iou3d") {
      o.criterion = eval::MatchCriterion::kIou3d;
    } else if (a->criterion == "centre") {
      o.criterion = eval::MatchCriterion::kCentreDistance;
    } else {
      throw InputError(fmt::format("--criterion must be 'iou3d' or 'centre', got '{}'", a->criterion));
    }
    o.min_iou = a->min_iou;
    o.max_centre_distance_m = a->max_distance_m;
    o.min_frames_for_median = a->min_frames;
    if (const Status s = o.Validate(); !s.ok()) throw InputError(s.message());
    const eval::ObjectMetrics m = eval::ComputeObjectMetrics(gt, est, o, S_gt_est, dont_care);
    Report(m.FormatTable(), m.ToJson(), a->json);
  });
}

void AddFlowEvalCommand(CLI::App& eval) {
  auto* cmd = eval.add_subcommand("flow", "Endpoint error and Fl-all of an optical flow field");
  struct Args {
    std::string gt, est, mask, json;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--gt", a->gt, "ground-truth flow (.flo or KITTI .png)")->required();
  cmd->add_option("--est", a->est, "estimated flow (.flo or KITTI .png)")->required();
  cmd->add_option("--mask", a->mask, "optional 8-bit mask image: non-zero pixels are evaluated");
  cmd->add_option("--json", a->json, "write the metrics as JSON to this file");
  cmd->callback([a] {
    const cv::Mat gt = io::ReadFlow(a->gt);
    const cv::Mat est = io::ReadFlow(a->est);
    if (gt.size() != est.size()) {
      throw InputError(a->est, fmt::format("flow is {}x{}, ground truth {} is {}x{}", est.cols, est.rows, a->gt,
                                           gt.cols, gt.rows));
    }
    cv::Mat mask;
    if (!a->mask.empty()) {
      mask = io::ReadImage(a->mask, /*grey=*/true);
      if (mask.size() != gt.size()) throw InputError(a->mask, "mask size differs from the flow size");
    }
    const eval::FlowMetrics m = eval::ComputeFlowMetrics(est, gt, mask);
    Report(m.FormatTable(), m.ToJson(), a->json);
  });
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto* eval = app.add_subcommand("eval", "Evaluate trajectories, objects or optical flow against ground truth");
  eval->require_subcommand(1);
  AddTrajEvalCommand(*eval);
  AddObjectsEvalCommand(*eval);
  AddFlowEvalCommand(*eval);
}

}  // namespace dynoflow::apps
