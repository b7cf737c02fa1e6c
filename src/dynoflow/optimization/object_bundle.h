#pragma once
// Joint camera-object bundle adjustment over a window of frames (DynoSAM / VDO-SLAM style): camera poses
// T_w_c, static landmarks p_w, and for each tracked rigid object its poses T_w_o (one per frame it is seen
// in) and its points p_o in the object frame, solved together from static and dynamic reprojections,
// RGB-D point-to-plane terms, 2D detection boxes and object motion priors (cost functors in
// dynamic_costs.h).
//
// Gauge: the camera trajectory needs a fixed frame (or two for monocular scale), as in WindowBA. An object
// needs one too: points alone fix its trajectory only up to a constant change of object frame
// T_w_o -> T_w_o * G, p_o -> G^-1 * p_o (the world-frame motions T_w_o(k+1) T_w_o(k)^-1 are observable, the
// object frame is not). Fix one pose or some points of each object, or add box observations, which tie the
// object frame to the box centre.

#include <optional>
#include <vector>

#include <ceres/cost_function.h>

#include <Eigen/Core>

#include "dynoflow/common/ids.h"
#include "dynoflow/common/status.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/optimization/bundle_adjustment.h"
#include "dynoflow/optimization/bundle_problem.h"
#include "dynoflow/optimization/camera_model.h"
#include "dynoflow/optimization/dynamic_costs.h"

namespace dynoflow::optimization {

// The pose T_w_o of `object` at `frame` (origin at the box centre, axes as in dynamic_costs.h).
struct ObjectPose {
  ObjectId object;
  FrameId frame;
  geometry::SE3d T_w_o;
  bool fixed = false;
};

// A point of `object` in its object frame (metres); `id` is unique within the object.
struct ObjectPoint {
  ObjectId object;
  LandmarkId id;
  Eigen::Vector3d p_o = Eigen::Vector3d::Zero();
  bool fixed = false;
};

// Point `point` of `object` seen from `frame` (undistorted pixels, stereo when obs.uv_right is set).
struct DynamicObservation {
  FrameId frame;
  ObjectId object;
  LandmarkId point;
  Observation obs;
};

// RGB-D point-to-plane measurement at `frame`: the depth image's point q_c (metres, camera frame) with the
// unit surface normal n_c (camera frame) there, associated with the static landmark `point` (no object) or
// with the point `point` of `object`.
struct PointToPlaneObservation {
  FrameId frame;
  std::optional<ObjectId> object;
  LandmarkId point;
  Eigen::Vector3d q_c = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_c = Eigen::Vector3d::UnitZ();
};

// A 2D detection box (x1, y1, x2, y2) in undistorted pixels of the left image of `frame`, of an object with
// the 3D box `size` at T_o_box in its object frame (identity: centred on it).
struct BoxObservation {
  FrameId frame;
  ObjectId object;
  Eigen::Vector4d box = Eigen::Vector4d::Zero();
  CuboidSize size;
  geometry::SE3d T_o_box;
};

// Expected body-frame motion H_a_b = T_{o_a o_b} of `object` from frame `from` to frame `to` (e.g. the last
// window's estimate at the edge of a sliding window), with its own sigmas (both > 0).
struct ObjectMotionPrior {
  ObjectId object;
  FrameId from;
  FrameId to;
  geometry::SE3d H_a_b;
  double sigma_rot_rad = 0.0;
  double sigma_trans_m = 0.0;
};

struct ObjectWindowProblem {
  // Camera frames in time order, at equal time steps (the constant-velocity prior assumes them), static
  // landmarks and their observations, as in WindowProblem.
  std::vector<WindowFrame> frames;
  std::vector<WindowLandmark> landmarks;
  std::vector<WindowObservation> observations;
  // Every (object, frame) pose at most once, at a frame of `frames`; every (object, id) point at most once.
  std::vector<ObjectPose> object_poses;
  std::vector<ObjectPoint> object_points;
  // Each needs the pose of its object at its frame and its point.
  std::vector<DynamicObservation> dynamic_observations;
  std::vector<PointToPlaneObservation> point_to_plane;  // optional (RGB-D)
  std::vector<BoxObservation> boxes;                    // optional; used when box_sigma_px > 0
  std::vector<ObjectMotionPrior> motion_priors;         // optional
};

struct ObjectBundleOptions {
  // Reprojections (static and dynamic) are divided by this sigma (pixels).
  double pixel_sigma_px = 1.0;
  // Point-to-plane residuals are divided by this sigma (metres, the depth sensor's noise)...
  double point_to_plane_sigma_m = 0.01;
  // ...and weighed against the reprojections by the "2D:3D" ratio (DynoSAM): the cost weight of a whitened
  // reprojection over that of a whitened point-to-plane term, e.g. 2.0 gives the reprojections twice the
  // weight (the point-to-plane cost is scaled by 1 / ratio).
  double reprojection_to_point_to_plane_ratio = 1.0;
  // ObjectConstantVelocityError over every three consecutive frames of an object (off when either <= 0).
  double motion_sigma_rot_rad = 0.0;
  double motion_sigma_trans_m = 0.0;
  // CuboidBoxError for the box observations (off when <= 0).
  double box_sigma_px = 0.0;
  // The robust loss of the measurements (not of the priors). Its scale_px is in pixels of the
  // reprojections; the point-to-plane and box terms leave the quadratic region at the same number of sigmas
  // (scale_px / pixel_sigma_px).
  RobustLossOptions loss;
  int max_iterations = 30;
  double function_tolerance = 1e-6;
  double parameter_tolerance = 1e-8;
  // DENSE_SCHUR up to this many free poses (cameras and objects together), SPARSE_SCHUR beyond.
  int dense_schur_max_poses = 40;
  int num_threads = 1;

  bool MotionPriorEnabled() const { return motion_sigma_rot_rad > 0.0 && motion_sigma_trans_m > 0.0; }
  bool BoxesEnabled() const { return box_sigma_px > 0.0; }
  Status Validate() const;
};

struct ObjectWindowResult {
  // The inputs with refined values, same order; fixed entries are returned exactly as given.
  std::vector<WindowFrame> frames;
  std::vector<WindowLandmark> landmarks;
  std::vector<ObjectPose> object_poses;
  std::vector<ObjectPoint> object_points;
  double final_cost = 0.0;  // Ceres cost at the solution (= report.final_cost)
  // Per observation, parallel to the problem's lists: used in the solve (in front of its camera at the start,
  // boxes enabled) and its whitened residual r (r = predicted - measured over sigma, without the robust
  // loss and the 2D:3D weight) with |r|^2 under the 95 % chi-square quantile of its dimension at the
  // solution (5.99 for 2, 7.81 for 3, 3.84 for 1, 9.49 for 4 residuals).
  std::vector<bool> static_inliers;
  std::vector<bool> dynamic_inliers;
  std::vector<bool> point_to_plane_inliers;
  std::vector<bool> box_inliers;
  // The solve: costs, iterations, termination, usability and message; num_observations and num_inliers
  // count all four lists, report.inliers is left empty (the per-kind flags above hold them).
  BundleReport report;
};

// The reprojection cost of an object point on blocks (T_w_c, T_w_o, p_o) for `obs` seen through `model`
// (stereo when both have a right part, as CreateReprojectionCost), divided by sigma_px.
ceres::CostFunction* CreateDynamicReprojectionCost(const CameraModel& model, const Observation& obs, double sigma_px);

// One Levenberg-Marquardt solve of `problem` (every frame seen through `model`) with the points (static
// landmarks and object points) eliminated first by the Schur complement. Observations that cannot be
// evaluated at the start (behind their camera) are left out and flagged as outliers. Inconsistent ids
// (duplicates, observations of unknown frames, objects, poses or points) are programmer errors:
// DYNOFLOW_CHECK.
ObjectWindowResult ObjectWindowBA(const ObjectWindowProblem& problem, const CameraModel& model,
                                  const ObjectBundleOptions& options);

}  // namespace dynoflow::optimization
