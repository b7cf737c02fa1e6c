#include "dynoflow/eval/object_metrics.h"

#include <cmath>
#include <functional>
#include <numbers>
#include <set>
#include <tuple>
#include <utility>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dynoflow/common/error.h"

namespace dynoflow::eval {
namespace {

using geometry::SE3d;
using geometry::Sim3d;
using geometry::SO3d;
using ::testing::HasSubstr;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
const Eigen::Vector3d kCarSize(4.0, 1.6, 1.5);  // length, width, height

// Yaw about the object's (and world's) vertical y axis.
SE3d Pose(const Eigen::Vector3d& p, double yaw = 0.0) { return SE3d(SO3d::Exp(Eigen::Vector3d(0, yaw, 0)), p); }

io::ObjectGtRow Gt(int64_t frame, int64_t id, const SE3d& T_w_o, io::ObjectClass cls = io::ObjectClass::kCar) {
  io::ObjectGtRow row;
  row.frame = frame;
  row.object_id = id;
  row.cls = cls;
  row.moving = true;
  row.T_w_o = T_w_o;
  row.size = kCarSize;
  return row;
}

io::ObjectTrajectoryRow Est(int64_t frame, int64_t id, const SE3d& T_w_o, io::ObjectClass cls = io::ObjectClass::kCar) {
  io::ObjectTrajectoryRow row;
  row.frame = frame;
  row.object_id = id;
  row.cls = cls;
  row.T_w_o = T_w_o;
  row.size = kCarSize;
  return row;
}

// Car 1 drives along x at 1 m per frame, car 2 along z at 0.5 m per frame, 10 m apart.
SE3d Car1(int64_t k) { return Pose({static_cast<double>(k), 0, 20}); }
SE3d Car2(int64_t k) { return Pose({-10, 0, 10 + 0.5 * static_cast<double>(k)}, std::numbers::pi / 2); }

const ObjectErrors& ObjectWithId(const ObjectMetrics& m, int64_t id) {
  for (const ObjectErrors& o : m.objects) {
    if (o.gt_id == id) return o;
  }
  ADD_FAILURE() << "no object " << id;
  return m.objects.front();
}

TEST(ObjectMetricsTest, PerfectTracking) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 30; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    gt.push_back(Gt(k, 2, Car2(k)));
    est.push_back(Est(k, 102, Car2(k)));
    est.push_back(Est(k, 101, Car1(k)));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  EXPECT_EQ(m.mot.num_gt, 60);
  EXPECT_EQ(m.mot.num_matches, 60);
  EXPECT_EQ(m.mot.id_switches, 0);
  EXPECT_NEAR(*m.mot.mota, 1.0, 1e-12);
  EXPECT_NEAR(*m.mot.motp, 1.0, 1e-9);
  EXPECT_NEAR(*m.mot.idf1, 1.0, 1e-12);
  ASSERT_EQ(m.detection.size(), 3u);
  for (const DetectionScores& d : m.detection) {
    EXPECT_NEAR(*d.precision, 1.0, 1e-12) << d.iou_threshold;
    EXPECT_NEAR(*d.recall, 1.0, 1e-12) << d.iou_threshold;
    EXPECT_NEAR(*d.f1, 1.0, 1e-12) << d.iou_threshold;
  }
  ASSERT_EQ(m.objects.size(), 2u);
  for (const auto& [gt_id, track_id] : {std::pair{1, 101}, std::pair{2, 102}}) {
    const ObjectErrors& o = ObjectWithId(m, gt_id);
    EXPECT_EQ(o.track_id, track_id);
    EXPECT_EQ(o.num_frames, 30);
    EXPECT_EQ(o.num_track_frames, 30);
    EXPECT_EQ(o.num_track_ids, 1);
    EXPECT_EQ(o.fragmentations, 0);
    EXPECT_NEAR(*o.centre_ate_m, 0.0, 1e-12);
    EXPECT_NEAR(*o.motion_trans_rmse_m, 0.0, 1e-9);
    EXPECT_NEAR(*o.motion_rot_mean_deg, 0.0, 1e-6);
  }
  EXPECT_EQ(m.medians.num_objects, 2);
  EXPECT_NEAR(*m.medians.centre_ate_m, 0.0, 1e-12);
}

TEST(ObjectMetricsTest, ConstantOffsetHasCentreErrorButNoMotionError) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 10; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, 5, SE3d(Car1(k).so3(), Car1(k).translation() + Eigen::Vector3d(0.3, 0, 0))));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  const ObjectErrors& o = ObjectWithId(m, 1);
  EXPECT_NEAR(*o.centre_ate_m, 0.3, 1e-12);
  // Without rotation, a constant world offset cancels in H_w = T_w_o(k) T_w_o(k-1)^-1.
  EXPECT_NEAR(*o.motion_trans_rmse_m, 0.0, 1e-12);
  // Shifted along the length: IoU = (4 - 0.3) / (4 + 0.3).
  EXPECT_NEAR(*m.mot.motp, 3.7 / 4.3, 1e-9);
  EXPECT_NEAR(*m.detection[2].recall, 1.0, 1e-12);  // 0.86 > 0.7
}

TEST(ObjectMetricsTest, KnownMotionErrors) {
  // Translation: the estimate moves 5 cm per frame too far along x, so E = H_est^-1 H_gt = (I, -v).
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  const Eigen::Vector3d v(0.05, 0, 0);
  double sum_sq = 0.0;
  for (int64_t k = 0; k < 10; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, 1, SE3d(SO3d(), Car1(k).translation() + static_cast<double>(k) * v)));
    sum_sq += std::pow(0.05 * static_cast<double>(k), 2);
  }
  // Rotation: an object spinning in place at the world origin, estimated 0.2 deg per frame too fast.
  const double rate = 0.05;
  const double extra = 0.2 / kRadToDeg;
  for (int64_t k = 0; k < 10; ++k) {
    gt.push_back(Gt(k, 2, Pose(Eigen::Vector3d::Zero(), rate * static_cast<double>(k))));
    est.push_back(Est(k, 2, Pose(Eigen::Vector3d::Zero(), (rate + extra) * static_cast<double>(k))));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  const ObjectErrors& moving = ObjectWithId(m, 1);
  EXPECT_NEAR(*moving.motion_trans_rmse_m, 0.05, 1e-9);
  EXPECT_NEAR(*moving.motion_rot_mean_deg, 0.0, 1e-6);
  EXPECT_NEAR(*moving.centre_ate_m, std::sqrt(sum_sq / 10.0), 1e-12);
  const ObjectErrors& spinning = ObjectWithId(m, 2);
  EXPECT_NEAR(*spinning.motion_rot_mean_deg, 0.2, 1e-6);
  EXPECT_NEAR(*spinning.motion_trans_rmse_m, 0.0, 1e-12);
  EXPECT_NEAR(*spinning.centre_ate_m, 0.0, 1e-12);
}

TEST(ObjectMetricsTest, MotionErrorsDoNotDependOnTheWorldOrigin) {
  // The object of KnownMotionErrors that spins 0.2 deg per frame too fast, now 50 m from the world origin:
  // its centre stays put, so the error is all rotation. (The translation of H_est^-1 H_gt would read
  // 50 m * 0.2 deg = 0.17 m per frame.)
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  const Eigen::Vector3d far(30.0, 0.0, 40.0);
  const double rate = 0.05;
  const double extra = 0.2 / kRadToDeg;
  for (int64_t k = 0; k < 10; ++k) {
    gt.push_back(Gt(k, 1, Pose(far, rate * static_cast<double>(k))));
    est.push_back(Est(k, 1, Pose(far, (rate + extra) * static_cast<double>(k))));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  const ObjectErrors& o = ObjectWithId(m, 1);
  EXPECT_NEAR(*o.motion_rot_mean_deg, 0.2, 1e-6);
  EXPECT_NEAR(*o.motion_trans_rmse_m, 0.0, 1e-9);
}

TEST(ObjectMetricsTest, IdSwitchAndIdf1) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 10; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, k < 5 ? 11 : 12, Car1(k)));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  EXPECT_EQ(m.mot.id_switches, 1);
  EXPECT_NEAR(*m.mot.mota, 1.0 - 1.0 / 10.0, 1e-12);
  EXPECT_EQ(m.mot.idtp, 5);
  EXPECT_EQ(m.mot.idfp, 5);
  EXPECT_EQ(m.mot.idfn, 5);
  EXPECT_NEAR(*m.mot.idf1, 0.5, 1e-12);
  const ObjectErrors& o = ObjectWithId(m, 1);
  EXPECT_EQ(o.num_track_ids, 2);
  EXPECT_EQ(o.track_id, 11);  // 5 frames each: the lower id
  EXPECT_EQ(o.num_track_frames, 5);
  EXPECT_EQ(o.num_matched_frames, 10);
  EXPECT_EQ(o.fragmentations, 0);
  // Motion errors only between consecutive frames of track 11.
  EXPECT_NEAR(*o.motion_trans_rmse_m, 0.0, 1e-12);
}

TEST(ObjectMetricsTest, MissesFalsePositivesAndFragmentation) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 10; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    if (k < 3 || k > 5) est.push_back(Est(k, 7, Car1(k)));
    if (k < 2) est.push_back(Est(k, 9, Pose({50, 0, 50})));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  EXPECT_EQ(m.mot.num_misses, 3);
  EXPECT_EQ(m.mot.num_false_positives, 2);
  EXPECT_EQ(m.mot.id_switches, 0);  // the same track resumes
  EXPECT_EQ(m.mot.fragmentations, 1);
  EXPECT_NEAR(*m.mot.mota, 1.0 - (3.0 + 2.0) / 10.0, 1e-12);
  const DetectionScores& d = m.detection[0];
  EXPECT_EQ(d.true_positives, 7);
  EXPECT_EQ(d.false_positives, 2);
  EXPECT_EQ(d.false_negatives, 3);
  EXPECT_NEAR(*d.precision, 7.0 / 9.0, 1e-12);
  EXPECT_NEAR(*d.recall, 0.7, 1e-12);
  EXPECT_NEAR(*d.f1, 14.0 / 19.0, 1e-12);
  const ObjectErrors& o = ObjectWithId(m, 1);
  EXPECT_EQ(o.fragmentations, 1);
  EXPECT_EQ(o.num_matched_frames, 7);
  // IDF1: track 7 covers 7 of 10 ground-truth frames; 9 estimates in all.
  EXPECT_NEAR(*m.mot.idf1, 2.0 * 7.0 / (10.0 + 9.0), 1e-12);
}

TEST(ObjectMetricsTest, KeepsTheEarlierTrackWhileItPassesTheGate) {
  // Track 21 is the better match in frame 0; in frame 1 track 22 overlaps more, but 21 still passes.
  const std::vector<io::ObjectGtRow> gt = {Gt(0, 1, Car1(0)), Gt(1, 1, Car1(1))};
  const std::vector<io::ObjectTrajectoryRow> est = {
      Est(0, 21, Pose(Car1(0).translation() + Eigen::Vector3d(0.2, 0, 0))),
      Est(0, 22, Pose(Car1(0).translation() + Eigen::Vector3d(1.0, 0, 0))),
      Est(1, 21, Pose(Car1(1).translation() + Eigen::Vector3d(1.0, 0, 0))),
      Est(1, 22, Pose(Car1(1).translation() + Eigen::Vector3d(0.2, 0, 0)))};
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  EXPECT_EQ(m.mot.id_switches, 0);
  EXPECT_EQ(m.mot.num_false_positives, 2);
  EXPECT_EQ(ObjectWithId(m, 1).track_id, 21);
  EXPECT_EQ(ObjectWithId(m, 1).num_track_frames, 2);
  // MOTP averages the IoU of the matches kept: 3.8 / 4.2, then 0.6.
  EXPECT_NEAR(*m.mot.motp, 0.5 * (3.8 / 4.2 + 3.0 / 5.0), 1e-9);
}

TEST(ObjectMetricsTest, AlignmentOfTheEstimatedWorldFrame) {
  // The estimate lives in a world frame turned and shifted against the ground truth's.
  const Sim3d S_est_gt(1.0, SO3d::Exp(Eigen::Vector3d(0.1, 0.8, -0.1)), Eigen::Vector3d(5, 1, -3));
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 5; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, 1, (S_est_gt * Sim3d::FromSE3(Car1(k))).ToSE3()));
  }
  EXPECT_EQ(ComputeObjectMetrics(gt, est).mot.num_matches, 0);
  const ObjectMetrics m = ComputeObjectMetrics(gt, est, {}, S_est_gt.inverse());
  EXPECT_EQ(m.mot.num_matches, 5);
  EXPECT_NEAR(*ObjectWithId(m, 1).centre_ate_m, 0.0, 1e-9);
  EXPECT_NEAR(*ObjectWithId(m, 1).motion_rot_mean_deg, 0.0, 1e-6);

  // A scaled (monocular) estimate: the scale applies to positions and sizes.
  const Sim3d S_half(0.5, SO3d(), Eigen::Vector3d::Zero());
  std::vector<io::ObjectTrajectoryRow> small = est;
  for (io::ObjectTrajectoryRow& row : small) {
    row.T_w_o = (S_half * Sim3d::FromSE3(Car1(row.frame))).ToSE3();
    row.size = 0.5 * kCarSize;
  }
  const ObjectMetrics scaled = ComputeObjectMetrics(gt, small, {}, S_half.inverse());
  EXPECT_NEAR(*scaled.mot.motp, 1.0, 1e-9);
}

TEST(ObjectMetricsTest, CentreDistanceCriterion) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 4; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, 3, Pose(Car1(k).translation() + Eigen::Vector3d(0, 0, 1.5))));  // IoU ~ 0.03
  }
  EXPECT_EQ(ComputeObjectMetrics(gt, est).mot.num_matches, 0);
  ObjectMetricsOptions options;
  options.criterion = MatchCriterion::kCentreDistance;
  options.max_centre_distance_m = 2.0;
  const ObjectMetrics m = ComputeObjectMetrics(gt, est, options);
  EXPECT_EQ(m.mot.num_matches, 4);
  EXPECT_NEAR(*m.mot.motp, 1.5, 1e-12);
  EXPECT_EQ(m.detection[0].true_positives, 0);  // detection scores always use 3D IoU
  options.max_centre_distance_m = 1.0;
  EXPECT_EQ(ComputeObjectMetrics(gt, est, options).mot.num_matches, 0);
}

TEST(ObjectMetricsTest, SameClassOnly) {
  const std::vector<io::ObjectGtRow> gt = {Gt(0, 1, Car1(0))};
  const std::vector<io::ObjectTrajectoryRow> est = {Est(0, 1, Car1(0), io::ObjectClass::kVan)};
  EXPECT_EQ(ComputeObjectMetrics(gt, est).mot.num_matches, 1);
  ObjectMetricsOptions options;
  options.same_class_only = true;
  const ObjectMetrics m = ComputeObjectMetrics(gt, est, options);
  EXPECT_EQ(m.mot.num_matches, 0);
  EXPECT_EQ(m.detection[0].true_positives, 0);
  EXPECT_NEAR(*m.mot.idf1, 0.0, 1e-12);
}

TEST(ObjectMetricsTest, MediansUseObjectsSeenLongEnough) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 25; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, 1, Pose(Car1(k).translation() + Eigen::Vector3d(0.1, 0, 0))));
  }
  for (int64_t k = 0; k < 5; ++k) {
    gt.push_back(Gt(k, 2, Car2(k)));
    est.push_back(Est(k, 2, Pose(Car2(k).translation() + Eigen::Vector3d(0, 0, 0.5), std::numbers::pi / 2)));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  EXPECT_EQ(m.medians.num_objects, 1);
  EXPECT_NEAR(*m.medians.centre_ate_m, 0.1, 1e-12);
  ObjectMetricsOptions options;
  options.min_frames_for_median = 5;
  const ObjectMetrics all = ComputeObjectMetrics(gt, est, options);
  EXPECT_EQ(all.medians.num_objects, 2);
  EXPECT_NEAR(*all.medians.centre_ate_m, 0.3, 1e-12);
}

// The moving medians leave out objects the ground truth never marks moving (a parked car); one moving frame
// is enough.
TEST(ObjectMetricsTest, MovingMediansLeaveParkedObjectsOut) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  const SE3d parked = Pose({5, 0, 30});
  for (int64_t k = 0; k < 25; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    gt.back().moving = k == 12;
    est.push_back(Est(k, 1, Pose(Car1(k).translation() + Eigen::Vector3d(0.1, 0, 0))));
    gt.push_back(Gt(k, 2, parked));
    gt.back().moving = false;
    est.push_back(Est(k, 2, Pose(parked.translation() + Eigen::Vector3d(0.5, 0, 0))));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  EXPECT_EQ(m.medians.num_objects, 2);
  EXPECT_NEAR(*m.medians.centre_ate_m, 0.3, 1e-12);
  EXPECT_EQ(m.moving_medians.num_objects, 1);
  EXPECT_NEAR(*m.moving_medians.centre_ate_m, 0.1, 1e-12);
  EXPECT_TRUE(ObjectWithId(m, 1).moving);
  EXPECT_FALSE(ObjectWithId(m, 2).moving);
  EXPECT_EQ(m.ToJson()["median_moving"]["num_objects"].get<int64_t>(), 1);
  EXPECT_THAT(m.FormatTable(), HasSubstr("medians over 1 moving objects"));
}

TEST(ObjectMetricsTest, DontCareObjectsAndTheirMatchesAreLeftOut) {
  // Car 1 is tracked in frames 0-19 with a 0.5 m error in frames 0-9 and none after. Car 2 is never
  // tracked. Frames 0-9 of car 1 and all of car 2 are don't care; an estimate near nothing (id 9) is a
  // false positive in every frame.
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  DontCare ignored;
  for (int64_t k = 0; k < 20; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    gt.push_back(Gt(k, 2, Car2(k)));
    const Eigen::Vector3d offset(k < 10 ? 0.5 : 0.0, 0, 0);
    est.push_back(Est(k, 5, SE3d(Car1(k).so3(), Car1(k).translation() + offset)));
    est.push_back(Est(k, 9, Pose({50, 0, 50})));
    if (k < 10) ignored.gt.emplace(k, 1);
    ignored.gt.emplace(k, 2);
  }
  const ObjectMetrics all = ComputeObjectMetrics(gt, est);
  EXPECT_EQ(all.mot.num_gt, 40);
  EXPECT_EQ(all.mot.num_misses, 20);
  EXPECT_EQ(all.mot.num_false_positives, 20);
  EXPECT_EQ(all.mot.num_ignored_gt, 0);

  const ObjectMetrics m = ComputeObjectMetrics(gt, est, {}, std::nullopt, ignored);
  EXPECT_EQ(m.mot.num_ignored_gt, 30);
  EXPECT_EQ(m.mot.num_ignored_est, 10);  // track 5 in frames 0-9
  EXPECT_EQ(m.mot.num_gt, 10);
  EXPECT_EQ(m.mot.num_matches, 10);
  EXPECT_EQ(m.mot.num_misses, 0);
  EXPECT_EQ(m.mot.num_false_positives, 20);  // id 9 stays a false positive
  // IDF1 = 2 IDTP / (2 IDTP + IDFP + IDFN) = 20 / (20 + 20 + 0).
  EXPECT_NEAR(*m.mot.idf1, 0.5, 1e-12);
  EXPECT_EQ(m.detection.front().false_negatives, 0);
  EXPECT_EQ(m.detection.front().false_positives, 20);
  // Car 1's errors are over its counted frames only; car 2 has none and is not listed.
  ASSERT_EQ(m.objects.size(), 1u);
  const ObjectErrors& o = ObjectWithId(m, 1);
  EXPECT_EQ(o.num_frames, 10);
  EXPECT_EQ(o.num_track_frames, 10);
  EXPECT_NEAR(*o.centre_ate_m, 0.0, 1e-12);
  EXPECT_NEAR(*ObjectWithId(all, 1).centre_ate_m, std::sqrt(0.5 * 0.25), 1e-12);
}

TEST(ObjectMetricsTest, SmallEstimatesAreLeftOutUnlessMatched) {
  // Estimate 5 follows car 1; estimate 9 is a false positive far from it. Both are small in frames 0-4.
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  DontCare small;
  for (int64_t k = 0; k < 10; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, 5, Car1(k)));
    est.push_back(Est(k, 9, Pose({50, 0, 50})));
    if (k < 5) {
      small.estimates.emplace(k, 5);
      small.estimates.emplace(k, 9);
    }
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est, {}, std::nullopt, small);
  EXPECT_EQ(m.mot.num_matches, 10);  // matched, a small estimate counts
  EXPECT_EQ(m.mot.num_false_positives, 5);
  EXPECT_EQ(m.mot.num_ignored_est, 5);
  EXPECT_EQ(m.mot.num_ignored_gt, 0);
  EXPECT_EQ(m.detection.front().false_positives, 5);
  // IDF1 = 2 * 10 / (2 * 10 + 5 + 0).
  EXPECT_NEAR(*m.mot.idf1, 20.0 / 25.0, 1e-12);
}

TEST(ObjectMetricsTest, DontCareBelowHeightFollowsKitti) {
  std::vector<io::ObjectPoseRow> gt_boxes;
  for (const auto& [frame, id, height] : {std::tuple{0, 1, 24.9}, std::tuple{0, 2, 25.0}, std::tuple{3, 1, 80.0}}) {
    io::ObjectPoseRow row;
    row.frame = frame;
    row.object_id = id;
    row.box = cv::Rect2d(10, 20, 30, height);
    gt_boxes.push_back(row);
  }
  std::vector<io::KittiLabel> est_boxes;
  for (const auto& [frame, id, height] : {std::tuple{0, 7, 25.0}, std::tuple{0, 8, 25.5}, std::tuple{1, -1, 5.0}}) {
    io::KittiLabel label;
    label.frame = frame;
    label.track_id = id;
    label.type = id < 0 ? "DontCare" : "Car";
    label.y1 = 100;
    label.y2 = 100 + height;
    est_boxes.push_back(label);
  }
  // Ground truth shorter than the limit; estimates at most as tall (KITTI's devkit); DontCare labels unused.
  const DontCare d = DontCareBelowHeight(gt_boxes, est_boxes, 25.0);
  EXPECT_EQ(d.gt, (std::set<std::pair<int64_t, int64_t>>{{0, 1}}));
  EXPECT_EQ(d.estimates, (std::set<std::pair<int64_t, int64_t>>{{0, 7}}));
  const DontCare none = DontCareBelowHeight(gt_boxes, est_boxes, 0.0);
  EXPECT_TRUE(none.gt.empty());
  EXPECT_TRUE(none.estimates.empty());
}

TEST(ObjectMetricsTest, EmptyInputHasAbsentScores) {
  const ObjectMetrics m = ComputeObjectMetrics({}, {});
  EXPECT_EQ(m.mot.num_gt, 0);
  EXPECT_FALSE(m.mot.mota.has_value());
  EXPECT_FALSE(m.mot.idf1.has_value());
  EXPECT_FALSE(m.detection[0].precision.has_value());
  EXPECT_TRUE(m.ToJson().at("mot").at("mota").is_null());
}

TEST(ObjectMetricsTest, DuplicateRowsAreInputErrors) {
  const std::vector<io::ObjectGtRow> gt = {Gt(3, 1, Car1(0)), Gt(3, 1, Car1(1))};
  EXPECT_THROW(ComputeObjectMetrics(gt, {}), InputError);
  const std::vector<io::ObjectTrajectoryRow> est = {Est(0, 4, Car1(0)), Est(0, 4, Car1(1))};
  EXPECT_THROW(ComputeObjectMetrics({}, est), InputError);
}

TEST(ObjectMetricsTest, OptionsValidate) {
  EXPECT_TRUE(ObjectMetricsOptions{}.Validate().ok());
  const auto invalid = [](const std::function<void(ObjectMetricsOptions&)>& edit) {
    ObjectMetricsOptions options;
    edit(options);
    return !options.Validate().ok();
  };
  EXPECT_TRUE(invalid([](ObjectMetricsOptions& o) { o.min_iou = 0.0; }));
  EXPECT_TRUE(invalid([](ObjectMetricsOptions& o) { o.max_centre_distance_m = -1.0; }));
  EXPECT_TRUE(invalid([](ObjectMetricsOptions& o) { o.detection_iou_thresholds = {0.5, 1.5}; }));
  EXPECT_TRUE(invalid([](ObjectMetricsOptions& o) { o.min_frames_for_median = 0; }));
}

TEST(ObjectMetricsTest, JsonAndTable) {
  std::vector<io::ObjectGtRow> gt;
  std::vector<io::ObjectTrajectoryRow> est;
  for (int64_t k = 0; k < 3; ++k) {
    gt.push_back(Gt(k, 1, Car1(k)));
    est.push_back(Est(k, 8, Car1(k)));
  }
  const ObjectMetrics m = ComputeObjectMetrics(gt, est);
  const nlohmann::json j = m.ToJson();
  EXPECT_EQ(j.at("criterion"), "iou3d");
  EXPECT_NEAR(j.at("mot").at("mota").get<double>(), 1.0, 1e-12);
  ASSERT_EQ(j.at("detection").size(), 3u);
  EXPECT_DOUBLE_EQ(j.at("detection")[1].at("iou_threshold").get<double>(), 0.5);
  ASSERT_EQ(j.at("objects").size(), 1u);
  EXPECT_EQ(j.at("objects")[0].at("track_id"), 8);
  EXPECT_EQ(j.at("objects")[0].at("class"), io::ToString(io::ObjectClass::kCar));
  EXPECT_TRUE(j.at("median").at("centre_ate_m").is_null());  // 3 < 20 frames
  const std::string table = m.FormatTable();
  EXPECT_THAT(table, HasSubstr("MOTA 1.000"));
  EXPECT_THAT(table, HasSubstr("IDF1 1.000"));
}

}  // namespace
}  // namespace dynoflow::eval
