#include "dynoflow/eval/object_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "dynoflow/common/assignment.h"
#include "dynoflow/common/check.h"
#include "dynoflow/common/error.h"
#include "dynoflow/eval/iou3d.h"
#include "dynoflow/eval/json_util.h"

namespace dynoflow::eval {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Object {
  int64_t id = 0;
  io::ObjectClass cls = io::ObjectClass::kUnknown;
  geometry::SE3d T_w_o;
  OrientedBox box;
  bool ignored = false;  // a "don't care" ground-truth object, or a small estimate left out unless matched
};

// The objects of one frame and their pairwise quantities, ground truth in rows, estimates in columns.
struct Frame {
  std::vector<Object> gt;
  std::vector<Object> est;
  Eigen::MatrixXd iou;
  Eigen::MatrixXd cost;  // matching cost under the criterion, +inf where the gate (or the class) fails
};

// One frame of one ground-truth object, and the estimate it was matched to there.
struct Appearance {
  int64_t frame = 0;
  geometry::SE3d T_w_o_gt;
  std::optional<int64_t> track_id;
  geometry::SE3d T_w_o_est;
};

void InsertUnique(std::set<std::pair<int64_t, int64_t>>& seen, int64_t frame, int64_t id, const char* what) {
  if (!seen.emplace(frame, id).second) {
    throw InputError(fmt::format("{}: object id {} appears twice in frame {}", what, id, frame));
  }
}

std::map<int64_t, Frame> GroupByFrame(const std::vector<io::ObjectGtRow>& gt,
                                      const std::vector<io::ObjectTrajectoryRow>& est,
                                      const std::optional<geometry::Sim3d>& S_gt_est, const DontCare& dont_care) {
  std::map<int64_t, Frame> frames;
  std::set<std::pair<int64_t, int64_t>> seen_gt, seen_est;
  for (const io::ObjectGtRow& row : gt) {
    InsertUnique(seen_gt, row.frame, row.object_id, "ground-truth objects");
    frames[row.frame].gt.push_back({row.object_id, row.cls, row.T_w_o, ObjectBox(row.T_w_o, row.size),
                                    dont_care.gt.count({row.frame, row.object_id}) > 0});
  }
  for (const io::ObjectTrajectoryRow& row : est) {
    InsertUnique(seen_est, row.frame, row.object_id, "estimated objects");
    geometry::SE3d T_w_o = row.T_w_o;
    Eigen::Vector3d size = row.size;
    if (S_gt_est) {
      T_w_o = (*S_gt_est * geometry::Sim3d::FromSE3(T_w_o)).ToSE3();
      size *= S_gt_est->scale();
    }
    frames[row.frame].est.push_back({row.object_id, row.cls, T_w_o, ObjectBox(T_w_o, size),
                                     dont_care.estimates.count({row.frame, row.object_id}) > 0});
  }
  return frames;
}

void ComputePairwise(const ObjectMetricsOptions& options, Frame& frame) {
  const auto n = static_cast<Eigen::Index>(frame.gt.size());
  const auto m = static_cast<Eigen::Index>(frame.est.size());
  frame.iou.resize(n, m);
  frame.cost.resize(n, m);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) {
      const Object& g = frame.gt[i];
      const Object& e = frame.est[j];
      frame.iou(i, j) = Iou3d(g.box, e.box);
      double cost = kInf;
      if (!options.same_class_only || g.cls == e.cls) {
        if (options.criterion == MatchCriterion::kIou3d) {
          if (frame.iou(i, j) >= options.min_iou) cost = 1.0 - frame.iou(i, j);
        } else {
          const double d = (g.T_w_o.translation() - e.T_w_o.translation()).norm();
          if (d <= options.max_centre_distance_m) cost = d;
        }
      }
      frame.cost(i, j) = cost;
    }
  }
}

// Takes the "don't care" ground-truth objects out of a frame, with the estimates the frame's gated
// assignment matches to them, and the small estimates it matches to nothing (the pairwise matrices keep the
// rows and columns left); adds the numbers taken out to the counts.
void DropIgnored(Frame& frame, int64_t& num_ignored_gt, int64_t& num_ignored_est) {
  const auto ignored = [](const Object& o) { return o.ignored; };
  if (std::none_of(frame.gt.begin(), frame.gt.end(), ignored) &&
      std::none_of(frame.est.begin(), frame.est.end(), ignored)) {
    return;
  }
  // Small estimates go unless matched; matched ones go with a don't-care match.
  std::vector<bool> drop_est(frame.est.size());
  for (size_t j = 0; j < frame.est.size(); ++j) drop_est[j] = frame.est[j].ignored;
  for (const AssignedPair& p : SolveAssignment(frame.cost)) drop_est[p.col] = frame.gt[p.row].ignored;
  std::vector<int> rows, cols;
  for (size_t i = 0; i < frame.gt.size(); ++i) {
    if (!frame.gt[i].ignored) rows.push_back(static_cast<int>(i));
  }
  for (size_t j = 0; j < frame.est.size(); ++j) {
    if (!drop_est[j]) cols.push_back(static_cast<int>(j));
  }
  if (rows.size() == frame.gt.size() && cols.size() == frame.est.size()) return;
  num_ignored_gt += static_cast<int64_t>(frame.gt.size() - rows.size());
  num_ignored_est += static_cast<int64_t>(frame.est.size() - cols.size());
  std::vector<Object> gt, est;
  for (const int i : rows) gt.push_back(frame.gt[i]);
  for (const int j : cols) est.push_back(frame.est[j]);
  frame.gt = std::move(gt);
  frame.est = std::move(est);
  frame.iou = Eigen::MatrixXd(frame.iou(rows, cols));
  frame.cost = Eigen::MatrixXd(frame.cost(rows, cols));
}

DetectionScores ScoreDetections(const std::map<int64_t, Frame>& frames, const ObjectMetricsOptions& options,
                                double threshold) {
  DetectionScores scores;
  scores.iou_threshold = threshold;
  for (const auto& [frame_id, frame] : frames) {
    Eigen::MatrixXd cost(frame.iou.rows(), frame.iou.cols());
    for (Eigen::Index i = 0; i < cost.rows(); ++i) {
      for (Eigen::Index j = 0; j < cost.cols(); ++j) {
        const bool class_ok = !options.same_class_only || frame.gt[i].cls == frame.est[j].cls;
        cost(i, j) = class_ok && frame.iou(i, j) >= threshold ? 1.0 - frame.iou(i, j) : kInf;
      }
    }
    const auto tp = static_cast<int64_t>(SolveAssignment(cost).size());
    scores.true_positives += tp;
    scores.false_positives += static_cast<int64_t>(frame.est.size()) - tp;
    scores.false_negatives += static_cast<int64_t>(frame.gt.size()) - tp;
  }
  const auto tp = static_cast<double>(scores.true_positives);
  scores.precision = Ratio(tp, tp + static_cast<double>(scores.false_positives));
  scores.recall = Ratio(tp, tp + static_cast<double>(scores.false_negatives));
  scores.f1 = Ratio(2.0 * tp, 2.0 * tp + static_cast<double>(scores.false_positives + scores.false_negatives));
  return scores;
}

// CLEAR MOT over the frames in order; fills the appearances of every ground-truth object.
MotScores MatchOverTime(const std::map<int64_t, Frame>& frames, const ObjectMetricsOptions& options,
                        std::map<int64_t, std::vector<Appearance>>& appearances) {
  MotScores mot;
  double sum_similarity = 0.0;
  std::map<int64_t, int64_t> last_track;  // ground-truth id -> estimated id of its latest match
  for (const auto& [frame_id, frame] : frames) {
    const auto n = static_cast<int>(frame.gt.size());
    const auto m = static_cast<int>(frame.est.size());
    std::vector<int> est_of_gt(n, -1);
    std::vector<bool> est_taken(m, false);
    // Matches that continue from an earlier frame are kept while they pass the gate.
    for (int i = 0; i < n; ++i) {
      const auto last = last_track.find(frame.gt[i].id);
      if (last == last_track.end()) continue;
      for (int j = 0; j < m; ++j) {
        if (!est_taken[j] && frame.est[j].id == last->second && std::isfinite(frame.cost(i, j))) {
          est_of_gt[i] = j;
          est_taken[j] = true;
        }
      }
    }
    std::vector<int> rows, cols;
    for (int i = 0; i < n; ++i) {
      if (est_of_gt[i] < 0) rows.push_back(i);
    }
    for (int j = 0; j < m; ++j) {
      if (!est_taken[j]) cols.push_back(j);
    }
    const Eigen::MatrixXd rest = frame.cost(rows, cols);
    for (const AssignedPair& p : SolveAssignment(rest)) {
      const int i = rows[p.row];
      const int j = cols[p.col];
      est_of_gt[i] = j;
      const auto last = last_track.find(frame.gt[i].id);
      if (last != last_track.end() && last->second != frame.est[j].id) ++mot.id_switches;
    }

    int matches = 0;
    for (int i = 0; i < n; ++i) {
      Appearance a{frame_id, frame.gt[i].T_w_o, std::nullopt, geometry::SE3d()};
      if (const int j = est_of_gt[i]; j >= 0) {
        ++matches;
        last_track[frame.gt[i].id] = frame.est[j].id;
        a.track_id = frame.est[j].id;
        a.T_w_o_est = frame.est[j].T_w_o;
        sum_similarity += options.criterion == MatchCriterion::kIou3d ? frame.iou(i, j) : frame.cost(i, j);
      }
      appearances[frame.gt[i].id].push_back(a);
    }
    mot.num_gt += n;
    mot.num_matches += matches;
    mot.num_false_positives += m - matches;
    mot.num_misses += n - matches;
  }
  const auto num_gt = static_cast<double>(mot.num_gt);
  mot.mota = Ratio(num_gt - static_cast<double>(mot.num_misses + mot.num_false_positives + mot.id_switches), num_gt);
  mot.motp = Ratio(sum_similarity, static_cast<double>(mot.num_matches));
  return mot;
}

// IDF1 from the one-to-one assignment of ground-truth to estimated ids with the most frames together.
void ScoreIdentities(const std::map<int64_t, Frame>& frames, MotScores& mot) {
  std::map<int64_t, int> gt_index, est_index;
  int64_t num_gt = 0, num_est = 0;
  for (const auto& [frame_id, frame] : frames) {
    for (const Object& g : frame.gt) gt_index.emplace(g.id, static_cast<int>(gt_index.size()));
    for (const Object& e : frame.est) est_index.emplace(e.id, static_cast<int>(est_index.size()));
    num_gt += static_cast<int64_t>(frame.gt.size());
    num_est += static_cast<int64_t>(frame.est.size());
  }
  Eigen::MatrixXd together = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(gt_index.size()),
                                                   static_cast<Eigen::Index>(est_index.size()));
  for (const auto& [frame_id, frame] : frames) {
    for (Eigen::Index i = 0; i < frame.cost.rows(); ++i) {
      for (Eigen::Index j = 0; j < frame.cost.cols(); ++j) {
        if (std::isfinite(frame.cost(i, j))) together(gt_index[frame.gt[i].id], est_index[frame.est[j].id]) += 1.0;
      }
    }
  }
  double idtp = 0.0;
  for (const AssignedPair& p : SolveAssignment(-together)) idtp += together(p.row, p.col);
  mot.idtp = static_cast<int64_t>(idtp);
  mot.idfn = num_gt - mot.idtp;
  mot.idfp = num_est - mot.idtp;
  mot.idf1 = Ratio(2.0 * idtp, static_cast<double>(num_gt + num_est));
}

ObjectErrors ErrorsOfObject(int64_t gt_id, io::ObjectClass cls, const std::vector<Appearance>& appearances) {
  ObjectErrors errors;
  errors.gt_id = gt_id;
  errors.cls = cls;
  errors.num_frames = static_cast<int64_t>(appearances.size());
  std::map<int64_t, int64_t> frames_per_track;
  bool previous_matched = false;
  for (const Appearance& a : appearances) {
    if (a.track_id) {
      ++errors.num_matched_frames;
      ++frames_per_track[*a.track_id];
      if (!previous_matched && errors.num_matched_frames > 1) ++errors.fragmentations;
    }
    previous_matched = a.track_id.has_value();
  }
  errors.num_track_ids = static_cast<int64_t>(frames_per_track.size());
  for (const auto& [track, count] : frames_per_track) {
    if (count > errors.num_track_frames) {
      errors.track_id = track;
      errors.num_track_frames = count;
    }
  }
  if (!errors.track_id) return errors;

  double sum_sq_centre = 0.0;
  double sum_sq_motion = 0.0;
  double sum_motion_rot = 0.0;
  int64_t num_motions = 0;
  const Appearance* previous = nullptr;
  for (const Appearance& a : appearances) {
    if (a.track_id != errors.track_id) {
      previous = nullptr;
      continue;
    }
    sum_sq_centre += (a.T_w_o_est.translation() - a.T_w_o_gt.translation()).squaredNorm();
    if (previous != nullptr && previous->frame + 1 == a.frame) {
      const Eigen::Vector3d step_gt = a.T_w_o_gt.translation() - previous->T_w_o_gt.translation();
      const Eigen::Vector3d step_est = a.T_w_o_est.translation() - previous->T_w_o_est.translation();
      const geometry::SO3d turn_gt = a.T_w_o_gt.so3() * previous->T_w_o_gt.so3().inverse();
      const geometry::SO3d turn_est = a.T_w_o_est.so3() * previous->T_w_o_est.so3().inverse();
      sum_sq_motion += (step_est - step_gt).squaredNorm();
      sum_motion_rot += (turn_est.inverse() * turn_gt).Angle();
      ++num_motions;
    }
    previous = &a;
  }
  errors.centre_ate_m = std::sqrt(sum_sq_centre / static_cast<double>(errors.num_track_frames));
  if (num_motions > 0) {
    errors.motion_trans_rmse_m = std::sqrt(sum_sq_motion / static_cast<double>(num_motions));
    errors.motion_rot_mean_deg = sum_motion_rot / static_cast<double>(num_motions) * kRadToDeg;
  }
  return errors;
}

std::optional<double> Median(std::vector<double> values) {
  if (values.empty()) return std::nullopt;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

std::string ToString(MatchCriterion criterion) {
  return criterion == MatchCriterion::kIou3d ? "iou3d" : "centre_distance";
}

std::string Num(const std::optional<double>& v, int precision = 3) {
  return v ? fmt::format("{:.{}f}", *v, precision) : std::string("-");
}

}  // namespace

DontCare DontCareBelowHeight(const std::vector<io::ObjectPoseRow>& gt_boxes,
                             const std::vector<io::KittiLabel>& estimated_boxes, double min_height_px) {
  DontCare dont_care;
  if (!(min_height_px > 0.0)) return dont_care;
  for (const io::ObjectPoseRow& row : gt_boxes) {
    if (row.box.height < min_height_px) dont_care.gt.emplace(row.frame, row.object_id);
  }
  for (const io::KittiLabel& label : estimated_boxes) {
    if (!label.IsDontCare() && label.y2 - label.y1 <= min_height_px) dont_care.estimates.emplace(label.frame, label.track_id);
  }
  return dont_care;
}

Status ObjectMetricsOptions::Validate() const {
  if (!(min_iou > 0.0 && min_iou <= 1.0)) return Status::Error("min_iou must be in (0, 1]");
  if (!(max_centre_distance_m > 0.0)) return Status::Error("max_centre_distance_m must be > 0");
  for (const double t : detection_iou_thresholds) {
    if (!(t > 0.0 && t <= 1.0)) return Status::Error("detection_iou_thresholds must be in (0, 1]");
  }
  if (min_frames_for_median < 1) return Status::Error("min_frames_for_median must be >= 1");
  return Status::Ok();
}

ObjectMetrics ComputeObjectMetrics(const std::vector<io::ObjectGtRow>& gt,
                                   const std::vector<io::ObjectTrajectoryRow>& est,
                                   const ObjectMetricsOptions& options,
                                   const std::optional<geometry::Sim3d>& S_gt_est, const DontCare& dont_care) {
  const Status valid = options.Validate();
  DYNOFLOW_CHECK(valid.ok()) << valid.message();
  std::map<int64_t, Frame> frames = GroupByFrame(gt, est, S_gt_est, dont_care);
  int64_t num_ignored_gt = 0, num_ignored_est = 0;
  for (auto& [frame_id, frame] : frames) {
    ComputePairwise(options, frame);
    DropIgnored(frame, num_ignored_gt, num_ignored_est);
  }

  ObjectMetrics metrics;
  metrics.criterion = options.criterion;
  metrics.gate = options.criterion == MatchCriterion::kIou3d ? options.min_iou : options.max_centre_distance_m;
  metrics.min_frames_for_median = options.min_frames_for_median;
  for (const double threshold : options.detection_iou_thresholds) {
    metrics.detection.push_back(ScoreDetections(frames, options, threshold));
  }
  std::map<int64_t, std::vector<Appearance>> appearances;
  metrics.mot = MatchOverTime(frames, options, appearances);
  metrics.mot.num_ignored_gt = num_ignored_gt;
  metrics.mot.num_ignored_est = num_ignored_est;
  ScoreIdentities(frames, metrics.mot);

  std::map<int64_t, io::ObjectClass> gt_class;
  std::set<int64_t> moving;
  for (const io::ObjectGtRow& row : gt) {
    gt_class.emplace(row.object_id, row.cls);
    if (row.moving) moving.insert(row.object_id);
  }
  struct Values {
    int64_t num_objects = 0;
    std::vector<double> centre, motion_trans, motion_rot;
    void Add(const ObjectErrors& e) {
      ++num_objects;
      centre.push_back(*e.centre_ate_m);
      if (e.motion_trans_rmse_m) motion_trans.push_back(*e.motion_trans_rmse_m);
      if (e.motion_rot_mean_deg) motion_rot.push_back(*e.motion_rot_mean_deg);
    }
    ObjectMedians Medians() {
      return {num_objects, Median(centre), Median(motion_trans), Median(motion_rot)};
    }
  };
  Values all, all_moving;
  for (const auto& [gt_id, list] : appearances) {
    ObjectErrors errors = ErrorsOfObject(gt_id, gt_class.at(gt_id), list);
    errors.moving = moving.count(gt_id) > 0;
    metrics.mot.fragmentations += errors.fragmentations;
    if (errors.num_frames >= options.min_frames_for_median && errors.centre_ate_m) {
      all.Add(errors);
      if (errors.moving) all_moving.Add(errors);
    }
    metrics.objects.push_back(std::move(errors));
  }
  metrics.medians = all.Medians();
  metrics.moving_medians = all_moving.Medians();
  return metrics;
}

namespace {

nlohmann::json MediansToJson(const ObjectMedians& m, int64_t min_frames) {
  return {{"min_frames", min_frames},
          {"num_objects", m.num_objects},
          {"centre_ate_m", OptionalToJson(m.centre_ate_m)},
          {"motion_trans_rmse_m", OptionalToJson(m.motion_trans_rmse_m)},
          {"motion_rot_mean_deg", OptionalToJson(m.motion_rot_mean_deg)}};
}

}  // namespace

nlohmann::json ObjectMetrics::ToJson() const {
  nlohmann::json detection_json = nlohmann::json::array();
  for (const DetectionScores& d : detection) {
    detection_json.push_back({{"iou_threshold", d.iou_threshold},
                              {"true_positives", d.true_positives},
                              {"false_positives", d.false_positives},
                              {"false_negatives", d.false_negatives},
                              {"precision", OptionalToJson(d.precision)},
                              {"recall", OptionalToJson(d.recall)},
                              {"f1", OptionalToJson(d.f1)}});
  }
  nlohmann::json objects_json = nlohmann::json::array();
  for (const ObjectErrors& o : objects) {
    objects_json.push_back({{"gt_id", o.gt_id},
                            {"class", io::ToString(o.cls)},
                            {"num_frames", o.num_frames},
                            {"num_matched_frames", o.num_matched_frames},
                            {"track_id", OptionalToJson(o.track_id)},
                            {"num_track_frames", o.num_track_frames},
                            {"num_track_ids", o.num_track_ids},
                            {"fragmentations", o.fragmentations},
                            {"centre_ate_m", OptionalToJson(o.centre_ate_m)},
                            {"motion_trans_rmse_m", OptionalToJson(o.motion_trans_rmse_m)},
                            {"motion_rot_mean_deg", OptionalToJson(o.motion_rot_mean_deg)},
                            {"moving", o.moving}});
  }
  return nlohmann::json{
      {"criterion", ToString(criterion)},
      {"gate", gate},
      {"mot",
       {{"num_gt", mot.num_gt},
        {"num_matches", mot.num_matches},
        {"num_false_positives", mot.num_false_positives},
        {"num_misses", mot.num_misses},
        {"num_ignored_gt", mot.num_ignored_gt},
        {"num_ignored_est", mot.num_ignored_est},
        {"id_switches", mot.id_switches},
        {"fragmentations", mot.fragmentations},
        {"mota", OptionalToJson(mot.mota)},
        {"motp", OptionalToJson(mot.motp)},
        {"idtp", mot.idtp},
        {"idfp", mot.idfp},
        {"idfn", mot.idfn},
        {"idf1", OptionalToJson(mot.idf1)}}},
      {"detection", detection_json},
      {"median", MediansToJson(medians, min_frames_for_median)},
      {"median_moving", MediansToJson(moving_medians, min_frames_for_median)},
      {"objects", objects_json},
  };
}

std::string ObjectMetrics::FormatTable() const {
  std::string out = fmt::format("objects: matching by {} (gate {:g})\n", ToString(criterion), gate);
  out += fmt::format("  MOTA {}  MOTP {}  IDF1 {}  ID switches {}  fragmentations {}\n", Num(mot.mota), Num(mot.motp),
                     Num(mot.idf1), mot.id_switches, mot.fragmentations);
  out += fmt::format("  ground truth {}  matches {}  false positives {}  misses {}\n", mot.num_gt, mot.num_matches,
                     mot.num_false_positives, mot.num_misses);
  if (mot.num_ignored_gt > 0 || mot.num_ignored_est > 0) {
    out += fmt::format("  left out as don't care: {} ground-truth objects, {} estimates (matched to them, or small "
                       "and matched to nothing)\n",
                       mot.num_ignored_gt, mot.num_ignored_est);
  }
  for (const DetectionScores& d : detection) {
    out += fmt::format("  detection @ IoU {:.2f}: precision {}  recall {}  F1 {}\n", d.iou_threshold, Num(d.precision),
                       Num(d.recall), Num(d.f1));
  }
  for (const auto& [m, which] : {std::pair{&medians, ""}, std::pair{&moving_medians, " moving"}}) {
    out += fmt::format("  medians over {}{} objects seen >= {} frames: centre ATE {} m, motion {} m/frame, {} deg/frame\n",
                       m->num_objects, which, min_frames_for_median, Num(m->centre_ate_m),
                       Num(m->motion_trans_rmse_m), Num(m->motion_rot_mean_deg));
  }
  out += fmt::format("  {:>6} {:<11}{:>7}{:>7}{:>8}{:>7}{:>7}{:>10}{:>12}{:>12}\n", "gt id", "class", "moves", "frames",
                     "matched", "track", "ids", "ATE [m]", "mot. [m]", "mot. [deg]");
  for (const ObjectErrors& o : objects) {
    out += fmt::format("  {:>6} {:<11}{:>7}{:>7}{:>8}{:>7}{:>7}{:>10}{:>12}{:>12}\n", o.gt_id, io::ToString(o.cls),
                       o.moving ? "yes" : "no", o.num_frames, o.num_matched_frames, o.track_id ? std::to_string(*o.track_id) : "-",
                       o.num_track_ids, Num(o.centre_ate_m), Num(o.motion_trans_rmse_m, 4),
                       Num(o.motion_rot_mean_deg, 4));
  }
  return out;
}

}  // namespace dynoflow::eval
