#include "dynoflow/odometry/visual_odometry.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "dynoflow/odometry/odometry_test_driver.h"
#include "dynoflow/synth/generator.h"

namespace dynoflow::odometry {
namespace {

using geometry::SE3d;

synth::SceneGenerator MakeGenerator(const std::string& preset, int frames) {
  synth::SynthOptions options;
  options.preset = preset;
  options.frames = frames;
  options.seed = 11;
  return synth::SceneGenerator(options);
}

test::DriverRun RunSynthetic(const synth::SceneGenerator& generator, const OdometryOptions& options,
                    const test::DriverOptions& driver = {}) {
  VisualOdometry odometry(generator.Info(), options);
  return test::RunAndEvaluate(
      odometry, generator.Info(), [&](size_t i) { return generator.Render(static_cast<int>(i)); },
      static_cast<size_t>(generator.NumFrames()), driver);
}

// The full stereo pipeline (DIS flow, flow-warp + patch tracking, stereo matching, PnP, motion-only BA,
// window BA) on a static street with exact ground truth.
TEST(VisualOdometryTest, StereoOnSyntheticDrivingStatic) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 40);
  const test::DriverRun run = RunSynthetic(generator, OdometryOptions());
  EXPECT_EQ(run.valid_frames, run.frames);
  ASSERT_GT(run.path_length_m, 10.0);
  EXPECT_LT(run.metrics.ate_rmse_m, 0.003 * run.path_length_m) << run.TimingSummary();
  EXPECT_LT(*run.metrics.rpe_trans_rmse_m, 0.02);
  // The synthetic rig is exact: the online stereo calibration must find no disparity offset once the
  // windows have measured it. Measured: a transient to -0.73 px by frame 9 (the first windows carry little
  // information on it), |offset| <= 0.097 px from frame 20 and 0.032 px at frame 39.
  ASSERT_EQ(run.stereo_cx_offsets_px.size(), static_cast<size_t>(run.frames));
  double max_offset = 0.0;
  for (size_t k = 20; k < run.stereo_cx_offsets_px.size(); ++k) {
    max_offset = std::max(max_offset, std::abs(run.stereo_cx_offsets_px[k]));
  }
  EXPECT_LT(max_offset, 0.15);
  EXPECT_LT(std::abs(run.stereo_cx_offsets_px.back()), 0.05);
}

// People walking through an RGB-D room (the indoor preset's movers): tracks on them pull the static-scene
// odometry along; leaving the instance-mask pixels out keeps it on the static room (measured through
// `dynoflow run` on the same 60 frames: ATE 0.0009 m with masks, 0.055 m without, path 0.81 m).
TEST(VisualOdometryTest, DynamicMaskKeepsMoversOutOfThePose) {
  const synth::SceneGenerator generator = MakeGenerator("indoor", 60);
  test::DriverOptions masked;
  masked.use_instance_masks = true;
  const test::DriverRun with_masks = RunSynthetic(generator, OdometryOptions(), masked);
  const test::DriverRun without = RunSynthetic(generator, OdometryOptions());
  EXPECT_EQ(with_masks.valid_frames, with_masks.frames);
  EXPECT_LT(with_masks.metrics.ate_rmse_m, 0.003 * with_masks.path_length_m) << with_masks.TimingSummary();
  EXPECT_LT(with_masks.metrics.ate_rmse_m, without.metrics.ate_rmse_m / 3.0)
      << "with masks " << with_masks.metrics.ate_rmse_m << " m, without " << without.metrics.ate_rmse_m << " m";
}

// A synthetic rig whose right camera's principal point is really 1 px right of the calibration the
// odometry is given: the online calibration finds the offset and keeps the trajectory at the accuracy of
// the exact rig, which trusting the calibration does not (measured: 1.003 px, ATE 0.067 m vs 0.324 m).
// The frame graph's long link: once keyframes have left the window, each new keyframe is linked to the
// earlier one it shares the most flow with, and the windows keep the accuracy of the plain sliding window.
TEST(VisualOdometryTest, FrameGraphLinksKeyframesBeyondTheWindow) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 40);
  OdometryOptions options;
  options.frame_graph.largest_flow_link = true;
  const test::DriverRun linked = RunSynthetic(generator, options);
  const test::DriverRun plain = RunSynthetic(generator, OdometryOptions());
  EXPECT_EQ(plain.linked_keyframes, 0);
  // The first window_size keyframes have nothing outside the window to link to.
  EXPECT_GT(linked.linked_keyframes, 0);
  EXPECT_LE(linked.linked_keyframes, linked.keyframes - options.window_size);
  EXPECT_EQ(linked.valid_frames, linked.frames);
  EXPECT_LT(linked.metrics.ate_rmse_m, 0.003 * linked.path_length_m) << linked.TimingSummary();
  EXPECT_LT(linked.metrics.ate_rmse_m, 1.5 * plain.metrics.ate_rmse_m)
      << "linked " << linked.metrics.ate_rmse_m << " m, plain " << plain.metrics.ate_rmse_m << " m";
}

TEST(VisualOdometryTest, StereoCalibratesADisparityOffsetOnline) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 40);
  io::SequenceInfo miscalibrated = generator.Info();
  ASSERT_TRUE(miscalibrated.stereo.has_value());
  miscalibrated.stereo->right.cx -= 1.0;  // the images keep the true one
  const auto run = [&](bool estimate) {
    OdometryOptions options;
    options.stereo_cx_offset.estimate = estimate;
    VisualOdometry odometry(miscalibrated, options);
    EXPECT_EQ(odometry.EstimatesStereoCxOffset(), estimate);
    return test::RunAndEvaluate(
        odometry, miscalibrated, [&](size_t i) { return generator.Render(static_cast<int>(i)); },
        static_cast<size_t>(generator.NumFrames()));
  };
  const test::DriverRun calibrated = run(true);
  const test::DriverRun trusted = run(false);
  EXPECT_EQ(calibrated.valid_frames, calibrated.frames);
  EXPECT_NEAR(calibrated.stereo_cx_offsets_px.back(), 1.0, 0.15);
  EXPECT_EQ(trusted.stereo_cx_offsets_px.back(), 0.0);
  EXPECT_LT(calibrated.metrics.ate_rmse_m, 0.003 * calibrated.path_length_m) << calibrated.TimingSummary();
  EXPECT_LT(calibrated.metrics.ate_rmse_m, 0.5 * trusted.metrics.ate_rmse_m);
}

TEST(VisualOdometryTest, RgbdOnSyntheticIndoorStatic) {
  const synth::SceneGenerator generator = MakeGenerator("indoor_static", 40);
  VisualOdometry odometry(generator.Info(), OdometryOptions());
  EXPECT_FALSE(odometry.EstimatesStereoCxOffset());  // virtual stereo is exact
  const test::DriverRun run = RunSynthetic(generator, OdometryOptions());
  EXPECT_EQ(run.valid_frames, run.frames);
  for (double offset : run.stereo_cx_offsets_px) EXPECT_EQ(offset, 0.0);
  ASSERT_GT(run.path_length_m, 0.3);
  EXPECT_LT(run.metrics.ate_rmse_m, 0.01 * run.path_length_m) << run.TimingSummary();
}

TEST(VisualOdometryTest, MonoInitialisesAndTracksUpToScale) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 40);
  OdometryOptions options;
  options.mode = OdometryMode::kMono;
  test::DriverOptions driver;
  driver.alignment = eval::Alignment::kSim3;
  driver.only_valid = true;
  const test::DriverRun run = RunSynthetic(generator, options, driver);
  // The first frame is the world; the initialisation waits for parallax a few frames later.
  EXPECT_GE(run.valid_frames, run.frames - 8);
  EXPECT_LT(run.metrics.ate_rmse_m, 0.01 * run.path_length_m) << run.TimingSummary();
}

TEST(VisualOdometryTest, DatasetFlowReplacesTheDenseFlowBackend) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 20);
  OdometryOptions options;
  options.use_dataset_flow = true;
  const test::DriverRun run = RunSynthetic(generator, options);
  EXPECT_EQ(run.valid_frames, run.frames);
  EXPECT_EQ(run.timings.Get("flow").count, run.frames - 1);
  EXPECT_LT(run.metrics.ate_rmse_m, 0.003 * run.path_length_m);
}

TEST(VisualOdometryTest, BlankFrameIsInvalidWithConstantVelocityPoseAndTrackingRecovers) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 16);
  VisualOdometry odometry(generator.Info(), OdometryOptions());
  std::vector<OdometryResult> results;
  for (int k = 0; k < generator.NumFrames(); ++k) {
    io::FrameInput frame = generator.Render(k);
    if (k == 8) {
      frame.left.setTo(0);
      frame.right.setTo(0);
    }
    results.push_back(odometry.Process(frame));
  }
  EXPECT_FALSE(results[8].valid);
  // Constant velocity: T_8 = T_7 (T_6^-1 T_7).
  const SE3d predicted = results[7].T_w_c * (results[6].T_w_c.inverse() * results[7].T_w_c);
  EXPECT_LT((predicted.inverse() * results[8].T_w_c).Log().norm(), 1e-9);
  int valid_after = 0;
  for (size_t k = 11; k < results.size(); ++k) valid_after += results[k].valid ? 1 : 0;
  EXPECT_EQ(valid_after, static_cast<int>(results.size()) - 11);
  // Camera still follows the ground truth after the gap (within a metre over the 16 frames).
  const SE3d gt_last = *generator.Render(15).T_w_c_gt;
  const SE3d gt_first = *generator.Render(0).T_w_c_gt;
  EXPECT_LT(((gt_first.inverse() * gt_last).translation() - results.back().T_w_c.translation()).norm(), 1.0);
}

// A region that turns dynamic (a parked car driving off) takes its landmarks with it: the landmarks whose
// tracks are on the mask are forgotten once, nothing on the mask is a static observation, and once the
// mask is gone the region's tracks get new landmarks.
TEST(VisualOdometryTest, LandmarksOnTheDynamicMaskAreForgotten) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 20);
  VisualOdometry odometry(generator.Info(), OdometryOptions());
  const cv::Rect region(0, 0, generator.Info().left.width / 3, generator.Info().left.height);
  cv::Mat mask(generator.Info().left.height, generator.Info().left.width, CV_8U, cv::Scalar(0));
  mask(region).setTo(255);
  const auto in_region = [&](const odometry::StaticObservation& o) {
    return region.contains(cv::Point(static_cast<int>(std::lround(o.obs.uv.x())), static_cast<int>(std::lround(o.obs.uv.y()))));
  };
  std::vector<OdometryResult> results;
  for (int k = 0; k < generator.NumFrames(); ++k) {
    results.push_back(odometry.Process(generator.Render(k), k >= 8 && k < 14 ? mask : cv::Mat()));
  }
  for (int k = 0; k < 8; ++k) EXPECT_EQ(results[k].num_forgotten, 0) << "frame " << k;
  EXPECT_GT(results[8].num_forgotten, 20);
  EXPECT_GT(results[8].num_dynamic, results[8].num_forgotten);  // tracks without landmarks too
  for (int k = 8; k < 14; ++k) {
    EXPECT_TRUE(results[k].valid) << "frame " << k;
    EXPECT_EQ(std::count_if(results[k].static_observations.begin(), results[k].static_observations.end(), in_region), 0)
        << "frame " << k;
  }
  int back = 0;
  for (int k = 14; k < generator.NumFrames(); ++k) {
    EXPECT_TRUE(results[k].valid) << "frame " << k;
    back += static_cast<int>(
        std::count_if(results[k].static_observations.begin(), results[k].static_observations.end(), in_region));
  }
  EXPECT_GT(back, 0);
}

TEST(VisualOdometryTest, IsDeterministic) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 8);
  std::vector<SE3d> first, second;
  for (std::vector<SE3d>* poses : {&first, &second}) {
    VisualOdometry odometry(generator.Info(), OdometryOptions());
    for (int k = 0; k < generator.NumFrames(); ++k) poses->push_back(odometry.Process(generator.Render(k)).T_w_c);
  }
  for (size_t k = 0; k < first.size(); ++k) {
    EXPECT_EQ(first[k].translation(), second[k].translation()) << k;
    EXPECT_EQ(first[k].quaternion().coeffs(), second[k].quaternion().coeffs()) << k;
  }
}

TEST(VisualOdometryTest, ReportsStageTimings) {
  const synth::SceneGenerator generator = MakeGenerator("driving_static", 3);
  VisualOdometry odometry(generator.Info(), OdometryOptions());
  OdometryResult result;
  for (int k = 0; k < generator.NumFrames(); ++k) result = odometry.Process(generator.Render(k));
  for (const char* stage : {"flow", "tracking", "measurements", "pnp", "motion_ba", "total"}) {
    EXPECT_EQ(result.timings.Get(stage).count, 1) << stage;
  }
  EXPECT_EQ(odometry.Timings().Get("total").count, 3);
  EXPECT_GT(result.num_tracks, 100);
  EXPECT_GT(result.tracker.stereo_matched, 100);
}

TEST(VisualOdometryTest, ForcedModeTheSequenceCannotRunIsAnInputError) {
  const synth::SceneGenerator generator = MakeGenerator("indoor_static", 2);
  OdometryOptions options;
  options.mode = OdometryMode::kStereo;
  EXPECT_THROW(VisualOdometry(generator.Info(), options), InputError);
  options = OdometryOptions();
  options.flow_backend = "no_such_flow";
  EXPECT_THROW(VisualOdometry(generator.Info(), options), InputError);
}

}  // namespace
}  // namespace dynoflow::odometry
