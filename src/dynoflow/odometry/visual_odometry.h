#pragma once
// Visual odometry on the static scene: stereo, RGB-D or monocular camera tracking from flow-seeded point
// tracks (flow::PointTracker), PnP + RANSAC with a constant-velocity prior, motion-only BA per frame,
// keyframes and a sliding-window BA over keyframe poses and landmarks.
//
// Poses are T_w_c of the left camera; the world is the first frame's camera (monocular: the initialisation's
// reference frame, with the free scale of a unit first baseline). Synchronous and deterministic.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "dynoflow/common/ids.h"
#include "dynoflow/common/time.h"
#include "dynoflow/common/timing.h"
#include "dynoflow/flow/dense_flow.h"
#include "dynoflow/flow/point_tracker.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/odometry/odometry_options.h"
#include "dynoflow/optimization/bundle_adjustment.h"
#include "dynoflow/optimization/camera_model.h"

namespace dynoflow::odometry {

// A static landmark as the pose of a frame measured it: its id, world position after the frame and the
// frame's observation of it (undistorted; stereo or virtual-stereo right u when the mode has depth).
struct StaticObservation {
  LandmarkId landmark;
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
  optimization::Observation obs;
};

// What a bundle adjustment over this odometry's frames needs: its camera model (without the right-cx
// offset), the current offset and how to treat it (estimated with its absolute prior when the odometry
// estimates it, else a constant).
struct BundleSetup {
  optimization::CameraModel model;
  double stereo_cx_offset_px = 0.0;
  optimization::StereoCxOffsetOptions offset;

  // How the optimiser sees a frame now: the model with the current right-cx offset applied.
  optimization::CameraModel CurrentModel() const;
};

struct OdometryResult {
  FrameId id;
  TimeNs t_ns = 0;
  geometry::SE3d T_w_c;  // left camera; the constant-velocity prediction when !valid
  // The pose was measured. False for a frame with too few inliers, and for monocular frames before the
  // initialisation (which keep the identity).
  bool valid = false;
  bool keyframe = false;
  int num_tracks = 0;
  int num_correspondences = 0;  // tracks with a landmark
  int num_dynamic = 0;          // tracks on the dynamic mask, left out of the pose and the map
  // Landmarks whose track is on the dynamic mask, removed with their keyframe observations: the thing they
  // sat on moves (a parked car that drives off), or the track slid onto a mover.
  int num_forgotten = 0;
  int pnp_inliers = 0;          // 0 when RANSAC failed or did not run
  int inliers = 0;              // of the motion-only BA after its outlier rejection
  // Keyframes: observations in the window BA and those kept as inliers (0 when it did not run).
  int window_observations = 0;
  int window_inliers = 0;
  // Keyframes: the earlier keyframe outside the window that the frame graph linked this one to (in its
  // window BA); none when no candidate shared enough landmarks or the link is off.
  std::optional<FrameId> window_link;
  int num_landmarks = 0;        // kept by the odometry after this frame
  // The current estimate of the rectified stereo rig's right-cx (disparity) offset in pixels, after this
  // frame's window BA (optimization::StereoCxOffsetOptions); 0 when it is not estimated.
  double stereo_cx_offset_px = 0.0;
  flow::TrackerStats tracker;
  // The dense forward flow previous -> this frame the tracker used (CV_32FC2, shares the odometry's buffer);
  // empty for the first frame and in the KLT mode.
  cv::Mat flow_fw;
  // The dense backward flow this -> previous frame, when the tracker computed one (tracker.backward_flow).
  cv::Mat flow_bw;
  // This frame's point tracks (ids, left positions, stereo matches), masked ones included.
  flow::FrameTracks tracks;
  // The landmarks this frame's pose rests on: the inliers of its motion-only BA (the first frame: every
  // landmark it created); empty when the pose is not valid.
  std::vector<StaticObservation> static_observations;
  // Keyframes: every landmark the keyframe observes after this frame (those it created included), for a
  // global bundle adjustment over all keyframes.
  std::vector<StaticObservation> keyframe_observations;
  // This frame's stages (ms): flow, tracking, measurements, pnp, motion_ba, keyframe (landmark creation),
  // window_ba, mono_init and total; a stage that did not run this frame is absent.
  TimingStats timings;
};

class VisualOdometry {
 public:
  // Throws InputError for invalid options, a forced mode the sequence cannot run, or an unknown flow
  // backend.
  VisualOdometry(const io::SequenceInfo& info, const OdometryOptions& options);
  ~VisualOdometry();

  // `dynamic_mask` (optional, CV_8U or CV_32S of the left image's size): non-zero pixels belong to things that
  // may move. Tracks there are still followed, but neither measure the camera pose nor become landmarks.
  OdometryResult Process(const io::FrameInput& frame, const cv::Mat& dynamic_mask = cv::Mat());

  OdometryMode mode() const { return mode_; }
  // Whether the window BA estimates the stereo right-cx offset: options.stereo_cx_offset.estimate and the
  // stereo mode with a rectified rig.
  bool EstimatesStereoCxOffset() const { return estimate_cx_offset_; }
  double StereoCxOffset() const { return stereo_cx_offset_px_; }
  // How the optimiser sees a frame (stereo, RGB-D as virtual stereo, or monocular) and the right-cx offset.
  BundleSetup GlobalBundleSetup() const;
  const OdometryOptions& options() const { return options_; }
  const TimingStats& Timings() const { return timings_; }  // every frame so far
  double MeanTrackLength() const { return tracker_.MeanTrackLength(); }
  // The static landmarks the odometry keeps now (world frame), by id; points on the dynamic mask never
  // become landmarks.
  std::vector<std::pair<LandmarkId, Eigen::Vector3d>> Landmarks() const;

 private:
  // One track's measurements in the current frame.
  struct Measurement {
    int64_t track;
    Eigen::Vector2d uv_raw;
    optimization::Observation obs;       // undistorted; uv_right from stereo or the virtual RGB-D camera
    std::optional<Eigen::Vector3d> p_c;  // stereo / depth point in this camera
  };
  struct Landmark {
    LandmarkId id;
    Eigen::Vector3d p_w;
  };
  struct Keyframe {
    FrameId id;
    geometry::SE3d T_w_c;
    // Every track of the frame by track id (those with a landmark are its observations).
    TrackObservations tracks;
    // For the frame graph's link (empty when it is off): the grey left image and the tracks' raw (distorted)
    // pixel positions in it.
    cv::Mat left;
    std::unordered_map<int64_t, Eigen::Vector2d> raw_uv;
  };
  struct PoseEstimate {
    geometry::SE3d T_w_c;
    bool valid = false;
    int correspondences = 0;
    int pnp_inliers = 0;
    int inliers = 0;
    std::vector<int64_t> inlier_tracks;
  };

  std::vector<Measurement> Measure(const flow::FrameTracks& tracks, const cv::Mat& depth) const;
  // Removes the measurements on the dynamic mask and forgets their tracks' landmarks (ForgetTracks);
  // returns how many measurements were removed, and the landmarks forgotten in `forgotten`.
  int DropDynamic(const cv::Mat& dynamic_mask, std::vector<Measurement>& measurements, int& forgotten);
  // Removes the landmarks of `tracks` and the tracks from every keyframe kept, so that a landmark made
  // later for the same track does not inherit observations of where the point was before. Returns how many
  // landmarks were removed.
  int ForgetTracks(const std::vector<int64_t>& tracks);
  PoseEstimate EstimatePose(const std::vector<Measurement>& measurements, const geometry::SE3d& T_pred,
                            TimingStats& timings);
  void CreateMetricLandmarks(const std::vector<Measurement>& measurements, const geometry::SE3d& T_w_c);
  void CreateMonoLandmarks(const Keyframe& keyframe);
  // Monocular, before the initialisation: keeps a reference frame and initialises from two views once the
  // parallax suffices.
  void TryInitializeMono(const io::FrameInput& frame, const cv::Mat& left, const std::vector<Measurement>& measurements,
                         OdometryResult& result, TimingStats& timings);
  Keyframe MakeKeyframe(FrameId id, const geometry::SE3d& T_w_c, const std::vector<Measurement>& measurements,
                        const cv::Mat& left) const;
  // The link keyframe's observations of the landmarks the newest keyframe sees, measured directly between
  // the two images: each point's patch in the newest keyframe aligned into the link's image from where its
  // track was there (the chained track drifts over many frames); points whose patch does not align are
  // left out. Monocular observations (the link's stereo matches belong to the unrefined positions).
  TrackObservations LinkObservations(const Keyframe& newest, const Keyframe& link) const;
  bool DecideKeyframe(const std::vector<Measurement>& measurements, const PoseEstimate& estimate) const;
  // Adds the keyframe, slides the window and runs the window BA, whose counts go into `result`.
  void AddKeyframeAndOptimize(Keyframe keyframe, OdometryResult& result, TimingStats& timings);
  void RunWindowBA(OdometryResult& result, TimingStats& timings);
  // Caches the newest keyframe's track positions and landmark tracks for the keyframe decision.
  void UpdateKeyframeCache();
  void PruneLandmarks(const std::vector<Measurement>& measurements);
  void FinishFrame(const geometry::SE3d& T_w_c);

  OdometryOptions options_;
  OdometryMode mode_;
  io::SequenceInfo info_;
  optimization::CameraModel model_;  // how the optimiser sees a frame
  std::unique_ptr<flow::DenseFlow> flow_;
  flow::PointTracker tracker_;
  double stereo_max_depth_m_;  // LandmarkOptions::stereo_max_depth_baselines in metres
  bool estimate_cx_offset_;
  // The right-cx offset: applied wherever a disparity becomes depth (new landmarks) and in the motion-only
  // BA, estimated by the window BA; its accumulated information (1 / px^2, see
  // StereoCxOffsetCalibrationOptions), 0 before the first window measured it.
  double stereo_cx_offset_px_ = 0.0;
  double stereo_cx_offset_information_ = 0.0;

  cv::Mat prev_left_;
  cv::Mat prev_flow_fw_;  // dataset flow of the previous frame (use_dataset_flow)
  bool initialized_ = false;
  geometry::SE3d T_w_prev_;
  geometry::SE3d T_prev_motion_;  // T_{k-2}^-1 T_{k-1}: the constant-velocity model
  int frames_since_keyframe_ = 0;

  std::unordered_map<int64_t, Landmark> landmarks_;  // by track id
  int64_t next_landmark_id_ = 0;
  std::deque<Keyframe> window_;
  std::deque<Keyframe> link_candidates_;  // keyframes that left the window, newest last
  std::unordered_map<int64_t, Eigen::Vector2d> keyframe_uv_;
  std::vector<int64_t> keyframe_landmark_tracks_;
  std::optional<Keyframe> mono_reference_;  // monocular, before the initialisation

  TimingStats timings_;
};

}  // namespace dynoflow::odometry
