#include "dynoflow/pipeline/dynamic_masks.h"

#include <functional>
#include <map>
#include <set>
#include <tuple>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dynoflow/common/error.h"
#include "dynoflow/eval/trajectory_metrics.h"
#include "dynoflow/io/json_io.h"
#include "dynoflow/io/trajectory.h"
#include "dynoflow/pipeline/pipeline.h"
#include "dynoflow/synth/generator.h"
#include "tests/support/test_data.h"

namespace dynoflow::pipeline {
namespace {

// Pixels of `mask` (CV_32S) equal to `id` (id 0: any non-zero).
cv::Mat Pixels(const cv::Mat& mask, int id) { return id == 0 ? mask != 0 : mask == id; }

struct MaskScores {
  double precision = 0.0;  // share of the estimated pixels on a moving object
  double recall = 0.0;     // share of the moving objects' pixels estimated
};

// Estimated instance pixels against the ground-truth moving objects' pixels of one frame.
MaskScores Score(const cv::Mat& estimated, const io::FrameInput& frame) {
  cv::Mat moving = cv::Mat::zeros(frame.instance_mask.size(), CV_8U);
  for (const io::ObjectGt& o : frame.objects_gt) {
    if (o.moving) moving |= Pixels(frame.instance_mask, static_cast<int>(o.id.value()));
  }
  const cv::Mat est = estimated.empty() ? cv::Mat::zeros(moving.size(), CV_8U) : Pixels(estimated, 0);
  const double both = cv::countNonZero(est & moving);
  return {both / std::max(1, cv::countNonZero(est)), both / std::max(1, cv::countNonZero(moving))};
}

// The estimated id covering most of `pixels` (0 when none covers half of them).
int MajorityId(const cv::Mat& pixels, const cv::Mat& estimated) {
  std::map<int, int> votes;
  for (int y = 0; y < pixels.rows; ++y) {
    for (int x = 0; x < pixels.cols; ++x) {
      if (pixels.at<uint8_t>(y, x) && estimated.at<int>(y, x) > 0) ++votes[estimated.at<int>(y, x)];
    }
  }
  const int total = cv::countNonZero(pixels);
  for (const auto& [id, n] : votes) {
    if (n > total / 2) return id;
  }
  return 0;
}

struct ClassAgnosticQuality {
  double precision = 0.0, recall = 0.0;  // means over the scored frames
  std::map<int64_t, std::set<int64_t>> ids_per_object;  // moving ground-truth id -> estimated ids on it
  int64_t track_ids = 0;                                // identities handed out (false alarms included)
};

// The class-agnostic source over a synthetic sequence with ground-truth poses and flow (depth as the camera
// mode gives it: the RGB-D image, or SGBM on the stereo pair), scored from frame 3 on (two frames for the
// first regions, one more to confirm their tracks).
ClassAgnosticQuality RunClassAgnostic(const std::string& preset, int first, int frames, uint64_t seed,
                                      odometry::OdometryMode mode) {
  synth::SynthOptions options;
  options.preset = preset;
  options.frames = first + frames;
  options.seed = seed;
  synth::SceneGenerator generator(options);
  // The flow is exact here: a quarter pixel covers the half-resolution lookup.
  ClassAgnosticOptions exact;
  exact.flow_sigma_px = 0.25;
  const auto source = CreateMaskSource("ignore", {}, exact, {}, generator.Info(), mode);
  EXPECT_NE(source, nullptr);
  ClassAgnosticQuality q;
  if (!source) return q;
  TimingStats timings;
  cv::Mat prev_flow;
  int scored = 0;
  for (int i = 0; i < frames; ++i) {
    const int k = first + i;
    const io::FrameInput frame = generator.Render(k);
    const cv::Mat tracker_mask = source->TrackerMask(frame, timings);
    if (i < 2) {
      EXPECT_TRUE(tracker_mask.empty()) << "frame " << k;
    }
    const InstanceMasks instances = source->Instances(frame, {*frame.T_w_c_gt, true, prev_flow, frame.flow_bw}, timings);
    prev_flow = frame.flow_fw;
    if (i < 3) continue;
    const MaskScores s = Score(instances.mask, frame);
    q.precision += s.precision;
    q.recall += s.recall;
    ++scored;
    if (instances.mask.empty()) continue;
    for (const io::ObjectGt& o : frame.objects_gt) {
      if (!o.moving) continue;
      const int id = MajorityId(Pixels(frame.instance_mask, static_cast<int>(o.id.value())), instances.mask);
      if (id > 0) q.ids_per_object[o.id.value()].insert(id);
    }
  }
  q.precision /= std::max(1, scored);
  q.recall /= std::max(1, scored);
  q.track_ids = source->Stats()["track_ids"].get<int64_t>();
  testing::Test::RecordProperty("precision", std::to_string(q.precision));
  testing::Test::RecordProperty("recall", std::to_string(q.recall));
  testing::Test::RecordProperty("objects_found", std::to_string(q.ids_per_object.size()));
  testing::Test::RecordProperty("track_ids", std::to_string(q.track_ids));
  return q;
}

// Exact flow and depth of the synthetic RGB-D room: the people walking through it are found without any
// mask or detector, keep one identity each, and little of the static room is taken for them.
TEST(DynamicMasksTest, ClassAgnosticFindsAndTracksTheMoversOfAnRgbdRoom) {
  const ClassAgnosticQuality q = RunClassAgnostic("indoor", 0, 30, 3, odometry::OdometryMode::kRgbd);
  EXPECT_GT(q.precision, 0.9);
  EXPECT_GT(q.recall, 0.9);
  EXPECT_GE(q.ids_per_object.size(), 3u);
  for (const auto& [gt_id, ids] : q.ids_per_object) EXPECT_EQ(ids.size(), 1u) << "ground-truth object " << gt_id;
}

// Exact flow, SGBM depth of the synthetic street, frames 55-84 where 3 to 5 cars move (a third of the image
// at frame 70): the moving cars are found and followed. Measured: precision 0.91, recall 0.68, 4 of the 5
// moving cars found (the missed one drives away ~10 m ahead, slowly relative to the camera), 3 of them with
// one identity and one with 2; 27 identities in all (regions on SGBM errors at depth edges make short-lived
// false tracks).
TEST(DynamicMasksTest, ClassAgnosticFindsTheMovingCarsOfAStereoStreet) {
  const ClassAgnosticQuality q = RunClassAgnostic("driving", 55, 30, 1, odometry::OdometryMode::kStereo);
  EXPECT_GT(q.precision, 0.85);
  EXPECT_GT(q.recall, 0.6);
  EXPECT_GE(q.ids_per_object.size(), 4u);
  int single = 0;
  for (const auto& entry : q.ids_per_object) single += entry.second.size() == 1 ? 1 : 0;
  EXPECT_GE(single, 3);
}

// Frames 55-84 of the 85-frame driving sequence of seed 1 (parked and moving cars) through the dataset's
// masks with the static-instance filter, with exact flow and poses so that the residual test is measured
// alone. `visit(frame, tracker_mask)` sees each frame's tracker mask; `edit_flow(k, prev_mask, mask,
// flow_fw, flow_bw)`, when given, may change the flow handed to the source with frame k (the masks: the
// instances of frames k-1 and k).
using FlowEdit = std::function<void(int, const cv::Mat&, const cv::Mat&, cv::Mat&, cv::Mat&)>;
void RunParkedCars(const StaticInstanceOptions& statics,
                   const std::function<void(const io::FrameInput&, const cv::Mat&)>& visit,
                   const FlowEdit& edit_flow = {}) {
  synth::SynthOptions options;
  options.preset = "driving";
  options.frames = 85;
  options.seed = 1;
  const synth::SceneGenerator generator(options);
  ClassAgnosticOptions exact;
  exact.flow_sigma_px = 0.25;
  const auto source =
      CreateMaskSource("dataset", {}, exact, statics, generator.Info(), odometry::OdometryMode::kStereo);
  TimingStats timings;
  cv::Mat prev_flow, prev_mask;
  for (int k = 55; k < options.frames; ++k) {
    const io::FrameInput frame = generator.Render(k);
    visit(frame, source->TrackerMask(frame, timings));
    cv::Mat flow_fw = prev_flow, flow_bw = frame.flow_bw;
    if (edit_flow && !flow_fw.empty()) {
      flow_fw = flow_fw.clone();
      flow_bw = flow_bw.clone();
      edit_flow(k, prev_mask, frame.instance_mask, flow_fw, flow_bw);
    }
    source->Instances(frame, {*frame.T_w_c_gt, true, flow_fw, flow_bw}, timings);
    prev_flow = frame.flow_fw;
    prev_mask = frame.instance_mask;
  }
}

StaticInstanceOptions StaticFilterOn() {
  StaticInstanceOptions statics;
  statics.enabled = true;
  return statics;
}

// The dataset's masks on the synthetic street with exact flow and poses (SGBM depth), frames 55-84: the
// parked cars are given back to the camera tracker, the moving ones never are. Measured over instance-frames
// of >= 400 px: 50 parked given back, 20 parked still masked (newly seen or not yet trusted), 0 moving.
TEST(DynamicMasksTest, ParkedCarsOfTheDatasetMasksGoBackToTheCameraTracker) {
  int given_back_parked = 0, given_back_moving = 0, masked_parked = 0;
  RunParkedCars(StaticFilterOn(), [&](const io::FrameInput& frame, const cv::Mat& tracker_mask) {
    for (const io::ObjectGt& o : frame.objects_gt) {
      const int id = static_cast<int>(o.id.value());
      if (cv::countNonZero(Pixels(frame.instance_mask, id)) < 400) continue;
      const bool given_back = cv::countNonZero(Pixels(tracker_mask, id)) == 0;
      if (o.moving) {
        given_back_moving += given_back ? 1 : 0;
      } else {
        (given_back ? given_back_parked : masked_parked) += 1;
      }
    }
  });
  RecordProperty("parked_given_back", std::to_string(given_back_parked));
  RecordProperty("parked_masked", std::to_string(masked_parked));
  RecordProperty("moving_given_back", std::to_string(given_back_moving));
  EXPECT_EQ(given_back_moving, 0);
  // Each parked car needs static_frames (3) frames to be trusted, and one seen for the first time starts masked.
  EXPECT_GT(given_back_parked, 2 * masked_parked) << "parked: " << given_back_parked << " given back, " << masked_parked << " masked";
}

// A parked car given back to the camera tracker stays given back through one frame whose flow says it
// moves (noise), and is masked again after static_instances.moving_frames (2) such frames in a row.
TEST(DynamicMasksTest, GivenBackInstanceIsMaskedAgainOnlyAfterTwoMovingFrames) {
  const StaticInstanceOptions statics = StaticFilterOn();
  ASSERT_EQ(statics.moving_frames, 2);
  // The flow into each frame in `moving` is set to 4 px rightwards on the instance `id`, and back (as if it
  // drove off; both ways, so that the forward-backward check keeps the pixels). Returns, per parked
  // instance and frame, whether it is given back (in view, none of its pixels masked).
  const auto run = [&](int id, const std::set<int>& moving) {
    std::map<int, std::map<int, bool>> given_back;
    RunParkedCars(
        statics,
        [&](const io::FrameInput& frame, const cv::Mat& tracker_mask) {
          for (const io::ObjectGt& o : frame.objects_gt) {
            const int object = static_cast<int>(o.id.value());
            if (o.moving || cv::countNonZero(Pixels(frame.instance_mask, object)) == 0) continue;
            given_back[object][static_cast<int>(frame.id.value())] = cv::countNonZero(Pixels(tracker_mask, object)) == 0;
          }
        },
        [&](int k, const cv::Mat& prev_mask, const cv::Mat& mask, cv::Mat& flow_fw, cv::Mat& flow_bw) {
          if (!moving.contains(k)) return;
          flow_fw.setTo(cv::Scalar(4.0f, 0.0f), Pixels(prev_mask, id));
          flow_bw.setTo(cv::Scalar(-4.0f, 0.0f), Pixels(mask, id));
        });
    return given_back;
  };
  // The parked car given back in the most frames, and the first frame from which it stays given back.
  const std::map<int, std::map<int, bool>> exact_run = run(0, {});
  int id = 0, best = 0;
  for (const auto& [candidate, frames] : exact_run) {
    int count = 0;
    for (const auto& [k, back] : frames) count += back ? 1 : 0;
    if (count > best) std::tie(id, best) = std::tie(candidate, count);
  }
  ASSERT_GE(best, 10) << "no parked car is given back for long";
  int f = -1;
  for (const auto& [k, back] : exact_run.at(id)) {
    if (back && f < 0) f = k;
    if (!back) f = -1;
  }
  ASSERT_GE(f, 0);
  ASSERT_TRUE(exact_run.at(id).contains(f + 3));
  // One moving frame: its decision comes with the flow into f + 1 and acts from f + 2 on.
  const std::map<int, bool> once = run(id, {f + 1}).at(id);
  EXPECT_TRUE(once.at(f + 2));
  EXPECT_TRUE(once.at(f + 3));
  // Two in a row: masked again from the frame after the second.
  const std::map<int, bool> twice = run(id, {f + 1, f + 2}).at(id);
  EXPECT_TRUE(twice.at(f + 2));
  EXPECT_FALSE(twice.at(f + 3));
}

// The ground-truth oracle as the detector: each detection's pixels by depth, one ByteTrack identity per
// object, only confirmed tracks as instances.
TEST(DynamicMasksTest, DetectorSourceMasksEachDetectionWithItsTrackIdentity) {
  synth::SynthOptions options;
  options.preset = "indoor";
  options.frames = 8;
  options.seed = 3;
  synth::SceneGenerator generator(options);
  perception::DetectorOptions detector;
  detector.backend = "gt";
  const auto source = CreateMaskSource("detector", detector, {}, {}, generator.Info(), odometry::OdometryMode::kRgbd);
  TimingStats timings;
  std::map<int64_t, std::set<int64_t>> ids_per_object;
  for (int k = 0; k < options.frames; ++k) {
    const io::FrameInput frame = generator.Render(k);
    const cv::Mat tracker_mask = source->TrackerMask(frame, timings);
    ASSERT_EQ(tracker_mask.type(), CV_32S);
    const InstanceMasks instances = source->Instances(frame, {}, timings);
    ASSERT_FALSE(instances.mask.empty());
    for (const io::ObjectGt& o : frame.objects_gt) {
      if (o.box2d.area() < 2000) continue;
      const int best = MajorityId(Pixels(frame.instance_mask, static_cast<int>(o.id.value())), instances.mask);
      EXPECT_GT(best, 0) << "object " << o.id.value() << " frame " << k;
      if (best > 0) ids_per_object[o.id.value()].insert(best);
      EXPECT_TRUE(instances.classes.count(best)) << "object " << o.id.value();
    }
  }
  EXPECT_FALSE(ids_per_object.empty());
  for (const auto& [gt_id, ids] : ids_per_object) EXPECT_EQ(ids.size(), 1u) << "ground-truth object " << gt_id;
}

// The dataset's and a detector's instances are known before the camera tracker runs (with or without the
// static filter): the hint is the mask Instances then returns. Class-agnostic regions are not.
TEST(DynamicMasksTest, InstanceHintIsTheFramesInstancesWhereTheyAreKnownBeforeTracking) {
  synth::SynthOptions options;
  options.preset = "indoor";
  options.frames = 5;
  options.seed = 3;
  const synth::SceneGenerator generator(options);
  perception::DetectorOptions detector;
  detector.backend = "gt";
  for (const auto& [name, statics] : {std::pair{"dataset", StaticInstanceOptions{}}, {"dataset", StaticFilterOn()},
                                      {"detector", StaticInstanceOptions{}}, {"ignore", StaticInstanceOptions{}}}) {
    const auto source = CreateMaskSource(name, detector, {}, statics, generator.Info(), odometry::OdometryMode::kRgbd);
    TimingStats timings;
    for (int k = 0; k < options.frames; ++k) {
      const io::FrameInput frame = generator.Render(k);
      source->TrackerMask(frame, timings);
      const cv::Mat hint = source->InstanceHint();
      const InstanceMasks instances = source->Instances(frame, {*frame.T_w_c_gt, true, {}, {}}, timings);
      if (std::string(name) == "ignore") {
        EXPECT_TRUE(hint.empty());
        continue;
      }
      ASSERT_EQ(hint.size(), instances.mask.size()) << name << " frame " << k;
      EXPECT_EQ(cv::countNonZero(hint != instances.mask), 0) << name << " frame " << k;
    }
  }
}

TEST(DynamicMasksTest, NoneGivesNoSourceAndUnknownNamesAreInputErrors) {
  synth::SynthOptions options;
  options.preset = "indoor";
  options.frames = 2;
  synth::SceneGenerator generator(options);
  EXPECT_EQ(CreateMaskSource("none", {}, {}, {}, generator.Info(), odometry::OdometryMode::kRgbd), nullptr);
  EXPECT_THROW(CreateMaskSource("magic", {}, {}, {}, generator.Info(), odometry::OdometryMode::kRgbd), InputError);
  ClassAgnosticOptions bad;
  bad.scale = 0.0;
  EXPECT_THROW(CreateMaskSource("ignore", {}, bad, {}, generator.Info(), odometry::OdometryMode::kRgbd), InputError);
  PipelineOptions o;
  o.masks = "ignore";
  o.odometry.tracker.mode = flow::TemporalMode::kKlt;
  EXPECT_FALSE(o.Validate().ok());
  o.odometry.tracker.mode = flow::TemporalMode::kFlowWarpRefine;
  o.detector = "magic";
  EXPECT_FALSE(o.Validate().ok());
}

// The whole pipeline in the class-agnostic mode on a room where people cover much of the view: the camera
// stays within twice the error of the mask-given mode (issue 4's target), far better than the plain VO.
TEST(DynamicMasksTest, ClassAgnosticRunTracksTheCameraNearlyAsWellAsTheMaskGivenRun) {
  test::TempDir dir;
  synth::SynthOptions synth;
  synth.preset = "indoor";
  synth.frames = 60;
  synth.seed = 3;
  synth::WriteSequence(synth, dir.path() / "seq");
  const auto dataset = io::OpenDataset("dynoflow", dir.path() / "seq");
  const auto ate = [&](const std::string& masks) {
    PipelineOptions options;
    options.masks = masks;
    RunOptions run;
    run.out_dir = dir.path() / masks;
    const RunSummary s = RunSequence(*dataset, options, run);
    EXPECT_EQ(s.valid_poses, s.frames) << masks;
    const io::Trajectory est = io::ReadTrajectory(run.out_dir / "camera_trajectory.tum", io::TrajectoryFormat::kTum);
    const io::Trajectory gt = io::ReadTrajectory(run.out_dir / "gt_camera_trajectory.tum", io::TrajectoryFormat::kTum);
    const Expected<eval::TrajectoryMetrics> m = eval::ComputeTrajectoryMetrics(est, gt);
    EXPECT_TRUE(m.ok());
    return m.ok() ? m->ate_rmse_m : 1e9;
  };
  const double with_masks = ate("dataset");
  const double agnostic = ate("ignore");
  const double plain = ate("none");
  RecordProperty("ate_dataset_m", std::to_string(with_masks));
  RecordProperty("ate_ignore_m", std::to_string(agnostic));
  RecordProperty("ate_none_m", std::to_string(plain));
  EXPECT_LT(agnostic, 2.0 * with_masks) << "dataset " << with_masks << ", none " << plain;
  EXPECT_LT(agnostic, 0.1 * plain) << "dataset " << with_masks << ", none " << plain;
  const nlohmann::json summary = io::ReadJsonFile(dir.path() / "ignore" / "summary.json");
  EXPECT_GT(summary["dynamic_masks"]["track_ids"].get<int>(), 0);
}

}  // namespace
}  // namespace dynoflow::pipeline
