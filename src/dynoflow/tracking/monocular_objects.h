#pragma once
// Objects from a single camera, in the spirit of CubeSLAM: without depth, each instance's 2D box (the
// bounding box of its mask) and its class size prior place a cuboid standing on the ground
// (FitCuboidMonocular), at a known camera height. Monocular odometry has no metric scale, so the cuboid is
// brought into the odometry's units by the metres per unit that the ground plane gives: the camera's height
// above the landmarks on the ground, in odometry units, against the metric camera height
// (EstimateCameraHeight; the estimator keeps a running median). Identities are the instance ids (the
// dataset's, or ByteTrack's on detections); a motion filter per object gives its velocity.
//
// The cuboid yaw of one box is weak (FitCuboidMonocular: a pixel of edge noise moves it 10 degrees or
// more), so once an object has moved far enough on the ground its heading fixes the yaw.

#include <deque>
#include <map>
#include <optional>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "dynoflow/common/status.h"
#include "dynoflow/common/time.h"
#include "dynoflow/geometry/camera.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/io/frame_input.h"
#include "dynoflow/tracking/cuboid.h"
#include "dynoflow/tracking/object_estimator.h"
#include "dynoflow/tracking/object_state.h"

namespace dynoflow::tracking {

// The height of the camera (at the origin of frame c) above the ground among `points_c`, in their units.
// Up to `max_planes` level planes are found one after another by RANSAC among the points below the camera
// (normal within `max_tilt_deg` of `up_c`; inliers within `inlier_ratio` of the points' median distance),
// each without the inliers of those before, while they keep `min_inliers` points and `min_support_ratio`
// of the first one's; the ground is the lowest (a table top or a seat may hold more points than the floor).
// Nullopt without one. Deterministic (fixed seed).
struct GroundHeightOptions {
  double max_tilt_deg = 10.0;
  double inlier_ratio = 0.01;
  int min_inliers = 15;
  double min_support_ratio = 0.3;
  int max_planes = 3;
  int iterations = 200;

  Status Validate() const;
};
std::optional<double> EstimateCameraHeight(const std::vector<Eigen::Vector3d>& points_c, const Eigen::Vector3d& up_c,
                                           const GroundHeightOptions& options = {});

struct MonocularObjectOptions {
  double camera_height_m = 1.65;         // above the ground (KITTI's)
  std::optional<Eigen::Vector3d> up_w;   // unit ground normal in the world; default: the first camera's -y
  int min_box_px = 12;                   // boxes narrower or lower are not fitted
  int scale_window = 30;                 // frames of the running median of the metres per unit
  double min_heading_displacement_m = 2.0;  // ground travel before the heading fixes the yaw
  int max_lost_frames = 10;              // frames without a box before an object is dropped
  MonocularCuboidOptions cuboid;
  GroundHeightOptions ground;
  ObjectMotionFilterOptions filter;

  Status Validate() const;
};

class MonocularObjectEstimator {
 public:
  MonocularObjectEstimator(const geometry::PinholeCamera& camera, const MonocularObjectOptions& options = {});

  // One frame: `instance_mask` CV_32S (0 = background), the classes of its instances (objects of unknown
  // class have no size prior and are skipped), the camera pose in odometry units, and `ground_points_c`:
  // static points in the camera frame (odometry units) for the scale. Returns the objects placed this
  // frame, poses and sizes in odometry units; none until the scale is known.
  std::vector<ObjectEstimate> Process(const cv::Mat& instance_mask,
                                      const std::unordered_map<int64_t, io::ObjectClass>& classes,
                                      const geometry::SE3d& T_w_c, TimeNs t_ns,
                                      const std::vector<Eigen::Vector3d>& ground_points_c);

  // Metres per odometry unit (the running median), once known.
  std::optional<double> MetresPerUnit() const;

 private:
  struct Track {
    ObjectMotionFilter filter;
    std::optional<Eigen::Vector3d> first_position_w;  // ground travel for the heading
    int lost_frames = 0;
    int frames = 0;
  };

  geometry::PinholeCamera camera_;
  MonocularObjectOptions options_;
  std::optional<Eigen::Vector3d> up_w_;
  std::deque<double> scales_;
  std::map<int64_t, Track> tracks_;
};

}  // namespace dynoflow::tracking
