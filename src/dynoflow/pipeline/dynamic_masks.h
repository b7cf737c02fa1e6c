#pragma once
// Where the things that may move are, frame by frame: the pixels the camera tracker leaves out of the pose
// and the static map, and the instances (with identities) the object stage follows. Sources, by
// PipelineOptions::masks:
//   dataset   the dataset's instance masks, with the classes of its ground-truth objects;
//   (dataset and detector masks of instances found static are given back to the camera tracker:
//   StaticInstanceOptions)
//   detector  a 2D detector (perception/detector.h) with ByteTrack identities (tracking/byte_tracker.h):
//             each box becomes the object's pixels by its depth (perception/box_mask.h) where dense depth
//             exists (RGB-D, rectified stereo), else the box itself;
//   ignore    class-agnostic, ignoring any masks of the dataset: after the camera pose of frame k is
//             measured, the dense flow k-1 -> k is tested against the camera motion (scene-flow residuals
//             with dense depth, epipolar residuals without: perception/motion_segmentation.h) where the
//             flow is forward-backward consistent and the image has texture, the outlier pixels are grouped into regions (perception/rigid_clustering.h), moved into frame k
//             along their flow and given ByteTrack identities. The camera tracker leaves out, in frame k+1,
//             the regions of frame k moved on by their mean flow (constant image velocity);
//   none      nothing: the plain static-scene visual odometry.

#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "dynoflow/common/status.h"
#include "dynoflow/common/timing.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/odometry/odometry_options.h"
#include "dynoflow/perception/detector.h"
#include "dynoflow/perception/rigid_clustering.h"

namespace dynoflow::pipeline {

// The class-agnostic source's options (pixels and noise of the full-resolution image); the residual test
// (resolution, noise, outlier probability, texture and forward-backward gates) is also the one that finds
// static instances (StaticInstanceOptions).
struct ClassAgnosticOptions {
  // The residuals and regions are computed at this share of the image resolution (SGBM and the residual
  // test cost ~1 / scale^2 as much): 0.5 keeps a car at 30 m (~60 x 40 px at 1242 x 375) ~30 x 20 px.
  double scale = 0.5;
  double flow_sigma_px = 1.0;         // noise of the dense flow per coordinate (DIS), full-resolution px,
  double flow_sigma_rel = 0.0;        // plus this share of the flow's magnitude
  double disparity_sigma_px = 0.5;    // SGBM disparity noise, full-resolution px (stereo)
  double rgbd_k_per_m = 1.425e-3;     // RGB-D depth noise sigma_z = k z^2
  double outlier_probability = 0.999; // a pixel is an outlier above this chi-square quantile
  double min_ratio = 1.0;             // ... and moving when chi2 / quantile exceeds this
  int min_area_px = 400;              // regions smaller than this (full-resolution px) are dropped
  // Opening radius at the working resolution: removes outlier strips thinner than 2 r + 1 px there, such as
  // the band of foreground disparity that stereo matching smears onto the sky beside a building.
  int open_radius_px = 2;
  // Pixels whose mean absolute image gradient over 5 x 5 (grey levels per full-resolution px) is below this
  // are not tested: neither flow nor stereo measures anything on a blank sky or wall.
  double min_gradient = 1.0;
  int margin_px = 8;                  // the tracker's mask grows by this (full-resolution px) around a region
  // With the backward flow, pixels whose forward-backward error exceeds this (full-resolution px) are not
  // tested: where the flow fails (fast, blank ground; occlusions) its error is not the scene's motion.
  double max_fb_error_px = 1.0;
  Status Validate() const;
};

// Instances of the dataset's or a detector's masks that do not move (parked cars, people standing) go back
// to the camera tracker: each frame, an instance whose tested pixels (the residual test of
// ClassAgnosticOptions, on its pixels in the previous frame) are at most moving_fraction outliers is
// static for that frame; static_frames such frames in a row make it static, one moving frame moving again.
// Off by default: the landmarks an instance gave while static are not yet taken out of the odometry and
// the static map when it moves again (synthetic indoor: 7 of 707 map points end inside people who stood
// still, then walked), and the gain measured is small (synthetic driving 150 frames: ATE 0.091 -> 0.088 m,
// masked tracks per frame 53 -> 17) for ~30 ms a frame of SGBM and residuals.
struct StaticInstanceOptions {
  bool enabled = false;
  int min_pixels = 400;          // fewer tested pixels (full resolution): no decision that frame
  double moving_fraction = 0.5;  // as perception::InstanceDecisionOptions::moving_fraction
  int static_frames = 3;
  // A static instance is masked again after this many moving decisions in a row: a single noisy one would
  // take its landmarks away from the camera tracker (odometry::OdometryResult::num_forgotten).
  int moving_frames = 2;
  Status Validate() const;
};

// What the camera tracker measured in frame k.
struct MaskObservation {
  geometry::SE3d T_w_c;
  bool pose_valid = false;
  cv::Mat flow_fw;  // dense flow k-1 -> k (CV_32FC2, left image), empty when there is none
  cv::Mat flow_bw;  // dense flow k -> k-1, empty when there is none
};

// Frame k's instances for the object stage.
struct InstanceMasks {
  cv::Mat mask;  // CV_32S of the left image's size, 0 = background, k > 0 = object k; empty = none
  std::unordered_map<int64_t, io::ObjectClass> classes;  // class per object id, when known
};

class MaskSource {
 public:
  virtual ~MaskSource() = default;
  virtual std::string Name() const = 0;
  // Before the camera tracker sees `frame`: the pixels it leaves out (CV_32S or CV_8U of the left image's
  // size, non-zero = may move); empty = none.
  virtual cv::Mat TrackerMask(const io::FrameInput& frame, TimingStats& timings) = 0;
  // After it: the frame's instances, given what the tracker measured.
  virtual InstanceMasks Instances(const io::FrameInput& frame, const MaskObservation& observation,
                                  TimingStats& timings) = 0;
  // After TrackerMask, before the tracker: the mask Instances will return for this frame when it is known
  // already (the dataset's and a detector's instances), else empty (class-agnostic regions need the
  // tracker's pose). The object stage matches its depth on the rows of it while the tracker runs.
  virtual cv::Mat InstanceHint() const { return cv::Mat(); }
  // Counters for summary.json.
  virtual nlohmann::json Stats() const;
};

// dataset, detector, ignore, none.
const std::vector<std::string>& MaskSourceNames();

// The source named `name` for a sequence whose camera mode resolved to `mode`; nullptr for "none".
// `detector` is used by "detector" only; "dataset" and "detector" give static instances back to the camera
// tracker when static_instances.enabled. InputError for an unknown name or invalid options.
std::unique_ptr<MaskSource> CreateMaskSource(const std::string& name, const perception::DetectorOptions& detector,
                                             const ClassAgnosticOptions& class_agnostic,
                                             const StaticInstanceOptions& static_instances,
                                             const io::SequenceInfo& info, odometry::OdometryMode mode);

}  // namespace dynoflow::pipeline
