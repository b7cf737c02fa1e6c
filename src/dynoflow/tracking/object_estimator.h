#pragma once
// Online per-object 3D state estimation from instance masks and metric depth (issue 4, section 4): for every
// object id of a frame, its pose T_w_o (origin at the 3D box centre, io::ObjectGt axes: x = length/heading,
// y down, z = width), world velocities, cuboid, object-frame points and its rigid motion since the previous
// frame.
//
// Method, per frame and object id k (ids are those of the instance mask):
//   1. points: the object's pixels on a grid (coarser for large objects, at most max_points_per_object),
//      unprojected with the depth; pixels whose depth lies outside a band around the object's median depth
//      are dropped (mask bleeding onto background or occluders), and with stereo depth those within a few
//      pixels of a nearer instance or the background (the matcher gives them the nearer surface's depth);
//   2. motion: 3D-3D correspondences previous -> current frame from dense flow and / or pixel tracks with
//      depth at both ends, RANSAC on geometry::AlignSE3 (minimal samples of 3, fixed seed) with the
//      scene-flow chi-square test, then perception::RefineRigidMotion on the inliers. The motion of the
//      points in the camera, p_c(k) = T_cur_prev * p_c(k-1), becomes the world motion
//      H_w = T_w_c(k) * T_cur_prev * T_w_c(k-1)^-1 and is chained onto a body frame b fixed to the object;
//   3. re-finding: an object without correspondences (lost for a few frames, or no flow) is aligned to its
//      accumulated points by trimmed point-to-point ICP from the motion filter's prediction (a pose that
//      tilts an object on the ground beyond max_tilt_deg is not taken; an object held still stays held,
//      refound_keeps_hold). A lost object
//      that ICP cannot refind but whose correspondences with the previous frame fit one rigid motion is
//      started again from this frame (a new object moving fast has no velocity to be predicted by);
//   4. box: FitCuboidToPoints on the accumulated body-frame points (information-weighted voxel means), with
//      the ground normal (an option, else the camera's up axis at the object's first frame). The yaw: once
//      the object has clearly moved far enough, along its motion; else the L-shape of the points (those
//      seen only through noisy depth pulled along their rays, box_noise_pull), or for a vehicle too noisy
//      for that, the camera's optical axis. The ground sides' ends: through each point's depth noise
//      (noise_aware_extents). Sides that were never seen whole (or, for vehicles, came out much shorter
//      than the prior) are completed with the class size prior (ClassSizePrior) away from the camera, or
//      beyond the image border or nearer instance that cuts them. The box orientation is fixed when the
//      object is confirmed; afterwards the box centre moves towards its refit gradually (max_centre_shift_m,
//      centre_shift_fraction) so that box refinements do not look like motion;
//   5. ObjectMotionFilter on the body pose, fed with each measurement's depth noise, gives the velocities
//      and the smoothed pose (smooth_pose); a measurement far outside its prediction (motion_gate_chi2) is
//      rejected.
// An object whose measured motions are, several frames in a row, no better than none (the likelihood ratio
// of hold_stationary) is held still: H_w = identity exactly, until its motion is clear again. Deterministic
// for given options and inputs.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "dynoflow/common/ids.h"
#include "dynoflow/common/status.h"
#include "dynoflow/common/time.h"
#include "dynoflow/geometry/camera.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/perception/motion_segmentation.h"
#include "dynoflow/tracking/cuboid.h"
#include "dynoflow/tracking/object_state.h"

namespace dynoflow::tracking {

// A pixel correspondence of one point between the previous and the current left image (a point track).
struct PixelTrack {
  TrackId id;  // the point track's id (not used for the estimate; kept for the caller)
  Eigen::Vector2d uv_prev = Eigen::Vector2d::Zero();
  Eigen::Vector2d uv_cur = Eigen::Vector2d::Zero();
};

// One frame for the estimator. The instance mask and the depth are registered to the left image of the
// camera given to the estimator.
struct ObjectFrameInput {
  TimeNs t_ns = 0;          // strictly increasing
  cv::Mat instance_mask;    // CV_32S, 0 = background, k > 0 = object id k
  cv::Mat depth;            // CV_32F metres, 0 (or non-finite) = invalid
  geometry::SE3d T_w_c;     // left camera pose of this frame
  std::map<ObjectId, io::ObjectClass> classes;  // class per id when known (else kUnknown or the last known)
  // Optional relations to the previous frame (both may be given; neither = objects are only re-found by ICP):
  cv::Mat flow;                    // CV_32FC2 previous -> current (u, v) px, NaN = invalid; empty = none
  std::vector<PixelTrack> tracks;  // previous -> current pixel correspondences
};

struct ObjectEstimatorOptions {
  // Points.
  // Sampling grid of the object pixels (px): every grid_step_px-th pixel, coarsened per object so that it
  // has at most ~max_points_per_object samples (small, distant objects keep all their pixels).
  int grid_step_px = 1;
  int max_points_per_object = 1500;
  int min_points = 20;                 // fewer valid points: the object is not measured in this frame
  // Depth band around the object's median depth z_med: |z - z_med| <= clamp(mad_factor * 1.4826 * MAD,
  // min_depth_band_m, max_depth_band_m). The cap keeps background seen through mask bleeding out; the floor
  // keeps all of a thin object.
  double depth_band_mad_factor = 3.0;
  double min_depth_band_m = 0.5;
  double max_depth_band_m = 3.0;
  // Depth at sub-pixel positions (perception::InterpolateDepth): no interpolation across larger steps.
  double max_depth_step_rel = 0.05;
  // Edge margins (px): samples this close to a nearer instance, or to the background, are dropped unless
  // that leaves fewer than min_points. A stereo matcher gives the pixels of an object next to a nearer one
  // that one's disparity (SGBM, block 5, synthetic driving: within 1-3 px of the nearer car 0.8-0.9 of
  // them are 1-3 m too near, within 3-5 px 0.6-0.8); on such points the box reaches towards the camera
  // and the motion follows the occluder. 0 = off (exact or RGB-D depth).
  int occluder_margin_px = 0;
  int background_margin_px = 0;

  // Motion. Set `noise` to the depth sensor (NoiseModel::Stereo for stereo depth); it needs a depth model.
  perception::NoiseModel noise = perception::NoiseModel::Rgbd(0.5, 1.425e-3);
  double inlier_probability = 0.99;  // scene-flow chi-square quantile (3 dof) of an inlier
  int ransac_iterations = 200;       // at most; fewer once 99.9 % sure of the best sample
  int refine_iterations = 5;         // Gauss-Newton iterations of RefineRigidMotion per refinement
  int min_inliers = 10;
  // Objects turn about the ground normal only (cars, people): the rotation of each measured motion is
  // projected onto a yaw about up and its translation refitted, and a pose refound by ICP whose up is more
  // than max_tilt_deg from the ground normal is an ICP failure, not taken (a distant car's few noisy points
  // let ICP roll its body: synthetic junction, a parked car at 48 m came out 46-78 deg tilted and 4-6 m
  // tall). Off for objects that tilt (drones).
  bool planar_motion = true;
  double max_tilt_deg = 5.0;
  double min_inlier_ratio = 0.3;     // of the correspondences
  uint64_t seed = 0;

  // Re-finding by ICP against the accumulated points.
  int icp_iterations = 20;
  double icp_max_distance_m = 0.5;     // initial pairing distance, shrinking to 2 voxels
  double icp_min_inlier_ratio = 0.5;   // share of the object's points within 2 voxels of the model
  int max_lost_frames = 10;            // frames an object is predicted without measurement before it is dropped

  // Object model and box.
  // Accumulated points are merged per voxel (body frame), of voxel_size_m or, for a class whose size prior
  // would not fit (three faces of the prior box in max_model_points voxels: vans, trucks, buses), coarser.
  // A full model's later points only update existing voxels: a bus (11 x 3.5 m a side) at 5 cm filled it
  // with the part of it seen first, and its box crept towards the image border it left by (synthetic
  // junction seed 1: 4 m ahead of the bus).
  double voxel_size_m = 0.05;
  int max_model_points = 6000;
  std::optional<Eigen::Vector3d> up_w;  // unit ground normal (up) in the world; default: the camera's -y axis
  PointCuboidOptions cuboid;
  bool complete_with_size_prior = true;  // extend sides shorter than the class prior away from the camera,
  // unless they were seen whole: the camera sees the face spanning the side at more than this angle from
  // grazing, with the depth noise at the object at most this share of the prior's shorter ground side (the
  // noise above which the points are pulled, box_noise_pull).
  double seen_side_min_view_angle_deg = 10.0;
  double seen_side_max_noise_ratio = 0.25;
  int cut_border_px = 2;  // an instance this close to an image border is cut by the image there
  // Depth noise widens a point cloud along the viewing rays, and the box's quantiles sit in front of the
  // surface by two sigma or more (SGBM at 33 m: 1.4 m). Where the noise is too large to see a side whole
  // (above PullFloor, for a voxel's sharpest view), the box is fit to the points moved along their rays
  // towards the points' median by box_noise_pull sigmas: a noisy view then gives where the surface is, not
  // its shape, and the class prior completes it. 0 = the points as they are.
  double box_noise_pull = 3.0;
  // The box's ground sides from the accumulated points as measured, through each one's noise along the
  // side (FitCuboidToPoints with PointNoise), rather than from the pulled points' quantiles; the pulled
  // points still give the yaw. The quantiles of noisy points lie ~2 sigma outside a face seen head-on
  // (SGBM at 15 m: 0.5 m), and many noisy voxels outweigh few sharp ones; across the views of synthetic
  // driving sequences the stereo boxes come out better this way (docs/RESULTS.md), though in a single view
  // of one face seen head-on its ends scatter about it by up to about the noise. Off for sharp depth:
  // where one face holds most of the points, the estimate draws the side across it in to that face
  // (BlurredUniformEnds), and the class prior completes it, while the quantiles of exact points measure it.
  bool noise_aware_extents = false;
  // A vehicle whose points are too noisy to show its faces (depth sigma above PullFloor) is boxed along
  // the camera's optical axis until its motion or a sharper view gives its yaw: on a road vehicles mostly
  // point the way the camera looks, while the L-shape of a noisy blob is any yaw (synthetic driving:
  // parked cars at 45 m confirmed 30-65 degrees off).
  bool noisy_vehicles_along_view = true;
  // A vehicle's ground side shorter than this share of the class prior is taken as cut (by an occluder
  // the edge margins took away, or a view that misses its end), not as seen whole, and grown to the prior.
  double min_seen_vehicle_side_share = 0.75;
  double min_heading_displacement_m = 0.5;  // accumulated motion (m) before the heading follows it
  int confirm_frames = 3;              // frames measured before the box orientation is fixed
  // Once confirmed, the box centre moves towards its refit by at most the larger of max_centre_shift_m and
  // centre_shift_fraction of the way per frame: refinements do not read as motion, and a box fitted to a
  // distant view still converges within tens of frames when the view sharpens (synthetic driving 150
  // frames, 0.02 m alone against with 0.1: IDF1 0.47 against 0.59). A parked car's box converging from a
  // view at 40 m moves 2-7 cm a frame; at 0.05 rather than 0.1 the seven stereo rows of docs/RESULTS.md
  // move 0.026-0.047 m/frame against 0.033-0.049, their centres within 0.025 m of what they were.
  double max_centre_shift_m = 0.02;
  double centre_shift_fraction = 0.05;

  // Velocities and smoothing.
  ObjectMotionFilterOptions filter;
  // Gates on a measured pose (tracked or re-found): small, distant objects give ICP and RANSAC too few
  // points to fix a rotation, and an accepted 60-degree jump becomes a spin through the velocity.
  //  - a turn faster than max_turn_rate_rad_s (vehicles: max_vehicle_turn_rate_rad_s, about the yaw rate of
  //    a car turning on full lock at walking speed) since the previous pose is always rejected;
  //  - once the filter has seen gate_after_frames measurements, a pose whose innovation against the
  //    filter's prediction exceeds motion_gate_chi2 (6 dof; 22.46 = 99.9 %; 0 = off) is rejected, unless
  //    the previous gate_reset_frames measurements were rejected too: then the motion changed (a person
  //    stops turning) and the filter restarts at the measurement.
  // A rejected pose leaves the object predicted.
  double max_turn_rate_rad_s = 3.14;
  double max_vehicle_turn_rate_rad_s = 1.0;
  double motion_gate_chi2 = 22.46;
  int gate_after_frames = 3;
  int gate_reset_frames = 1;
  // Output the filtered pose instead of the measured one. Each measured pose enters the filter with the
  // noise of its inliers' depth (sigma_z / sqrt(n), over half the box's length in rotation), so near RGB-D
  // objects follow their measurements and distant stereo cars are smoothed (synthetic driving 60 frames:
  // 0.116 -> 0.095 m/frame, 0.332 -> 0.283 deg/frame; indoor 0.194 -> 0.235 deg/frame).
  bool smooth_pose = true;

  // Stationary objects (parked cars, people standing), and the heading. A tracked frame's evidence of
  // motion is the likelihood ratio of the measured motion against none: the sum over its inliers of the
  // scene-flow chi2 under "static" minus that under the motion, each capped at the inlier threshold. Under
  // a static object it is ~chi2(6) for exact noise; SGBM noise is heavier (synthetic driving, parked cars:
  // median 16, 90 % 70, 99 % 200; moving cars mostly 150-3500, a car braking to a halt 55-120). An object
  // with stationary_frames ratios in a row at most stationary_max_lr is held: its pose stays where it is
  // (the measured motion of a parked car at 30 m is noise of 0.1-0.7 m a frame) until moving_frames ratios
  // in a row exceed moving_min_lr. With 2 (and confirm_frames 3) a parked car is held when it is confirmed,
  // and its tentative frames are written at the held pose. Only an object whose motion was clear once (a
  // ratio above moving_min_lr) takes its heading from its travel.
  bool hold_stationary = true;
  // A held object that ICP refinds (its points fit its model) stays where it is held, rather than taking
  // ICP's pose: on a parked car's few, noisy or one-faced points ICP slides along the car by more than the
  // depth noise. Only tracked frames release it.
  bool refound_keeps_hold = true;
  double stationary_max_lr = 40.0;
  double moving_min_lr = 100.0;
  int stationary_frames = 2;
  int moving_frames = 2;

  Status Validate() const;
};

enum class ObjectObservation {
  kNew,        // first frame of the object (or re-initialised after its model was lost)
  kTracked,    // motion measured from correspondences with the previous frame
  kRefound,    // visible without correspondences and aligned to its model by ICP
  kPredicted,  // not measured in this frame: pose predicted by the motion filter
};

struct ObjectEstimate {
  ObjectState state;  // T_w_o at the box centre, v_w (of the box centre), omega_w, size, points_o
  Cuboid cuboid;      // in the world: T_x_o = state.T_w_o, size = state.size
  // The body frame fixed to the object (its first box) and the current box in it: state.T_w_o = T_w_b T_b_o.
  geometry::SE3d T_w_b;
  geometry::SE3d T_b_o;
  ObjectObservation observation = ObjectObservation::kNew;
  // Seen for at least confirm_frames frames: the box orientation is fixed. Tentative objects may still turn
  // their box frame.
  bool confirmed = false;
  bool stationary = false;  // held still (ObjectEstimatorOptions::hold_stationary)
  // The measured rigid motion from the previous to this frame (kTracked and kRefound after a tracked frame;
  // else absent): in the world, H_w = T_w_o(k) T_w_o(k-1)^-1 (p_w(k) = H_w p_w(k-1) for the object's
  // points), and in the object frame, motion_o = T_w_o(k-1)^-1 T_w_o(k) for a box frame fixed to the object.
  std::optional<geometry::SE3d> H_w;
  std::optional<geometry::SE3d> motion_o;
  // The instance's 2D box (x1, y1, x2, y2: the outer edges of its mask pixels, pixel centres at integers)
  // when the object was seen in this frame with no side cut by the image border or a nearer instance.
  std::optional<Eigen::Vector4d> image_box;
  int num_points = 0;           // valid points of this frame after the depth band
  int num_correspondences = 0;  // 3D-3D correspondences with the previous frame
  int num_inliers = 0;          // of those, inliers of the motion (ICP: points within 2 voxels of the model)
  double rmse_m = 0.0;          // RMS 3D residual of the inliers (m)
};

class ObjectEstimator {
 public:
  // `camera` is the left camera of the mask and depth images (its width and height must match them).
  explicit ObjectEstimator(const geometry::PinholeCamera& camera, const ObjectEstimatorOptions& options = {});

  // Processes the next frame and returns every tracked object, ordered by id: those with points in this
  // frame and, as kPredicted, those lost for at most max_lost_frames frames.
  std::vector<ObjectEstimate> Process(const ObjectFrameInput& frame);

  size_t num_tracks() const { return tracks_.size(); }
  const ObjectEstimatorOptions& options() const { return options_; }

 private:
  struct Sample {
    Eigen::Vector2d uv;
    double z = 0.0;
  };
  struct DepthBand {
    double lo = 0.0, hi = 0.0;
    bool Contains(double z) const { return z >= lo && z <= hi; }
  };
  // Which image borders the instance reaches (within cut_border_px): the object goes on beyond the image
  // there, and the box sides running that way were not seen whole.
  struct ImageCut {
    bool top = false, bottom = false, left = false, right = false;
    bool any() const { return top || bottom || left || right; }
  };
  struct ObjectSamples {
    std::vector<Sample> samples;  // inside the depth band
    DepthBand band;
    ImageCut cut;
    Eigen::Vector4d image_box = Eigen::Vector4d::Zero();  // ObjectEstimate::image_box, cut or not
  };
  // Accumulated points of one voxel (body frame), weighted by their depth information 1 / sigma^2, with the
  // sharpest observation's depth sigma and viewing ray (unit, body frame), along which its error lies.
  struct Voxel {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double weight = 0.0;
    double sigma = 0.0;
    Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();
    Eigen::Vector3d Mean() const { return sum / weight; }
  };
  struct Track {
    ObjectId id;
    io::ObjectClass cls = io::ObjectClass::kUnknown;
    geometry::SE3d T_w_b;  // measured pose of the body frame (fixed to the object)
    geometry::SE3d T_b_o;  // the box frame in the body frame
    Eigen::Vector3d size = Eigen::Vector3d::Zero();
    Eigen::Vector3d up_b = Eigen::Vector3d(0, -1, 0);  // ground normal in the body frame
    Eigen::Vector3d up_w = Eigen::Vector3d(0, -1, 0);  // ground normal in the world (at the first frame)
    double voxel_m = 0.05;  // the model's voxel size (VoxelSize of the class it started with)
    Eigen::Vector3d displacement_b = Eigen::Vector3d::Zero();  // summed body-frame translations
    bool heading_from_motion = false;  // the box x axis was set along the motion direction
    bool orientation_fixed = false;
    // Box sides (length, width, height) seen whole once: the accumulated points span them, and the class
    // prior no longer completes them. Only kept once the orientation is fixed (before, the axes may turn).
    std::array<bool, 3> side_seen_whole{false, false, false};
    std::map<std::array<int, 3>, Voxel> model;
    ObjectMotionFilter filter;
    int frames_measured = 0;
    int lost_frames = 0;
    int gate_rejections = 0;  // consecutive measurements rejected by the innovation gate
    bool stationary = false;
    bool seen_moving = false;  // a tracked frame's likelihood ratio exceeded moving_min_lr
    int stationary_votes = 0;  // consecutive tracked frames voting to hold the object, or to release it
    std::optional<geometry::SE3d> last_T_w_o;  // output pose of the previous frame
  };

  // One instance of the frame measured: its estimate (none when it was seen but neither tracked nor
  // aligned to its model), and the track of a new object.
  struct Measured {
    std::optional<ObjectEstimate> estimate;
    std::optional<Track> created;
  };
  // Measures instance `id` (its samples and correspondences with the previous frame) against its track
  // `existing`, which it updates, or starts a track when `existing` is nullptr (or, lost, cannot be
  // refound but moves rigidly: `created` then replaces it). `stream`: EstimateMotion's. Touches no other
  // track: instances are measured in parallel.
  Measured Measure(ObjectId id, const ObjectSamples& samples,
                   const std::vector<perception::PointCorrespondence>& correspondences, const ObjectFrameInput& frame,
                   Track* existing, uint64_t stream) const;

  std::map<ObjectId, ObjectSamples> SampleObjects(const cv::Mat& mask, const cv::Mat& depth) const;
  // Drops the samples within occluder_margin_px of a nearer instance or background_margin_px of the
  // background (`median_depth` per instance label), unless fewer than min_points would be left.
  void DropEdgeSamples(const cv::Mat& mask, const std::map<int32_t, double>& median_depth,
                       std::map<ObjectId, std::vector<Sample>>& samples) const;
  // 3D-3D correspondences previous -> current frame per object id (both ends on the id and in its band).
  std::map<ObjectId, std::vector<perception::PointCorrespondence>> Correspondences(
      const ObjectFrameInput& frame, const std::map<ObjectId, ObjectSamples>& cur) const;
  // Camera-frame motion p_cur = T * p_prev by RANSAC + refinement; nullopt with too few inliers. With the
  // inliers, their scene-flow chi2 under T.
  // The RANSAC samples are drawn from random stream `stream` of the seed.
  std::optional<geometry::SE3d> EstimateMotion(const std::vector<perception::PointCorrespondence>& points,
                                               uint64_t stream, std::vector<int>* inliers,
                                               std::vector<double>* inlier_chi2, double* rmse_m) const;
  // Whether the correspondences fit one rigid motion (EstimateMotion finds one).
  bool MovesRigidly(const std::vector<perception::PointCorrespondence>& points, uint64_t stream) const;
  // The evidence that the inliers moved as measured (their chi2 under the motion) rather than not at all
  // (the camera's motion T_static): the likelihood ratio of ObjectEstimatorOptions::hold_stationary.
  double MotionLikelihoodRatio(const std::vector<perception::PointCorrespondence>& points,
                               const std::vector<int>& inliers, const std::vector<double>& inlier_chi2,
                               const geometry::SE3d& T_static) const;
  // Whether the track is held still this frame, given the frame's likelihood ratio (updates the votes).
  bool HoldStationary(Track& track, double likelihood_ratio) const;
  // The world motion H_w with its rotation projected onto a yaw about up_w, translation refitted to the
  // inliers (weighted by their depth noise).
  geometry::SE3d PlanarMotion(const geometry::SE3d& H_w, const Eigen::Vector3d& up_w,
                              const std::vector<perception::PointCorrespondence>& points,
                              const std::vector<int>& inliers, const geometry::SE3d& T_w_c_prev,
                              const geometry::SE3d& T_w_c) const;
  // Points for a box: as measured (raw, with their noise) and pulled (BoxPoints).
  struct BoxPointSet {
    std::vector<Eigen::Vector3d> raw, pulled;
    std::vector<PointNoise> noise;
  };
  // A ground-aligned box around the pulled points (frame x): along `heading` when given, else (a vehicle
  // too noisy for faces: noisy_vehicles_along_view) along the optical axis, else the edge-closeness
  // rectangle's axes, with its longer side taken as the width when that fits the class prior better; its
  // ground sides through the raw points' noise with noise_aware_extents; completed with the class prior
  // away from the camera centre camera_x. Sides cut by the image grow beyond the cut. T_x_c: the camera in frame x. Sides marked in `seen_whole`
  // (length, width, height) keep their measured extent; those seen whole in this view are marked.
  std::optional<Cuboid> FitBox(const BoxPointSet& set, const Eigen::Vector3d& up_x,
                               const std::optional<Eigen::Vector3d>& heading, io::ObjectClass cls,
                               const geometry::SE3d& T_x_c, ImageCut cut, std::array<bool, 3>& seen_whole) const;
  // T_b_c aligning camera points to the track's model from T_b_c_init; nullopt when it does not fit.
  std::optional<geometry::SE3d> AlignToModel(const Track& track, const std::vector<Eigen::Vector3d>& p_c,
                                             const geometry::SE3d& T_b_c_init, int* num_inliers,
                                             double* rmse_m) const;
  static std::vector<Eigen::Vector3d> ModelPoints(const Track& track);  // voxel means, body frame
  // The model points for the box, as measured (with their sharpest view's noise) and pulled: those whose
  // sharpest view is noisier than PullFloor moved along their ray towards the model's median by
  // box_noise_pull sigmas (ObjectEstimatorOptions::box_noise_pull).
  BoxPointSet BoxPoints(const Track& track) const;
  // The depth noise up to which points are not pulled: that at which the class prior's shorter ground side
  // is still seen whole (seen_side_max_noise_ratio), at least a voxel.
  double PullFloor(io::ObjectClass cls) const;
  // The model's voxel size for an object of class `cls` (ObjectEstimatorOptions::voxel_size_m).
  double VoxelSize(io::ObjectClass cls) const;
  void AddToModel(Track& track, const std::vector<Eigen::Vector3d>& p_c, const geometry::SE3d& T_w_c) const;
  void UpdateBox(Track& track, const geometry::SE3d& T_w_c, ImageCut cut) const;
  Track NewTrack(ObjectId id, io::ObjectClass cls, const std::vector<Eigen::Vector3d>& p_c,
                 const geometry::SE3d& T_w_c, TimeNs t_ns, ImageCut cut) const;
  ObjectEstimate MakeEstimate(const Track& track, const geometry::SE3d& T_w_b, TimeNs t_ns,
                              ObjectObservation observation) const;

  geometry::PinholeCamera camera_;
  ObjectEstimatorOptions options_;
  std::map<ObjectId, Track> tracks_;
  uint64_t rng_state_ = 0;  // the next RANSAC run's random stream

  // The previous frame.
  bool has_prev_ = false;
  TimeNs prev_t_ns_ = 0;
  cv::Mat prev_mask_;
  cv::Mat prev_depth_;
  geometry::SE3d prev_T_w_c_;
  std::map<ObjectId, ObjectSamples> prev_samples_;
};

}  // namespace dynoflow::tracking
