#include "dynoflow/odometry/odometry_test_driver.h"

#include <sstream>

#include <gtest/gtest.h>

namespace dynoflow::odometry::test {

std::string DriverRun::TimingSummary() const {
  std::ostringstream out;
  for (const std::string& stage : timings.Stages()) out << stage << " " << timings.Get(stage).mean_ms << " ms  ";
  return out.str();
}

DriverRun RunAndEvaluate(VisualOdometry& odometry, const io::SequenceInfo& info,
                         const std::function<io::FrameInput(size_t)>& load, size_t num_frames,
                         const DriverOptions& options) {
  DriverRun run;
  const geometry::SE3d T_c_b = info.T_b_c.inverse();
  for (size_t i = 0; i < num_frames; ++i) {
    const io::FrameInput frame = load(i);
    const OdometryResult result = odometry.Process(frame, options.use_instance_masks ? frame.instance_mask : cv::Mat());
    ++run.frames;
    run.valid_frames += result.valid ? 1 : 0;
    run.keyframes += result.keyframe ? 1 : 0;
    run.linked_keyframes += result.window_link ? 1 : 0;
    run.stereo_cx_offsets_px.push_back(result.stereo_cx_offset_px);
    if (!frame.T_w_c_gt) {
      ADD_FAILURE() << "frame " << i << " has no ground truth";
      continue;
    }
    if (options.only_valid && !result.valid) continue;
    run.estimate.Add(frame.t_ns, options.body_frame ? result.T_w_c * T_c_b : result.T_w_c);
    run.ground_truth.Add(frame.t_ns, options.body_frame ? *frame.T_w_c_gt * T_c_b : *frame.T_w_c_gt);
  }
  run.timings = odometry.Timings();
  run.mean_track_length = odometry.MeanTrackLength();
  run.path_length_m = eval::PathLength(run.ground_truth);
  eval::TrajectoryMetricsOptions metrics_options;
  metrics_options.alignment = options.alignment;
  const Expected<eval::TrajectoryMetrics> metrics =
      eval::ComputeTrajectoryMetrics(run.estimate, run.ground_truth, metrics_options);
  if (!metrics.ok()) {
    ADD_FAILURE() << "trajectory metrics: " << metrics.status().message();
  } else {
    run.metrics = *metrics;
  }
  return run;
}

}  // namespace dynoflow::odometry::test
