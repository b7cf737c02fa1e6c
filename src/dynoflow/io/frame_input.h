#pragma once
// FrameInput: one frame of any dataset, the one struct everything downstream reads. SequenceInfo: what a
// dataset is (sensors, calibration, available ground truth).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "dynoflow/common/ids.h"
#include "dynoflow/common/time.h"
#include "dynoflow/geometry/camera.h"
#include "dynoflow/geometry/se3.h"

namespace dynoflow::io {

// One IMU reading in the IMU (body) frame: angular rate rad/s, specific force m/s^2.
struct ImuSample {
  TimeNs t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

// Object classes dynoflow distinguishes. Names as in KITTI tracking, lower case.
enum class ObjectClass { kCar, kVan, kTruck, kBus, kPedestrian, kCyclist, kMotorcycle, kTram, kMisc, kUnknown };
std::string ToString(ObjectClass c);
// Four-wheeled (or larger) road vehicles: car, van, truck, bus, tram. They move along their heading and
// turn slowly.
bool IsVehicle(ObjectClass c);
// Case-insensitive; KITTI names ("Car", "Pedestrian", "Person_sitting", "DontCare" -> kUnknown) and synth
// names. Unknown names map to kUnknown.
ObjectClass ObjectClassFromString(const std::string& name);

// A 2D detection in the left image: pixel box [x1, x2) x [y1, y2).
struct Detection {
  ObjectClass cls = ObjectClass::kUnknown;
  float score = 1.0f;
  cv::Rect2d box;
  int64_t track_id = -1;  // ground-truth or file-provided identity; -1 = none
};

// Ground-truth state of one object at one frame. The object frame has its origin at the 3D box centre,
// x along the length (heading), y down along the height, z along the width (KITTI's convention at ry = 0).
struct ObjectGt {
  ObjectId id;
  ObjectClass cls = ObjectClass::kUnknown;
  bool moving = false;                 // moves in the world at this frame
  std::optional<geometry::SE3d> T_w_o;  // absent when the dataset has no 3D pose (e.g. no camera poses)
  geometry::SE3d T_c_o;                // pose in the left camera of this frame
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // length, width, height (metres)
  cv::Rect2d box2d;                    // in the left image; empty when unknown
  double truncation = 0.0;             // KITTI truncation in [0, 1]
  int occlusion = 0;                   // KITTI occlusion 0..3
};

struct FrameInput {
  FrameId id;         // 0-based index in the sequence
  TimeNs t_ns = 0;
  cv::Mat left;       // 8-bit grey or BGR (the rgb image for RGB-D)
  cv::Mat right;      // right image, empty without stereo (rectified or not: see SequenceInfo::stereo)
  cv::Mat depth;      // CV_32F metres registered to left, 0 = invalid; empty without depth
  std::vector<ImuSample> imu;  // samples with t in (t_prev, t], in time order; empty without IMU
  std::optional<geometry::SE3d> T_w_c_gt;  // left camera pose
  cv::Mat flow_fw;    // CV_32FC2 precomputed forward flow to the next frame (u, v) px; empty if none
  cv::Mat flow_bw;    // CV_32FC2 backward flow to the previous frame; empty if none
  cv::Mat instance_mask;  // CV_32S, 0 = background, k > 0 = object id; empty if none
  std::vector<Detection> detections;
  std::vector<ObjectGt> objects_gt;
};

// Noise densities of an IMU (continuous time), as in Kalibr / EuRoC sensor.yaml.
struct ImuNoise {
  double gyro_noise_density = 0.0;      // rad/s/sqrt(Hz)
  double gyro_random_walk = 0.0;        // rad/s^2/sqrt(Hz)
  double accel_noise_density = 0.0;     // m/s^2/sqrt(Hz)
  double accel_random_walk = 0.0;       // m/s^3/sqrt(Hz)
  double rate_hz = 0.0;
};

struct SequenceInfo {
  std::string dataset_type;  // kitti_odometry, kitti_tracking, tum, euroc, vkitti2, dynoflow
  std::filesystem::path path;
  size_t num_frames = 0;
  geometry::PinholeCamera left;          // intrinsics of the left (or only) camera
  std::optional<geometry::StereoRig> stereo;
  std::optional<double> depth_scale;     // raw depth / depth_scale = metres; set when depth is present
  bool has_imu = false;
  ImuNoise imu_noise;
  geometry::SE3d T_b_c;                  // left camera in the body (IMU) frame; identity without IMU
  bool has_gt_poses = false;
  bool has_gt_objects = false;
  bool has_masks = false;
  bool has_flow = false;
  bool has_detections = false;
  TimeNs t_begin_ns = 0;
  TimeNs t_end_ns = 0;

  bool has_stereo() const { return stereo.has_value(); }
  bool has_depth() const { return depth_scale.has_value(); }
  double duration_s() const { return NsToSeconds(t_end_ns - t_begin_ns); }
};

}  // namespace dynoflow::io
