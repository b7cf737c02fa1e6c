#pragma once
// Options of the visual odometry (OdometryOptions) and their YAML form (the `odometry` section of
// config/<dataset>/dynoflow.yaml).

#include <cstdint>
#include <filesystem>
#include <string>

#include "dynoflow/common/status.h"
#include "dynoflow/common/yaml_options.h"
#include "dynoflow/flow/flow_registry.h"
#include "dynoflow/flow/point_tracker.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/odometry/keyframe_selection.h"
#include "dynoflow/odometry/landmarks.h"
#include "dynoflow/odometry/two_view_init.h"
#include "dynoflow/optimization/bundle_problem.h"

namespace dynoflow::odometry {

// kAuto picks stereo when the sequence has a stereo rig, else RGB-D when it has depth, else mono.
enum class OdometryMode { kAuto, kStereo, kRgbd, kMono };
// "auto", "stereo", "rgbd", "mono".
Expected<OdometryMode> ParseOdometryMode(const std::string& name);
std::string ToString(OdometryMode mode);
// The mode `requested` resolves to for `info`; an error when the sequence lacks what a forced mode needs.
Expected<OdometryMode> ResolveMode(OdometryMode requested, const io::SequenceInfo& info);

struct PnpOptions {
  double ransac_threshold_px = 2.0;  // undistorted pixels
  int ransac_iterations = 100;
  double ransac_confidence = 0.99;
  uint64_t ransac_seed = 1;  // cv::theRNG() state before every RANSAC call
  int min_correspondences = 8;

  Status Validate() const;
};

// Online calibration of a rectified stereo rig's disparity offset, the right principal-point correction of
// optimization::StereoCxOffsetOptions. Every window BA estimates it with a Gaussian prior around the running
// estimate whose information is what the earlier windows measured (BundleReport::
// stereo_cx_offset_information), widened by a random walk per window: in effect an information-weighted
// mean over the windows so far, since one window of a few metres of driving measures it only to a fraction
// of a pixel. Used by the stereo mode with a rectified rig only: RGB-D virtual stereo is exact by
// construction and general (unrectified) stereo has no such parameter.
struct StereoCxOffsetCalibrationOptions {
  bool estimate = true;
  // Per window BA (pixels, for residuals of unit weight). Windows overlap, so the accumulated information
  // overstates the certainty; the random walk bounds it and lets the estimate follow a slow change. A small
  // value treats the offset as the calibration constant it is (0.005-0.1 tried on KITTI 01: the smallest
  // was best).
  double random_walk_sigma_px = 0.005;
  double absolute_sigma_px = 3.0;  // prior around 0 in every window

  Status Validate() const;
};

struct OdometryOptions {
  OdometryMode mode = OdometryMode::kAuto;

  // Dense flow for the flow-based tracker modes: a flow::CreateDenseFlow backend, or the dataset's
  // precomputed FrameInput::flow_fw (of the previous frame) / flow_bw (of the current one).
  std::string flow_backend = "dis";
  flow::DenseFlowOptions flow;
  bool use_dataset_flow = false;
  flow::PointTrackerOptions tracker;  // stereo matching is switched on by the stereo mode itself

  PnpOptions pnp;
  // A frame whose motion-only BA keeps fewer inliers is invalid: it gets the constant-velocity pose.
  int min_inliers = 20;
  optimization::BundleOptions motion_ba;
  KeyframeOptions keyframe;
  int window_size = 7;  // keyframes in the sliding-window BA
  FrameGraphOptions frame_graph;
  optimization::BundleOptions window_ba;
  StereoCxOffsetCalibrationOptions stereo_cx_offset;
  LandmarkOptions landmarks;
  TwoViewInitOptions mono_init;
  // Monocular: a new landmark needs this angle between its rays in two keyframes.
  double mono_min_parallax_deg = 1.0;

  // Sets the odometry's own choices for members whose module defaults suit it less (DIS preset, tracker
  // cell and patch size, BA iterations and thresholds).
  OdometryOptions();
  Status Validate() const;
};

// Reads the keys present in `reader` (all optional; absent keys keep `defaults`). Throws InputError for bad
// values, naming the file and key; the caller checks for unknown keys (YamlOptionsReader::CheckAllKeysUsed).
OdometryOptions ReadOdometryOptions(YamlOptionsReader& reader, const OdometryOptions& defaults = {});
// Writes every option in the layout ReadOdometryOptions reads (the effective configuration of a run).
void WriteOdometryOptions(YamlOptionsWriter& writer, const OdometryOptions& options);
// The `odometry` section of a configuration file (config/<dataset>/dynoflow.yaml); other top-level sections
// belong to other modules and are not checked here. Unknown keys in the section and invalid options are
// InputErrors.
OdometryOptions LoadOdometryOptions(const std::filesystem::path& file);

}  // namespace dynoflow::odometry
