#include "dynoflow/odometry/keyframe_selection.h"

#include <gtest/gtest.h>

namespace dynoflow::odometry {
namespace {

TEST(KeyframeSelectionTest, CuesMeasureSharedFlowAndTrackedLandmarks) {
  // Keyframe tracks 1..4 (1..3 with landmarks); now tracks 2..5, of which 2 and 3 are pose inliers.
  const std::unordered_map<int64_t, Eigen::Vector2d> kf_uv = {
      {1, {10, 10}}, {2, {20, 20}}, {3, {30, 30}}, {4, {40, 40}}};
  const std::vector<int64_t> kf_landmarks = {1, 2, 3};
  const std::vector<int64_t> ids = {2, 3, 4, 5};
  const std::vector<Eigen::Vector2d> uv = {{23, 24}, {30, 36}, {40, 48}, {0, 0}};
  const KeyframeCues cues = ComputeKeyframeCues(kf_uv, kf_landmarks, ids, uv, {2, 3}, 4);
  EXPECT_DOUBLE_EQ(cues.mean_parallax_px, (5.0 + 6.0 + 8.0) / 3.0);  // track 5 is new
  EXPECT_DOUBLE_EQ(cues.tracked_fraction, 2.0 / 3.0);
  EXPECT_EQ(cues.frames_since_keyframe, 4);
}

TEST(KeyframeSelectionTest, EachCriterionAloneMakesAKeyframe) {
  KeyframeOptions options;
  options.min_parallax_px = 15.0;
  options.min_tracked_fraction = 0.7;
  options.max_interval = 10;
  KeyframeCues quiet;
  quiet.mean_parallax_px = 5.0;
  quiet.tracked_fraction = 0.9;
  quiet.frames_since_keyframe = 3;
  EXPECT_FALSE(IsKeyframe(quiet, options));

  KeyframeCues moved = quiet;
  moved.mean_parallax_px = 15.0;
  EXPECT_TRUE(IsKeyframe(moved, options));
  KeyframeCues lost = quiet;
  lost.tracked_fraction = 0.69;
  EXPECT_TRUE(IsKeyframe(lost, options));
  KeyframeCues old = quiet;
  old.frames_since_keyframe = 10;
  EXPECT_TRUE(IsKeyframe(old, options));
}

TEST(KeyframeSelectionTest, KeyframeWithoutLandmarksCountsAsLost) {
  const KeyframeCues cues = ComputeKeyframeCues({{1, {0, 0}}}, {}, {1}, {{1, 0}}, {}, 1);
  EXPECT_DOUBLE_EQ(cues.tracked_fraction, 0.0);
  EXPECT_TRUE(IsKeyframe(cues, KeyframeOptions()));
}

TEST(KeyframeSelectionTest, OptionsValidate) {
  KeyframeOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.min_tracked_fraction = 1.5;
  EXPECT_FALSE(options.Validate().ok());
  options = KeyframeOptions();
  options.max_interval = 0;
  EXPECT_FALSE(options.Validate().ok());
}

// Observations of tracks 0 .. n-1, each shifted by `shift` px from the track's home position.
TrackObservations Shifted(int n, double shift, int64_t first_track = 0) {
  TrackObservations tracks;
  for (int i = 0; i < n; ++i) {
    optimization::Observation obs;
    obs.uv = Eigen::Vector2d(10.0 * i + shift, 5.0 * i);
    tracks[first_track + i] = obs;
  }
  return tracks;
}

TEST(FrameGraphTest, LinksTheCandidateWithTheLargestInducedFlow) {
  const TrackObservations newest = Shifted(30, 0.0);
  const TrackObservations near = Shifted(30, 5.0);
  const TrackObservations far = Shifted(30, 40.0);
  const TrackObservations middle = Shifted(30, 20.0);
  const auto all = [](int64_t) { return true; };
  EXPECT_EQ(LargestFlowLink(newest, {&near, &far, &middle}, all, 20), std::optional<size_t>(1));
  // Equal flow: the earlier candidate.
  EXPECT_EQ(LargestFlowLink(newest, {&middle, &middle}, all, 20), std::optional<size_t>(0));
}

TEST(FrameGraphTest, CandidateMustShareEnoughLandmarks) {
  const TrackObservations newest = Shifted(30, 0.0);
  // The largest flow, but only 15 tracks in common (tracks 15 .. 44 against 0 .. 29).
  const TrackObservations far_but_few = Shifted(30, 60.0, 15);
  const TrackObservations near = Shifted(30, 5.0);
  const auto all = [](int64_t) { return true; };
  EXPECT_EQ(LargestFlowLink(newest, {&far_but_few, &near}, all, 20), std::optional<size_t>(1));
  EXPECT_EQ(LargestFlowLink(newest, {&far_but_few}, all, 20), std::nullopt);
  // Only tracks with landmarks count: with every other track's landmark gone, 15 remain.
  const auto even = [](int64_t track) { return track % 2 == 0; };
  EXPECT_EQ(LargestFlowLink(newest, {&near}, even, 20), std::nullopt);
  EXPECT_EQ(LargestFlowLink(newest, {&near}, even, 15), std::optional<size_t>(0));
  EXPECT_EQ(LargestFlowLink(newest, {}, all, 3), std::nullopt);
}

TEST(FrameGraphTest, OptionsValidate) {
  FrameGraphOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.candidate_keyframes = 0;
  EXPECT_FALSE(options.Validate().ok());
  options = FrameGraphOptions();
  options.min_shared_landmarks = 2;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace dynoflow::odometry
