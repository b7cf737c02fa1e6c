#pragma once
// Test-only driver: runs VisualOdometry over a frame source and evaluates the trajectory with the eval
// module against the frames' ground truth.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "dynoflow/common/timing.h"
#include "dynoflow/eval/trajectory_metrics.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/io/trajectory.h"
#include "dynoflow/odometry/visual_odometry.h"

namespace dynoflow::odometry::test {

struct DriverOptions {
  eval::Alignment alignment = eval::Alignment::kSE3;
  // Compare T_w_b = T_w_c T_c_b (body / IMU frame, SequenceInfo::T_b_c) instead of the camera poses.
  bool body_frame = false;
  // Leave frames with !valid out of the evaluation (monocular frames before the initialisation).
  bool only_valid = false;
  // Pass each frame's instance mask as the dynamic mask (tracks on objects left out of pose and map).
  bool use_instance_masks = false;
};

struct DriverRun {
  io::Trajectory estimate;      // evaluated frames, camera or body poses
  io::Trajectory ground_truth;  // the same frames
  int frames = 0;
  int valid_frames = 0;
  int keyframes = 0;
  int linked_keyframes = 0;     // keyframes with a frame-graph link (OdometryResult::window_link)
  double path_length_m = 0.0;   // of the ground truth
  eval::TrajectoryMetrics metrics;
  TimingStats timings;
  double mean_track_length = 0.0;
  std::vector<double> stereo_cx_offsets_px;  // OdometryResult::stereo_cx_offset_px of every frame

  // Per-stage mean ms as "stage mean" pairs, for test messages and the report.
  std::string TimingSummary() const;
};

// Runs `odometry` over frames 0 .. num_frames - 1 of `load` (which must carry T_w_c_gt) and evaluates it.
// Fails the calling test (gtest ADD_FAILURE) when the metrics cannot be computed.
DriverRun RunAndEvaluate(VisualOdometry& odometry, const io::SequenceInfo& info,
                         const std::function<io::FrameInput(size_t)>& load, size_t num_frames,
                         const DriverOptions& options = {});

}  // namespace dynoflow::odometry::test
