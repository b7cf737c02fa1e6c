#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dynoflow/common/error.h"
#include "dynoflow/eval/object_metrics.h"
#include "dynoflow/eval/trajectory_metrics.h"
#include "dynoflow/io/json_io.h"
#include "dynoflow/io/kitti_labels.h"
#include "dynoflow/io/object_io.h"
#include "dynoflow/io/point_cloud.h"
#include "dynoflow/io/trajectory.h"
#include "dynoflow/pipeline/pipeline.h"
#include "dynoflow/synth/generator.h"
#include "tests/support/test_data.h"

namespace dynoflow::pipeline {
namespace {

using geometry::SE3d;
using geometry::SO3d;

// An in-memory dataset on a constant-velocity path, so the baseline must reproduce it exactly.
class ConstantMotionDataset final : public io::Dataset {
 public:
  explicit ConstantMotionDataset(size_t n, bool with_gt = true) {
    info_.dataset_type = "dynoflow";
    info_.num_frames = n;
    info_.has_gt_poses = with_gt;
    with_gt_ = with_gt;
  }
  const io::SequenceInfo& Info() const override { return info_; }
  io::FrameInput Load(size_t i) const override {
    io::FrameInput f;
    f.id = FrameId(static_cast<int64_t>(i));
    f.t_ns = static_cast<TimeNs>(i) * 100'000'000;
    if (with_gt_) f.T_w_c_gt = Pose(i);
    return f;
  }
  static SE3d Pose(size_t i) {
    const SE3d step = SE3d::Exp((geometry::Vector6<double>() << 0.1, 0.0, 1.0, 0.0, 0.02, 0.0).finished());
    SE3d T;
    for (size_t k = 0; k < i; ++k) T = T * step;
    return T;
  }

 private:
  io::SequenceInfo info_;
  bool with_gt_ = true;
};

PipelineOptions Baseline() {
  PipelineOptions o;
  o.frontend = "constant_velocity";
  return o;
}

TEST(PipelineTest, ConstantVelocityBaselineExtrapolatesExactly) {
  ConstantMotionDataset data(10);
  Pipeline p(data.Info(), Baseline());
  for (size_t i = 0; i < data.Size(); ++i) {
    io::FrameInput f = data.Load(i);
    if (i >= 2) f.T_w_c_gt.reset();  // the baseline may only look at frames 0 and 1
    const FrameResult r = p.Process(f);
    ASSERT_TRUE(r.pose_valid);
    EXPECT_LT((r.T_w_c.matrix() - ConstantMotionDataset::Pose(i).matrix()).norm(), 1e-9) << "frame " << i;
  }
  EXPECT_EQ(p.Timings().Get("frontend").count, 10);
}

TEST(PipelineTest, UnknownFrontendIsAnInputError) {
  ConstantMotionDataset data(3);
  PipelineOptions o;
  o.frontend = "magic";
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_THROW(Pipeline(data.Info(), o), InputError);
}

TEST(PipelineTest, BaselineWithoutGroundTruthIsAnInputError) {
  ConstantMotionDataset data(3, /*with_gt=*/false);
  EXPECT_THROW(Pipeline(data.Info(), Baseline()), InputError);
}

TEST(PipelineTest, RunSequenceWritesOutputs) {
  ConstantMotionDataset data(6);
  test::TempDir dir;
  RunOptions run;
  run.out_dir = dir.path() / "out";
  size_t last_progress = 0;
  run.progress = [&](size_t done, size_t total) {
    EXPECT_EQ(total, 6u);
    last_progress = done;
  };
  const RunSummary s = RunSequence(data, Baseline(), run);
  EXPECT_EQ(s.frames, 6u);
  EXPECT_EQ(s.valid_poses, 6u);
  EXPECT_EQ(last_progress, 6u);
  const io::Trajectory tum = io::ReadTrajectory(run.out_dir / "camera_trajectory.tum", io::TrajectoryFormat::kTum);
  ASSERT_EQ(tum.size(), 6u);
  EXPECT_EQ(tum.t_ns[5], 500'000'000);
  EXPECT_LT((tum.poses[5].matrix() - ConstantMotionDataset::Pose(5).matrix()).norm(), 1e-6);
  const io::Trajectory kitti = io::ReadTrajectory(run.out_dir / "camera_trajectory.kitti", io::TrajectoryFormat::kKitti);
  EXPECT_EQ(kitti.size(), 6u);
  const nlohmann::json summary = io::ReadJsonFile(run.out_dir / "summary.json");
  EXPECT_EQ(summary["counts"]["frames"].get<int>(), 6);
  EXPECT_TRUE(summary["timings_ms"].contains("frontend"));
  EXPECT_EQ(LoadPipelineOptions(run.out_dir / "config.yaml").frontend, "constant_velocity");
  const io::Trajectory gt = io::ReadTrajectory(run.out_dir / "gt_camera_trajectory.tum", io::TrajectoryFormat::kTum);
  ASSERT_EQ(gt.size(), 6u);
  EXPECT_LT((gt.poses[3].matrix() - ConstantMotionDataset::Pose(3).matrix()).norm(), 1e-6);
}

// A dataset whose frame `bad` cannot be read.
class FailingDataset final : public io::Dataset {
 public:
  FailingDataset(size_t n, size_t bad) : good_(n), bad_(bad) {}
  const io::SequenceInfo& Info() const override { return good_.Info(); }
  io::FrameInput Load(size_t i) const override {
    if (i == bad_) throw InputError("frames/" + std::to_string(i) + ".png", "cannot decode image");
    return good_.Load(i);
  }

 private:
  ConstantMotionDataset good_;
  size_t bad_;
};

// Bad input ends a run with its error, and the frames before it are written.
TEST(PipelineTest, FrameThatCannotBeReadEndsTheRunAfterWritingTheFramesBeforeIt) {
  test::TempDir dir;
  RunOptions run;
  run.out_dir = dir.path() / "out";
  std::string message;
  size_t frames_written = 0;
  try {
    RunSequence(FailingDataset(8, 5), Baseline(), run);
  } catch (const RunStopped& e) {
    message = e.what();
    frames_written = e.frames_written();
  }
  EXPECT_NE(message.find("frames/5.png: cannot decode image"), std::string::npos) << message;
  EXPECT_EQ(frames_written, 5u);
  const io::Trajectory tum = io::ReadTrajectory(run.out_dir / "camera_trajectory.tum", io::TrajectoryFormat::kTum);
  EXPECT_EQ(tum.size(), 5u);
  const nlohmann::json summary = io::ReadJsonFile(run.out_dir / "summary.json");
  EXPECT_EQ(summary["counts"]["frames"].get<int>(), 5);
  EXPECT_NE(summary["error"].get<std::string>().find("frames/5.png"), std::string::npos);
}

// A synthetic room (RGB-D, people walking through; seed 3) of `frames` frames in dir/seq, run with
// `options` into dir/out.
// A synthetic sequence (seed 3) written to dir/seq and run into dir/out.
std::pair<RunSummary, RunOptions> RunSynthetic(const test::TempDir& dir, const std::string& preset, int frames,
                                               const PipelineOptions& options) {
  synth::SynthOptions synth;
  synth.preset = preset;
  synth.frames = frames;
  synth.seed = 3;
  synth::WriteSequence(synth, dir.path() / "seq");
  const auto dataset = io::OpenDataset("dynoflow", dir.path() / "seq");
  RunOptions run;
  run.out_dir = dir.path() / "out";
  return {RunSequence(*dataset, options, run), run};
}

std::pair<RunSummary, RunOptions> RunIndoor(const test::TempDir& dir, int frames, const PipelineOptions& options) {
  return RunSynthetic(dir, "indoor", frames, options);
}

// The camera trajectory of a run against its ground truth.
Expected<eval::TrajectoryMetrics> CameraMetrics(const std::filesystem::path& out_dir,
                                                eval::Alignment alignment = eval::Alignment::kSE3) {
  const io::Trajectory est = io::ReadTrajectory(out_dir / "camera_trajectory.tum", io::TrajectoryFormat::kTum);
  const io::Trajectory gt = io::ReadTrajectory(out_dir / "gt_camera_trajectory.tum", io::TrajectoryFormat::kTum);
  eval::TrajectoryMetricsOptions options;
  options.alignment = alignment;
  return eval::ComputeTrajectoryMetrics(est, gt, options);
}

// The run's objects against the sequence's ground truth (dir/seq), its world mapped by the camera alignment.
eval::ObjectMetrics RunObjectMetrics(const test::TempDir& dir, const RunOptions& run,
                                     const eval::TrajectoryMetrics& camera,
                                     const eval::ObjectMetricsOptions& options = {}) {
  return eval::ComputeObjectMetrics(io::ReadObjectsGt(dir.path() / "seq" / "objects_gt.csv"),
                                    io::ReadObjectTrajectories(run.out_dir / "object_trajectories.csv"), options,
                                    camera.S_gt_est);
}

// Where the movers dominate the view (a bus crossing 10 m ahead fills up to ~60 % of the image while the
// camera waits at a junction), the plain odometry loses its track and the masked one keeps it.
TEST(PipelineTest, MaskedOdometryKeepsItsTrackWhereMoversDominateTheView) {
  test::TempDir dir;
  PipelineOptions options;
  options.masks = "dataset";
  const auto [masked, masked_run] = RunSynthetic(dir, "junction", 70, options);
  EXPECT_EQ(masked.valid_poses, 70u);
  const Expected<eval::TrajectoryMetrics> camera = CameraMetrics(masked_run.out_dir);
  ASSERT_TRUE(camera.ok());
  EXPECT_LT(camera->ate_rmse_m, 0.08);  // 0.053 m

  options.masks = "none";
  RunOptions plain;
  plain.out_dir = dir.path() / "out_none";
  const RunSummary unmasked = RunSequence(*io::OpenDataset("dynoflow", dir.path() / "seq"), options, plain);
  EXPECT_LE(unmasked.valid_poses, 60u);  // 47: lost while the bus passes
}

// The visual odometry on a synthetic RGB-D room with people walking through it: the static map keeps no point
// on the movers, and the (experimental) object stage writes trajectories for them.
TEST(PipelineTest, VoRunWritesAStaticMapWithoutMoversAndObjectTrajectories) {
  test::TempDir dir;
  PipelineOptions options;
  options.objects = true;
  const auto [s, run] = RunIndoor(dir, 40, options);
  EXPECT_EQ(s.valid_poses, 40u);
  EXPECT_GE(s.objects, 2u);

  // Map points in the ground-truth world: the camera trajectory's SE3 alignment maps the estimate's world.
  const Expected<eval::TrajectoryMetrics> camera = CameraMetrics(run.out_dir);
  ASSERT_TRUE(camera.ok());
  EXPECT_LT(camera->ate_rmse_m, 0.01);
  const std::vector<Eigen::Vector3d> map = io::ReadPly(run.out_dir / "static_map.ply");
  ASSERT_GT(map.size(), 100u);
  // No map point at least 5 cm inside a moving object's box at any frame (the margin keeps floor points
  // under a person's feet and wall points the box touches out of the count).
  const std::vector<io::ObjectGtRow> objects = io::ReadObjectsGt(dir.path() / "seq" / "objects_gt.csv");
  int inside = 0;
  for (const Eigen::Vector3d& p_est : map) {
    const Eigen::Vector3d p_w = camera->S_gt_est * p_est;
    for (const io::ObjectGtRow& o : objects) {
      if (!o.moving) continue;
      const Eigen::Vector3d p_o = o.T_w_o.inverse() * p_w;
      if ((p_o.cwiseAbs() - 0.5 * o.size).maxCoeff() < -0.05) {
        ++inside;
        break;
      }
    }
  }
  EXPECT_EQ(inside, 0) << "of " << map.size() << " map points";

  const std::vector<io::ObjectTrajectoryRow> rows = io::ReadObjectTrajectories(run.out_dir / "object_trajectories.csv");
  EXPECT_GT(rows.size(), 20u);
  // The people's motion per frame (measured 0.008 m and 0.39 deg per frame; before the instance pixels were
  // followed and implausible turns gated, 0.013 m and 0.81 deg).
  const eval::ObjectMetrics m = eval::ComputeObjectMetrics(
      objects, rows, {}, camera->S_gt_est);
  ASSERT_TRUE(m.medians.motion_trans_rmse_m && m.medians.motion_rot_mean_deg);
  EXPECT_LT(*m.medians.motion_trans_rmse_m, 0.02);
  EXPECT_LT(*m.medians.motion_rot_mean_deg, 0.6);
  // Boxes and identities (3D IoU >= 0.25): the people are smaller than the class prior and seen whole, or
  // cut by the image, where the prior completes them.
  ASSERT_TRUE(m.medians.centre_ate_m && m.mot.idf1);
  EXPECT_LT(*m.medians.centre_ate_m, 0.15);
  EXPECT_GE(*m.mot.idf1, 0.9);
  EXPECT_EQ(m.mot.id_switches, 0);
  // Only measured frames are reported, from each object's first one (with the box it was confirmed with):
  // the dataset's mask ids are the ground-truth ids, so every row is a (frame, id) the ground truth has,
  // and each object starts where the ground truth first shows it.
  std::set<std::pair<int64_t, int64_t>> shown;
  std::map<int64_t, int64_t> first_gt, first_row;
  for (const io::ObjectGtRow& o : objects) {
    shown.insert({o.frame, o.object_id});
    first_gt.try_emplace(o.object_id, o.frame);
    first_gt[o.object_id] = std::min(first_gt[o.object_id], o.frame);
  }
  for (const io::ObjectTrajectoryRow& r : rows) {
    EXPECT_TRUE(shown.count({r.frame, r.object_id})) << "frame " << r.frame << " object " << r.object_id;
    first_row.try_emplace(r.object_id, r.frame);
    first_row[r.object_id] = std::min(first_row[r.object_id], r.frame);
  }
  for (const auto& [id, frame] : first_row) EXPECT_EQ(frame, first_gt[id]) << "object " << id;
  testing::Test::RecordProperty("object_motion_m", std::to_string(*m.medians.motion_trans_rmse_m));
  testing::Test::RecordProperty("object_motion_deg", std::to_string(*m.medians.motion_rot_mean_deg));
  EXPECT_FALSE(io::ParseKittiLabels(run.out_dir / "objects.txt").empty());
  const nlohmann::json summary = io::ReadJsonFile(run.out_dir / "summary.json");
  EXPECT_EQ(summary["counts"]["static_map_points"].get<size_t>(), map.size());
}

// Monocular input: objects from their boxes, class size priors and the ground plane, in the odometry's
// units (the ground gives the metres per unit). On 30 frames of synthetic driving (parked cars 15-90 m
// ahead, one car driving ahead): centre ATE 1.20 m, 0.33 deg per frame; the stereo estimator 0.9-1.0 m.
TEST(PipelineTest, MonocularRunPlacesObjectsFromTheirBoxes) {
  test::TempDir dir;
  PipelineOptions options;
  options.objects = true;
  options.odometry.mode = odometry::OdometryMode::kMono;
  const auto [s, run] = RunSynthetic(dir, "driving", 30, options);
  EXPECT_GE(s.objects, 5u);
  EXPECT_TRUE(s.warnings.empty() || s.warnings[0].find("object") == std::string::npos);
  const Expected<eval::TrajectoryMetrics> camera = CameraMetrics(run.out_dir, eval::Alignment::kSim3);
  ASSERT_TRUE(camera.ok());
  eval::ObjectMetricsOptions o;
  o.min_frames_for_median = 10;
  const eval::ObjectMetrics m = RunObjectMetrics(dir, run, *camera, o);
  ASSERT_GE(m.medians.num_objects, 5);
  EXPECT_LT(*m.medians.centre_ate_m, 1.5);
  EXPECT_LT(*m.medians.motion_rot_mean_deg, 0.5);
  // The yaw search's wrap-around is not a half turn.
  for (const eval::ObjectErrors& e : m.objects) {
    if (e.motion_rot_mean_deg) {
      EXPECT_LT(*e.motion_rot_mean_deg, 10.0) << "object " << e.gt_id;
    }
  }
  EXPECT_FALSE(io::ParseKittiLabels(run.out_dir / "objects.txt").empty());
}

// The joint camera-object window bundle adjustment in `run` (backend.enabled, opt-in) on the same room: the
// camera stays as good as the front end's and the people's motion as measured (on this sequence: camera ATE
// 0.6 mm, 0.16 deg; object motion 0.008 m, 0.48 deg per frame, against 0.5 mm, 0.21 deg and 0.008 m,
// 0.40 deg without it).
TEST(PipelineTest, BackendRefinesCamerasAndObjectsTogether) {
  test::TempDir dir;
  PipelineOptions options;
  options.objects = true;
  options.backend.enabled = true;
  const auto [s, run] = RunIndoor(dir, 40, options);
  EXPECT_EQ(s.valid_poses, 40u);
  const Expected<eval::TrajectoryMetrics> camera = CameraMetrics(run.out_dir);
  ASSERT_TRUE(camera.ok());
  EXPECT_LT(camera->ate_rmse_m, 0.002);
  const eval::ObjectMetrics m = RunObjectMetrics(dir, run, *camera);
  ASSERT_TRUE(m.medians.motion_trans_rmse_m && m.medians.motion_rot_mean_deg);
  EXPECT_LT(*m.medians.motion_trans_rmse_m, 0.02);
  EXPECT_LT(*m.medians.motion_rot_mean_deg, 0.8);
  const nlohmann::json summary = io::ReadJsonFile(run.out_dir / "summary.json");
  EXPECT_GT(summary["timings_ms"]["object_backend"]["count"].get<int>(), 30);
}

// global_ba.enabled: the keyframes are refined together when the run ends and the outputs follow.
TEST(PipelineTest, GlobalBundleAdjustmentRefinesTheWrittenTrajectory) {
  test::TempDir dir;
  PipelineOptions options;
  options.objects = true;
  options.global_ba.enabled = true;
  const auto [s, run] = RunIndoor(dir, 25, options);
  EXPECT_EQ(s.valid_poses, 25u);
  const nlohmann::json summary = io::ReadJsonFile(run.out_dir / "summary.json");
  EXPECT_TRUE(summary["global_ba"]["solved"].get<bool>());
  EXPECT_GE(summary["global_ba"]["keyframes"].get<int>(), 2);
  EXPECT_GT(summary["global_ba"]["inliers"].get<int>(), 0.9 * summary["global_ba"]["observations"].get<int>());
  const Expected<eval::TrajectoryMetrics> camera = CameraMetrics(run.out_dir);
  ASSERT_TRUE(camera.ok());
  EXPECT_LT(camera->ate_rmse_m, 0.005);
  EXPECT_FALSE(io::ReadObjectTrajectories(run.out_dir / "object_trajectories.csv").empty());
}

TEST(PipelineTest, OptionsFileOverridesTheKeysGivenAndReadsBackWhatWasWritten) {
  test::TempDir dir;
  const auto file = dir.path() / "dynoflow.yaml";
  test::WriteFile(file, "pipeline:\n  frontend: constant_velocity\nodometry:\n  window_size: 4\n");
  const PipelineOptions o = LoadPipelineOptions(file);
  EXPECT_EQ(o.frontend, "constant_velocity");
  EXPECT_EQ(o.odometry.window_size, 4);
  EXPECT_EQ(o.odometry.tracker.cell_size, PipelineOptions().odometry.tracker.cell_size);
  const auto written = dir.path() / "written.yaml";
  SavePipelineOptions(written, o);
  const PipelineOptions back = LoadPipelineOptions(written);
  EXPECT_EQ(back.frontend, "constant_velocity");
  EXPECT_EQ(back.odometry.window_size, 4);
}

TEST(PipelineTest, OverridesApplyOnTopOfTheFileOrTheDefaults) {
  test::TempDir dir;
  const auto file = dir.path() / "dynoflow.yaml";
  test::WriteFile(file, "odometry:\n  window_size: 4\n  tracker:\n    cell_size: 50\n");
  const PipelineOptions o = LoadPipelineOptions(file, {"odometry.tracker.mode=klt", "odometry.window_size=6"});
  EXPECT_EQ(o.odometry.tracker.mode, flow::TemporalMode::kKlt);
  EXPECT_EQ(o.odometry.window_size, 6);
  EXPECT_EQ(o.odometry.tracker.cell_size, 50);
  const PipelineOptions d = LoadPipelineOptions("", {"pipeline.frontend=constant_velocity"});
  EXPECT_EQ(d.frontend, "constant_velocity");
  EXPECT_EQ(d.odometry.window_size, PipelineOptions().odometry.window_size);
  EXPECT_THROW(LoadPipelineOptions("", {"odometry.tracker.cel_size=3"}), InputError);
  EXPECT_THROW(LoadPipelineOptions("", {"odometry.window_size"}), InputError);
  EXPECT_THROW(LoadPipelineOptions("", {"odometry.window_size=many"}), InputError);
}

TEST(PipelineTest, OptionsFileErrorsNameTheFileAndKey) {
  test::TempDir dir;
  const auto file = dir.path() / "dynoflow.yaml";
  const auto message = [&](const std::string& content) {
    test::WriteFile(file, content);
    try {
      LoadPipelineOptions(file);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("mapping:\n  voxel: 1\n").find("mapping"), std::string::npos);
  EXPECT_NE(message("pipeline:\n  frontend: magic\n").find("magic"), std::string::npos);
  EXPECT_NE(message("odometry:\n  window_size: 1\n").find("window_size"), std::string::npos);
  EXPECT_NE(message("odometry: [1, 2]\n").find("odometry"), std::string::npos);
  EXPECT_NE(message("pipeline:\n  frontend: magic\n").find(file.string()), std::string::npos);
  EXPECT_NE(message("backend:\n  enabled: true\n").find("pipeline.objects"), std::string::npos);
  EXPECT_NE(message("backend:\n  window_frames: 1\n").find("window_frames"), std::string::npos);
}

}  // namespace
}  // namespace dynoflow::pipeline
