#pragma once
// The keyframes of a run and the global bundle adjustment over all of them (DESIGN.md's backend): every
// keyframe's pose and observations of the front end's static landmarks, solved together with the
// landmarks once the run ends (the first keyframe fixed); every other frame then moves with the keyframe
// before it (its pose relative to that keyframe is kept).

#include <map>
#include <vector>

#include <Eigen/Core>

#include "dynoflow/common/ids.h"
#include "dynoflow/common/status.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/odometry/visual_odometry.h"
#include "dynoflow/optimization/bundle_adjustment.h"
#include "dynoflow/optimization/camera_model.h"

namespace dynoflow::pipeline {

struct GlobalBaOptions {
  bool enabled = false;
  int max_iterations = 30;
  double outlier_threshold_px = 2.0;

  Status Validate() const;
};

struct GlobalRefinement {
  bool solved = false;  // false: fewer than two keyframes, or the solve was not usable
  // Per frame: the correction C of its pose, T_w_c' = C T_w_c (identity when not solved).
  std::map<FrameId, geometry::SE3d> corrections;
  std::map<LandmarkId, Eigen::Vector3d> landmarks;  // refined (the latest positions when not solved)
  int keyframes = 0;
  int observations = 0;
  int inliers = 0;
  double stereo_cx_offset_px = 0.0;  // the right-cx offset the solve ended with
};

class KeyframeGraph {
 public:
  // Every frame with a pose, in time order; keyframes with their observations.
  void Add(FrameId id, const geometry::SE3d& T_w_c, bool keyframe, std::vector<odometry::StaticObservation> observations);
  GlobalRefinement Optimize(const odometry::BundleSetup& setup, const GlobalBaOptions& options) const;
  size_t num_keyframes() const { return keyframes_.size(); }

 private:
  struct Keyframe {
    FrameId id;
    geometry::SE3d T_w_c;
    std::vector<odometry::StaticObservation> observations;
  };
  struct Frame {
    FrameId id;
    geometry::SE3d T_w_c;
    int keyframe = -1;  // index of the last keyframe at or before it (-1: none yet)
  };
  std::vector<Keyframe> keyframes_;
  std::vector<Frame> frames_;
};

}  // namespace dynoflow::pipeline
