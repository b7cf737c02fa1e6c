#pragma once
// Object (dynamic-scene) accuracy from per-frame ground-truth objects and estimated object tracks, both with
// world poses T_w_o (origin at the 3D box centre) and sizes (length, width, height).
//
// Per frame, ground-truth objects are matched one-to-one to estimated objects by the Hungarian method on a
// cost (1 - 3D IoU, or centre distance in metres) among the pairs that pass the gate (IoU >= min_iou, or
// distance <= max_centre_distance_m), taking the most pairs first. As in py-motmetrics' CLEAR MOT, a ground
// truth object keeps the track it was last matched to whenever that pair still passes the gate; the rest is
// matched by the Hungarian method, and a match to a different track than the last one is an ID switch.
//
// Over time each ground-truth object is given the estimated track it was matched to in the most frames
// (the lower id on a tie); its errors are measured over the frames where it was matched to that track:
//   - centre ATE: RMSE of |t_w_o,est - t_w_o,gt| (m);
//   - motion error (the object's RPE) between consecutive frames k-1, k matched to that track: RMSE of the
//     error of the box centre's step, |(c_est(k) - c_est(k-1)) - (c_gt(k) - c_gt(k-1))| (m/frame), and mean
//     angle of R_turn,est^-1 R_turn,gt with the world-frame turn R_turn = R_w_o(k) R_w_o(k-1)^-1 (deg/frame).
//     Both are independent of where the world origin lies. (The translation of the world-frame motion
//     H_w = T_w_o(k) T_w_o(k-1)^-1 is not: it multiplies a rotation error by the object's distance to the
//     origin, 0.9 m per degree at 50 m.)
//
// Medians of these errors are over the objects seen in enough frames: all of them, and the moving ones
// (marked moving by the ground truth in at least one frame; parked cars far ahead otherwise dominate).
//
// Identities (IDF1) use py-motmetrics' global assignment: the ground-truth and estimated ids are matched
// one-to-one so that the number of frames where the two objects pass the gate together (IDTP) is largest.
//
// Objects may be left out of the scores as KITTI's tracking benchmark leaves them out (DontCare):
//   - a ground-truth object marked "don't care" in a frame (KITTI's labels: too small or too far to
//     annotate; DontCareBelowHeight: a 2D box shorter than KITTI's 25 px), with the estimate matched to it
//     by that frame's gated one-to-one assignment: neither a miss, a match nor a false positive, and not
//     part of the object's errors or frame count;
//   - a small estimate (KITTI's devkit: a 2D box of at most 25 px) matched to no ground-truth object: not a
//     false positive. Matched, it counts as any other.

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "dynoflow/common/status.h"
#include "dynoflow/geometry/sim3.h"
#include "dynoflow/io/kitti_labels.h"
#include "dynoflow/io/object_io.h"

namespace dynoflow::eval {

enum class MatchCriterion {
  kIou3d,           // 3D IoU of the oriented boxes
  kCentreDistance,  // Euclidean distance of the box centres (m)
};

struct ObjectMetricsOptions {
  MatchCriterion criterion = MatchCriterion::kIou3d;
  double min_iou = 0.25;               // gate for kIou3d
  double max_centre_distance_m = 2.0;  // gate for kCentreDistance
  bool same_class_only = false;        // forbid matches between different classes
  std::vector<double> detection_iou_thresholds = {0.25, 0.5, 0.7};
  int64_t min_frames_for_median = 20;  // objects seen in fewer ground-truth frames are left out of the medians

  Status Validate() const;
};

// Errors of one ground-truth object.
struct ObjectErrors {
  int64_t gt_id = 0;
  io::ObjectClass cls = io::ObjectClass::kUnknown;
  int64_t num_frames = 0;                 // frames where the ground truth has the object
  int64_t num_matched_frames = 0;         // of those, frames matched to any estimated track
  std::optional<int64_t> track_id;        // the track matched most often; absent if never matched
  int64_t num_track_frames = 0;           // frames matched to track_id (where the errors are measured)
  int64_t num_track_ids = 0;              // distinct estimated tracks it was matched to (track fragments)
  int64_t fragmentations = 0;             // times being matched was interrupted and resumed (MOT "Frag")
  std::optional<double> centre_ate_m;
  std::optional<double> motion_trans_rmse_m;   // per frame; absent without two consecutive matched frames
  std::optional<double> motion_rot_mean_deg;   // per frame
  bool moving = false;                         // the ground truth marks it moving in at least one frame
};

// 3D detection quality at one IoU threshold, over all frames (per-frame one-to-one matching).
struct DetectionScores {
  double iou_threshold = 0.0;
  int64_t true_positives = 0;
  int64_t false_positives = 0;
  int64_t false_negatives = 0;
  std::optional<double> precision;  // each absent when its denominator is 0
  std::optional<double> recall;
  std::optional<double> f1;
};

struct MotScores {
  int64_t num_gt = 0;       // ground-truth objects summed over frames
  int64_t num_matches = 0;
  int64_t num_false_positives = 0;
  int64_t num_misses = 0;
  int64_t num_ignored_gt = 0;   // "don't care" ground-truth objects summed over frames (not in num_gt)
  int64_t num_ignored_est = 0;  // estimates left out: matched to those, or small and matched to nothing
  int64_t id_switches = 0;
  int64_t fragmentations = 0;
  std::optional<double> mota;  // 1 - (misses + false positives + id switches) / num_gt
  // Mean 3D IoU of the matches for kIou3d (as TrackEval and the KITTI devkit), mean centre distance (m)
  // for kCentreDistance.
  std::optional<double> motp;
  int64_t idtp = 0;
  int64_t idfp = 0;
  int64_t idfn = 0;
  std::optional<double> idf1;  // 2 IDTP / (2 IDTP + IDFP + IDFN)
};

// Medians of the per-object errors over the objects seen in >= min_frames_for_median ground-truth frames
// that have the value.
struct ObjectMedians {
  int64_t num_objects = 0;
  std::optional<double> centre_ate_m;
  std::optional<double> motion_trans_rmse_m;
  std::optional<double> motion_rot_mean_deg;
};

struct ObjectMetrics {
  MatchCriterion criterion = MatchCriterion::kIou3d;
  double gate = 0.0;  // min_iou or max_centre_distance_m
  MotScores mot;
  std::vector<DetectionScores> detection;
  std::vector<ObjectErrors> objects;  // by ground-truth id
  // Medians over objects with num_frames >= min_frames_for_median that have the value.
  int64_t min_frames_for_median = 0;
  ObjectMedians medians;         // all objects (parked ones too)
  ObjectMedians moving_medians;  // objects the ground truth marks moving in at least one frame

  nlohmann::json ToJson() const;
  std::string FormatTable() const;
};

// What is left out of the scores (above), as (frame, object id) pairs.
struct DontCare {
  std::set<std::pair<int64_t, int64_t>> gt;         // ground-truth objects, with the estimates matched to them
  std::set<std::pair<int64_t, int64_t>> estimates;  // estimates left out when matched to nothing
};

// KITTI's rule: the ground-truth objects whose 2D box (io::ReadObjectPoses of a dynoflow sequence's
// object_pose.txt) is shorter than min_height_px, and the estimates whose 2D box (io::ParseKittiLabels of a
// run's objects.txt) is at most min_height_px tall. Nothing for min_height_px <= 0.
DontCare DontCareBelowHeight(const std::vector<io::ObjectPoseRow>& gt_boxes,
                             const std::vector<io::KittiLabel>& estimated_boxes, double min_height_px);

// Ground truth and estimates may list frames in any order; a frame with no row has no object. An (frame, id)
// pair that appears twice is an InputError. S_gt_est, when given (e.g. TrajectoryMetrics::S_gt_est of the
// camera trajectory), maps the estimated world frame onto the ground-truth one and is applied to every
// estimated pose (its scale also to the sizes) before matching. `dont_care` leaves objects out (above);
// pairs without a row are unused.
ObjectMetrics ComputeObjectMetrics(const std::vector<io::ObjectGtRow>& gt,
                                   const std::vector<io::ObjectTrajectoryRow>& est,
                                   const ObjectMetricsOptions& options = {},
                                   const std::optional<geometry::Sim3d>& S_gt_est = std::nullopt,
                                   const DontCare& dont_care = {});

}  // namespace dynoflow::eval
