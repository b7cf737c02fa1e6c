#pragma once
// The joint camera-object backend of the object stage (dynamic-object issue, section 5): a sliding-window
// bundle adjustment (optimization::ObjectWindowBA) over the last window_frames frames with
//   - the camera poses T_w_c and the static landmarks their poses rest on (the front end's motion-only BA
//     inliers), from the static reprojections;
//   - each object's body poses T_w_b (a frame fixed to the object, tracking::ObjectEstimate::T_w_b) and its
//     points in the body frame, from the dynamic reprojections through T_w_c^-1 T_w_b, with a
//     constant-velocity prior on the body poses and the object estimator's frame-to-frame motion as a prior;
//   - optionally, each object's cuboid projected against its 2D box in the frames where it was seen whole.
// With depth (stereo, or RGB-D as a virtual stereo camera) every reprojection has a right u, so depth enters
// the solve in pixels. Gauges: the static landmarks stay at the front end's map (or, when they are refined
// too, the oldest camera is fixed), and each object's oldest pose in the window is fixed. Solved once per
// frame; the newest frame's refined poses are the outputs. A new frame's camera starts at the front end's
// pose, an object's at its refined pose of the previous frame moved by the estimator's motion since.

#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dynoflow/common/ids.h"
#include "dynoflow/common/status.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/odometry/visual_odometry.h"
#include "dynoflow/optimization/camera_model.h"
#include "dynoflow/optimization/object_bundle.h"

namespace dynoflow::pipeline {

struct ObjectBackendOptions {
  bool enabled = false;
  int window_frames = 5;                // frames in the window (>= 2)
  // Moving points used through the object model (seed 000 table 11); false: discarded, and the window
  // refines the cameras and the static landmarks alone.
  bool dynamic_points = true;
  // The static landmarks start at the front end's map, which its keyframe window has triangulated over a
  // longer baseline than this window of consecutive frames; false keeps them there.
  bool refine_landmarks = false;
  // Refine the camera poses too (the oldest stays fixed); false keeps the front end's poses.
  bool refine_cameras = true;
  double pixel_sigma_px = 1.0;
  double robust_scale_px = 2.0;         // Huber scale of the reprojections
  // Constant-velocity prior on each object's body poses over three consecutive frames (per frame).
  double motion_sigma_rot_rad = 0.01;
  double motion_sigma_trans_m = 0.05;
  // The estimator's motion between consecutive frames as a prior (its planar, gated RANSAC motion, which
  // holds an object whose points cannot fix a rotation, e.g. a distant car); both 0 = off.
  double estimator_sigma_rot_rad = 0.01;
  double estimator_sigma_trans_m = 0.05;
  int max_iterations = 10;
  int min_object_points = 10;           // object points seen twice or more in the window; fewer: object left out
  // How the object points' depth enters (seed 000 tables 10 and 11): "reprojection", as the stereo or
  // virtual-stereo right u; "point_to_plane", as point-to-plane terms on the depth surface (RGB-D: the
  // frames whose points come with a normal) next to left-image reprojections, weighed by
  // reprojection_to_point_to_plane_ratio (DynoSAM's 2D:3D); "none", left-image reprojections only (2D only).
  std::string object_depth = "reprojection";
  double reprojection_to_point_to_plane_ratio = 2.0;
  double point_to_plane_sigma_m = 0.01;
  // The projected cuboid against the object's 2D box (CuboidBoxError), in the frames where it was seen whole;
  // 0 = off.
  double box_sigma_px = 2.0;

  Status Validate() const;
};

// A point of an object seen in a frame: its id (unique within the object), undistorted observation (with
// the stereo or virtual-stereo right u) and its position in that camera (metres, for the initial value).
struct BackendPointObservation {
  LandmarkId point;
  optimization::Observation obs;
  Eigen::Vector3d p_c = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> n_c;  // unit normal of the depth surface at p_c (camera frame), when known
};

// An object's 2D box in the left image (x1, y1, x2, y2, undistorted pixels) when it was seen whole, with the
// estimator's cuboid: its size and its pose in the body frame.
struct BackendBox {
  Eigen::Vector4d box = Eigen::Vector4d::Zero();
  optimization::CuboidSize size;
  geometry::SE3d T_b_box;
};

struct BackendObject {
  ObjectId id;
  geometry::SE3d T_w_b;  // the estimator's body pose in this frame
  // The estimator started a new body frame for the object (a new track under an old id): its earlier poses
  // and points in the window are dropped.
  bool new_body_frame = false;
  std::vector<BackendPointObservation> points;  // none: the pose is only carried (e.g. predicted)
  // Set by the backend: the estimator's body-frame motion from the previous frame, T_b(k-1)^-1 T_b(k).
  std::optional<geometry::SE3d> estimator_motion;
  std::optional<BackendBox> box;  // for the cuboid-vs-box term (ObjectBackendOptions::box_sigma_px)
};

struct BackendFrame {
  FrameId id;
  geometry::SE3d T_w_c;  // the front end's pose
  std::vector<odometry::StaticObservation> statics;
  std::vector<BackendObject> objects;
};

struct BackendResult {
  bool solved = false;  // false: the window was too short or the solve was not usable (poses as given)
  geometry::SE3d T_w_c;
  std::map<ObjectId, geometry::SE3d> T_w_b;  // every object of the frame
  int static_observations = 0;
  int dynamic_observations = 0;
  int objects_solved = 0;  // objects with enough points in the window
};

class ObjectBackend {
 public:
  explicit ObjectBackend(const ObjectBackendOptions& options);

  // Adds the newest frame (frames in time order, at equal time steps) and solves the window.
  BackendResult Add(BackendFrame frame, const optimization::CameraModel& model);

 private:
  // The window's problem; `solved_objects` gets the objects with enough points in it.
  optimization::ObjectWindowProblem BuildProblem(std::set<ObjectId>* solved_objects) const;

  ObjectBackendOptions options_;
  std::deque<BackendFrame> window_;  // poses are the latest refined values
  // The previous frame's object poses as the estimator gave them, to carry refinements into a new frame.
  std::map<ObjectId, geometry::SE3d> prev_input_T_w_b_;
};

}  // namespace dynoflow::pipeline
