#pragma once
// The object stage of the pipeline: each instance of the frame's instance mask (the dataset's, a
// detector's or the class-agnostic segmentation's: pipeline/dynamic_masks.h) becomes a 3D object track with a pose at its box centre, a velocity and a cuboid
// (tracking::ObjectEstimator), from metric depth (the RGB-D image, or stereo disparity by SGBM for a
// rectified rig), the frame's camera pose and point correspondences with the previous frame: the front end's
// point tracks plus each instance's pixels followed along the front end's dense flow and refined by patch
// alignment with a forward-backward check (flow::FollowFlow). Collects the rows of object_trajectories.csv
// and objects.txt.

#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "dynoflow/common/timing.h"
#include "dynoflow/flow/point_tracker.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/io/kitti_labels.h"
#include "dynoflow/io/object_io.h"
#include "dynoflow/odometry/odometry_options.h"
#include "dynoflow/pipeline/depth_source.h"
#include "dynoflow/tracking/object_estimator.h"

namespace dynoflow::pipeline {

class ObjectStage {
 public:
  // `mode` is the camera mode the odometry resolved to. Monocular and unrectified stereo have no dense
  // metric depth here: the stage is then disabled and says why (DisabledReason). `tracker` is the front
  // end's point tracker: its patch, border and forward-backward settings follow the object pixels.
  ObjectStage(const io::SequenceInfo& info, odometry::OdometryMode mode, const flow::PointTrackerOptions& tracker);

  bool enabled() const { return depth_.available(); }
  const std::string& DisabledReason() const { return depth_.UnavailableReason(); }

  // One frame with its instance mask (CV_32S, 0 = background, k > 0 = object k; empty: no objects), the
  // class of each instance id (those not listed are kUnknown), its camera pose, the front end's point
  // tracks from the previous frame and its dense flows (previous -> this frame and back, CV_32FC2; empty:
  // the instance pixels are not followed). Stages: "object_depth", "object_tracks", "objects".
  std::vector<tracking::ObjectEstimate> Process(const io::FrameInput& frame, const cv::Mat& instance_mask,
                                                const std::unordered_map<int64_t, io::ObjectClass>& classes,
                                                const geometry::SE3d& T_w_c, std::vector<tracking::PixelTrack> tracks,
                                                const cv::Mat& flow_fw, const cv::Mat& flow_bw, TimingStats& timings);

  const std::vector<io::ObjectTrajectoryRow>& Trajectories() const { return trajectories_; }
  const std::vector<io::KittiLabel>& Labels() const { return labels_; }
  size_t NumObjects() const { return num_objects_; }

 private:
  // The previous frame's instance pixels (a grid over each instance's mask eroded by the patch radius, at
  // most kMaxFollowedPixels per instance) followed into this frame.
  std::vector<tracking::PixelTrack> FollowInstancePixels(const cv::Mat& grey, const cv::Mat& flow_fw,
                                                         const cv::Mat& flow_bw) const;

  io::SequenceInfo info_;
  flow::PointTrackerOptions follow_;
  cv::Mat prev_grey_;
  cv::Mat prev_mask_;
  DepthSource depth_;
  std::optional<tracking::ObjectEstimator> estimator_;
  std::vector<io::ObjectTrajectoryRow> trajectories_;
  std::vector<io::KittiLabel> labels_;
  size_t num_objects_ = 0;
  std::vector<int64_t> seen_ids_;
};

}  // namespace dynoflow::pipeline
