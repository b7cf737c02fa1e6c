#pragma once
// The object stage of the pipeline: each instance of the frame's instance mask (the dataset's, a
// detector's or the class-agnostic segmentation's: pipeline/dynamic_masks.h) becomes a 3D object track with
// a pose at its box centre, a velocity and a cuboid (tracking::ObjectEstimator), from metric depth (the
// RGB-D image, or stereo disparity by SGBM for a rectified rig), the frame's camera pose and point
// correspondences with the previous frame: the front end's point tracks plus the instance points, a grid
// over each instance (away from its border) followed from frame to frame along the front end's dense flow
// and refined by patch alignment with a forward-backward check (flow::FollowFlow). With the backend on, the
// instance points seen over the last frames and the front end's static landmarks go into the joint window
// bundle adjustment (pipeline/object_backend.h), whose refined camera and object poses are written.
// Collects the rows of object_trajectories.csv and objects.txt.

#include <future>
#include <map>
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
#include "dynoflow/odometry/visual_odometry.h"
#include "dynoflow/optimization/camera_model.h"
#include "dynoflow/pipeline/depth_source.h"
#include "dynoflow/pipeline/object_backend.h"
#include "dynoflow/tracking/monocular_objects.h"
#include "dynoflow/tracking/object_estimator.h"

namespace dynoflow::pipeline {

class ObjectStage {
 public:
  // `mode` is the camera mode the odometry resolved to. Monocular input places objects from their boxes
  // (tracking::MonocularObjectEstimator with `monocular`; no backend). Unrectified stereo has no dense
  // metric depth here: the stage is then disabled and says why (DisabledReason). `tracker` is the front
  // end's point tracker: its patch, border and forward-backward settings follow the object pixels.
  ObjectStage(const io::SequenceInfo& info, odometry::OdometryMode mode, const flow::PointTrackerOptions& tracker,
              const ObjectBackendOptions& backend = {}, const tracking::MonocularObjectOptions& monocular = {});

  bool enabled() const { return depth_.available() || monocular_.has_value(); }
  const std::string& DisabledReason() const { return depth_.UnavailableReason(); }

  struct Input {
    // CV_32S, 0 = background, k > 0 = object k; empty: no objects.
    cv::Mat instance_mask;
    std::unordered_map<int64_t, io::ObjectClass> classes;  // per instance id; those not listed: kUnknown
    geometry::SE3d T_w_c;                                   // the front end's camera pose
    std::vector<tracking::PixelTrack> tracks;               // the front end's point tracks from the previous frame
    cv::Mat flow_fw, flow_bw;  // the front end's dense flows previous -> this frame and back (empty: none)
    // For the backend: the landmarks the pose rests on and how the optimiser sees the frame.
    std::vector<odometry::StaticObservation> statics;
    std::optional<optimization::CameraModel> model;
  };
  struct Output {
    std::vector<tracking::ObjectEstimate> objects;
    geometry::SE3d T_w_c;  // the backend's refined camera pose, else the input's
    bool refined = false;  // the backend solved this frame
  };
  // Starts matching `frame`'s stereo pair on a second thread, on the rows of `instance_hint` (a CV_32S or
  // CV_8U mask of where the instances are expected, known before the camera tracker runs:
  // MaskSource::InstanceHint), so that SGBM
  // runs while the front end tracks. Process uses the result when its instance mask spans the same rows,
  // and matches again otherwise: the depth, and so every output, is the same as without the prefetch.
  // Does nothing unless the stage matches stereo.
  void PrefetchDepth(const io::FrameInput& frame, const cv::Mat& instance_hint);

  // One frame. Stages: "object_tracks", "object_depth" (the wait for a prefetched depth, or the matching),
  // "objects", "object_backend".
  Output Process(const io::FrameInput& frame, Input input, TimingStats& timings);

  // Moves the rows of each frame by that frame's camera correction C (T_w_o' = C T_w_o, velocities turned
  // with it), as the global bundle adjustment moves its camera; the labels are in the camera and stay.
  void Correct(const std::map<FrameId, geometry::SE3d>& corrections);

  const std::vector<io::ObjectTrajectoryRow>& Trajectories() const { return trajectories_; }
  const std::vector<io::KittiLabel>& Labels() const { return labels_; }
  size_t NumObjects() const { return num_objects_; }

 private:
  struct InstancePoint {
    int64_t id = 0;
    int object = 0;  // instance id
    Eigen::Vector2f uv = Eigen::Vector2f::Zero();
  };
  // The instance ids of `mask` where the patch around the pixel lies on one instance, else 0 (CV_32S).
  // `bounds`: InstanceBounds(mask).
  cv::Mat InteriorIds(const cv::Mat& mask, const cv::Rect& bounds) const;
  // New points on a grid over each instance's interior (coarsened to at most kMaxInstancePoints per
  // instance), in the grid cells without a point.
  void SeedInstancePoints(const cv::Mat& interior);
  // Seeds the previous frame's empty cells, then follows the instance points into this frame (those that
  // land off their instance end). Returns the followed ones as pixel tracks.
  std::vector<tracking::PixelTrack> TrackInstancePoints(const cv::Mat& grey, const cv::Mat& mask,
                                                        const cv::Rect& bounds, const cv::Mat& flow_fw,
                                                        const cv::Mat& flow_bw);
  // The backend's view of this frame's measured, confirmed objects: body poses and instance points with depth.
  BackendFrame MakeBackendFrame(const io::FrameInput& frame, const Input& input, const optimization::CameraModel& model,
                                const cv::Mat& depth, const std::vector<tracking::ObjectEstimate>& objects) const;
  // The unit normal of the depth surface at pixel uv (point p_c), facing the camera; nullopt at depth edges.
  std::optional<Eigen::Vector3d> SurfaceNormal(const cv::Mat& depth, const Eigen::Vector2d& uv,
                                               const Eigen::Vector3d& p_c) const;
  // The backend's camera model: the front end's, except for RGB-D (a virtual stereo baseline matched to
  // the depth noise; `statics` are moved to it).
  optimization::CameraModel BackendModel(const optimization::CameraModel& model,
                                         std::vector<odometry::StaticObservation>& statics) const;

  // The box around the pixels of `mask` (CV_32S or CV_8U) that hold an instance, and its rows.
  static cv::Rect InstanceBounds(const cv::Mat& mask);
  static cv::Range Rows(const cv::Rect& r) { return cv::Range(r.y, r.y + r.height); }
  // This frame's depth on `rows`: the prefetched one when it is of this frame and these rows.
  cv::Mat Depth(const io::FrameInput& frame, cv::Range rows);

  // Adds this frame's rows: measured, confirmed objects, and the earlier frames of those just confirmed.
  void Report(const std::vector<tracking::ObjectEstimate>& objects, const geometry::SE3d& T_c_w, int64_t frame_index);
  void AddRow(const tracking::ObjectState& state, const geometry::SE3d& T_c_w, int64_t frame_index);

  // A measured frame of a tentative object, reported with its confirmed box once it is confirmed.
  struct TentativeFrame {
    int64_t frame = 0;
    geometry::SE3d T_c_w;
    geometry::SE3d T_w_b;
    tracking::ObjectState state;
  };

  io::SequenceInfo info_;
  odometry::OdometryMode mode_;
  flow::PointTrackerOptions follow_;
  ObjectBackendOptions backend_options_;
  cv::Mat prev_grey_;
  cv::Mat prev_interior_;  // InteriorIds of the previous frame's instance mask
  std::map<int, cv::Rect> prev_boxes_;  // the previous frame's instance boxes
  std::vector<InstancePoint> points_;  // in the previous frame until TrackInstancePoints, then in this one
  int64_t next_point_id_ = 0;
  std::optional<ObjectBackend> backend_;
  DepthSource depth_;
  // PrefetchDepth's matching, of frame prefetch_frame_ on rows prefetch_rows_; invalid when none is pending.
  std::future<cv::Mat> prefetch_;
  FrameId prefetch_frame_;
  cv::Range prefetch_rows_;
  std::optional<tracking::ObjectEstimator> estimator_;
  std::optional<tracking::MonocularObjectEstimator> monocular_;  // monocular input: boxes and the ground
  std::vector<io::ObjectTrajectoryRow> trajectories_;
  std::vector<io::KittiLabel> labels_;
  size_t num_objects_ = 0;
  std::vector<int64_t> seen_ids_;
  std::map<int64_t, std::vector<TentativeFrame>> tentative_;
};

}  // namespace dynoflow::pipeline
