#pragma once
// The dynoflow pipeline: a synchronous, deterministic core `FrameResult Process(const FrameInput&)` that
// wires perception, front end and back end, and RunSequence, which drives it over a dataset and writes the
// outputs of `dynoflow run`. Threaded execution will wrap Process; tests use the sequential core.

#include <filesystem>
#include <functional>
#include <map>
#include <utility>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "dynoflow/common/error.h"
#include "dynoflow/common/ids.h"
#include "dynoflow/common/status.h"
#include "dynoflow/common/timing.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/io/dataset.h"
#include "dynoflow/odometry/odometry_options.h"
#include "dynoflow/pipeline/dynamic_masks.h"
#include "dynoflow/pipeline/keyframe_graph.h"
#include "dynoflow/pipeline/object_backend.h"
#include "dynoflow/tracking/monocular_objects.h"
#include "dynoflow/tracking/object_estimator.h"

namespace dynoflow::pipeline {

struct PipelineOptions {
  // Camera tracker: "vo", the optical-flow visual odometry (odometry::VisualOdometry), or
  // "constant_velocity", a BASELINE that is not an estimator: it takes the ground-truth pose of the first
  // two frames and extrapolates their motion (a floor to compare against, and a check of synth -> run -> eval).
  std::string frontend = "vo";
  // Where the things that may move are (pipeline/dynamic_masks.h): "dataset", the dataset's instance masks
  // when it has them; "detector", the boxes of the 2D detector `detector` with ByteTrack identities;
  // "ignore", class-agnostic motion segmentation from the flow, depth and camera motion (the dataset's
  // masks are ignored); "none", nowhere (the plain static-scene VO). Their pixels are left out of the camera
  // pose and the static map, and they are the object stage's instances.
  std::string masks = "dataset";
  std::string detector = "yolox_nano";        // masks = detector: one of perception::DetectorNames()
  float detector_score_threshold = 0.3f;      // masks = detector
  std::string detections;                     // masks = detector, detector = file: the detections file
  ClassAgnosticOptions class_agnostic;        // masks = ignore, and the static-instance test
  StaticInstanceOptions static_instances;     // masks = dataset or detector
  // EXPERIMENTAL, off by default: estimate a 3D trajectory, velocity and cuboid for every instance of the
  // masks; vo frontend only. With metric depth (RGB-D, or rectified stereo through SGBM disparities) from
  // the instance's points; monocular from its 2D box, class size prior and the ground plane at
  // monocular_objects.camera_height_m (tracking/monocular_objects.h). Measured on synthetic sequences
  // (docs/RESULTS.md): meets the object targets on indoor RGB-D, not on driving (SGBM depth at range).
  bool objects = false;
  tracking::MonocularObjectOptions monocular_objects;
  // With objects: the joint camera-object window bundle adjustment (pipeline/object_backend.h); the camera
  // trajectory and the object poses written are then its refined ones.
  ObjectBackendOptions backend;
  // A global bundle adjustment over all keyframes when the run ends (pipeline/keyframe_graph.h); the
  // written trajectory, object poses and static map are then its refined ones.
  GlobalBaOptions global_ba;
  odometry::OdometryOptions odometry;

  Status Validate() const;
};

// The frontends PipelineOptions::frontend accepts.
const std::vector<std::string>& FrontendNames();

// Reads a configuration file (config/<dataset>/dynoflow.yaml; empty path: none, the in-class defaults) with
// a `pipeline` section (frontend) and an `odometry` section, both optional, then applies `overrides`
// ("odometry.tracker.mode=klt", as if the file had the key). Unknown sections or keys and invalid options
// are InputErrors naming the file (or "command line") and key.
PipelineOptions LoadPipelineOptions(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
// Writes every option in the layout LoadPipelineOptions reads.
void SavePipelineOptions(const std::filesystem::path& file, const PipelineOptions& options);

struct FrameResult {
  FrameId id;
  TimeNs t_ns = 0;
  geometry::SE3d T_w_c;  // left camera in the world (the first frame's camera unless ground truth says else)
  bool pose_valid = false;
  bool keyframe = false;
  int num_objects = 0;  // confirmed objects estimated in this frame
};

// Per-frame camera tracker behind the pipeline.
class Frontend {
 public:
  virtual ~Frontend() = default;
  virtual std::string Name() const = 0;
  // `dynamic_mask` (optional, CV_8U or CV_32S of the left image's size): pixels that may move, left out of
  // the pose and the map.
  virtual FrameResult Track(const io::FrameInput& frame, const cv::Mat& dynamic_mask, TimingStats& timings) = 0;
  // Statistics over the frames so far, for summary.json (e.g. point tracks, keyframes).
  virtual nlohmann::json Stats() const;
  // The point tracks from the previous to the last frame (previous and current pixel per track id).
  virtual std::vector<tracking::PixelTrack> LastTracks() const { return {}; }
  // The dense flow from the previous to the last frame and back (CV_32FC2), empty when the tracker has none.
  virtual cv::Mat LastFlow() const { return {}; }
  virtual cv::Mat LastBackwardFlow() const { return {}; }
  // The static landmarks the last pose rests on.
  virtual std::vector<odometry::StaticObservation> LastStaticObservations() const { return {}; }
  // The last frame's observations of landmarks when it was a keyframe (its own new landmarks included).
  virtual std::vector<odometry::StaticObservation> LastKeyframeObservations() const { return {}; }
  // How the optimiser sees a frame and the right-cx offset (none: no such model).
  virtual std::optional<odometry::BundleSetup> GlobalBundleSetup() const { return std::nullopt; }
  // The static landmarks the tracker keeps now (world frame).
  virtual std::vector<std::pair<LandmarkId, Eigen::Vector3d>> StaticMap() const { return {}; }
};

class ObjectStage;

// Creates the tracker named by options.frontend for a sequence; InputError on an unknown name or when the
// sequence lacks what the tracker needs.
std::unique_ptr<Frontend> CreateFrontend(const PipelineOptions& options, const io::SequenceInfo& info);

class Pipeline {
 public:
  Pipeline(const io::SequenceInfo& info, const PipelineOptions& options);
  ~Pipeline();
  FrameResult Process(const io::FrameInput& frame);
  const TimingStats& Timings() const { return timings_; }
  const PipelineOptions& options() const { return options_; }
  std::string FrontendName() const { return frontend_->Name(); }
  nlohmann::json FrontendStats() const;
  // The dynamic-mask source's counters (null with masks = none).
  nlohmann::json MaskStats() const;
  // The object stage; nullptr when options.objects is off or the frontend is not vo.
  const ObjectStage* Objects() const { return objects_.get(); }
  ObjectStage* MutableObjects() { return objects_.get(); }
  // Every static landmark seen at a keyframe, with its latest position (points on masked objects never
  // become landmarks), ordered by id.
  std::vector<Eigen::Vector3d> StaticMap() const;
  // With global_ba.enabled: the global bundle adjustment over the keyframes so far, whose refined landmarks
  // replace the static map's; nullopt otherwise.
  std::optional<GlobalRefinement> RefineGlobally();

 private:
  io::SequenceInfo info_;
  PipelineOptions options_;
  std::unique_ptr<Frontend> frontend_;
  std::unique_ptr<MaskSource> masks_;
  std::unique_ptr<ObjectStage> objects_;
  std::map<LandmarkId, Eigen::Vector3d> static_map_;
  std::optional<KeyframeGraph> graph_;
  TimingStats timings_;
};

struct RunOptions {
  std::filesystem::path out_dir;
  int max_frames = -1;  // < 0: all
  // Called after each frame with (frames done, total).
  std::function<void(size_t, size_t)> progress;
};

struct RunSummary {
  size_t frames = 0;
  size_t valid_poses = 0;
  double wall_s = 0.0;
  std::vector<std::string> warnings;
  std::vector<std::string> written;  // output files, relative to out_dir
  std::string frontend;              // name of the tracker that ran
  size_t objects = 0;                // objects with a trajectory
  size_t static_points = 0;          // points in static_map.ply
  TimingStats timings;               // per stage, including "load"
};

// Runs the pipeline over `dataset` and writes into options.out_dir: camera_trajectory.tum,
// camera_trajectory.kitti (left camera; for EuRoC the body frame, T_w_b = T_w_c T_c_b, like its ground
// truth), gt_camera_trajectory.tum (the dataset's ground truth for the same frames and frame, when it has
// one), config.yaml (effective options, every key), summary.json (counts, frontend statistics, per-stage
// timings, warnings) and, with the vo frontend, static_map.ply (static landmarks) and, with the object stage,
// object_trajectories.csv and objects.txt (KITTI tracking labels). Frames without a pose are left out of the
// trajectories and counted in a warning.
// An InputError in a frame (missing or corrupt file) ends the run: the outputs of the frames before it are
// written (summary.json names the error under "error" and in its warnings), then RunStopped is raised with
// the error's message. An InputError before the first frame (options that do not fit the sequence) is
// raised before anything is written.
RunSummary RunSequence(const io::Dataset& dataset, const PipelineOptions& options, const RunOptions& run);

// The InputError of a frame that ended RunSequence, raised after the outputs of the frames before it.
class RunStopped : public InputError {
 public:
  RunStopped(const std::string& message, size_t frames_written)
      : InputError(message), frames_written_(frames_written) {}
  size_t frames_written() const { return frames_written_; }

 private:
  size_t frames_written_ = 0;
};

}  // namespace dynoflow::pipeline
