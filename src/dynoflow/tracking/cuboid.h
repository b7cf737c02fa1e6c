#pragma once
// Object cuboids: projection into an image, a fit to 3D object points with a ground plane, and a monocular
// fit from a 2D box and a class size prior (CubeSLAM-style lite, seed 002 section 2.3).
//
// A cuboid has the object frame of io::ObjectGt: origin at the box centre, x along the length, y down along
// the height, z along the width, size = (length, width, height). Boxes are in the io::Detection convention:
// pixel i covers [i, i + 1), so a point projected at camera pixel coordinate u (centre of pixel 0 = 0) lies
// at u + 0.5 in box coordinates.

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "dynoflow/common/status.h"
#include "dynoflow/geometry/camera.h"
#include "dynoflow/geometry/se3.h"

namespace dynoflow::tracking {

struct Cuboid {
  geometry::SE3d T_x_o;  // pose in the frame x of the inputs (camera or world)
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // length, width, height (m)
};

// The corners in the object frame: corner i = (+-l/2, +-h/2, +-w/2) with the signs from bits 0, 1, 2 of i.
std::array<Eigen::Vector3d, 8> CuboidCorners(const Eigen::Vector3d& size_lwh);

// Bounding box of the projected corners of a cuboid at T_c_o; with clip, clipped to the image
// [0, width] x [0, height]. nullopt when a corner is less than min_depth_m in front of the camera or the
// clipped box is empty.
std::optional<cv::Rect2d> ProjectCuboid(const geometry::SE3d& T_c_o, const Eigen::Vector3d& size_lwh,
                                        const geometry::PinholeCamera& camera, bool clip = true,
                                        double min_depth_m = 0.1);

// The rotation R_x_g of the ground frame g of a frame x: y_g = -up (down), x_g = x's x axis projected onto
// the ground plane (x's z axis when x is nearly vertical), z_g = x_g x y_g. For a level camera (up = (0, -1,
// 0)) it is the identity, and a yaw about y_g is KITTI's rotation_y.
Eigen::Matrix3d GroundRotation(const Eigen::Vector3d& up_x);
// The rotation of an object with that yaw about the ground normal: R_x_o = R_x_g * Exp(yaw * e_y).
Eigen::Matrix3d GroundYawRotation(const Eigen::Vector3d& up_x, double yaw);

struct PointCuboidOptions {
  // Extents from the [percentile, 1 - percentile] quantiles of the points along each box axis, so that a few
  // outliers do not inflate the box.
  double percentile = 0.01;
  int min_points = 8;
  // Without a heading the yaw is the one whose rectangle edges the points lie closest to; distances below
  // this floor (about the depth noise) count as on the edge.
  double edge_closeness_floor_m = 0.02;
  // With per-point noise (FitCuboidToPoints' `noise`): the ground sides' ends are those of a uniform
  // distribution blurred by each point's noise along the side (its depth sigma along its ray, at least
  // min_noise_m) that explain the points best, with this share of outliers spread over their span.
  double min_noise_m = 0.02;
  double outlier_share = 0.05;
  int max_extent_points = 150;  // points (evenly over each side's sorted coordinates) in that estimate

  Status Validate() const;
};

// How a point was measured: its depth noise (standard deviation, m) along its unit viewing ray.
struct PointNoise {
  double sigma = 0.0;
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();
};

// A ground-aligned cuboid around 3D points of one object (frame x, metres), with `up_x` the unit ground
// normal pointing up in that frame. Yaw: along `heading_x` (e.g. the motion direction) when given, else the
// longer side of the ground rectangle whose edges the points projected on the ground lie closest to (L-shape
// fitting: seen from a corner, the points of the two seen faces form an L) (then x is chosen with a
// non-negative component along the ground frame's x axis: a box without heading is symmetric). The
// extents are the points' [percentile, 1 - percentile] quantiles; with `noise` (one per point, frame x),
// the ground sides' ends are estimated through the noise instead (BlurredUniformEnds), so that noisy depth
// neither pushes a face seen head-on towards the camera by its noise nor stretches a side. Fails with
// fewer than min_points points or a heading along the normal.
Expected<Cuboid> FitCuboidToPoints(const std::vector<Eigen::Vector3d>& points_x, const Eigen::Vector3d& up_x,
                                   const std::optional<Eigen::Vector3d>& heading_x = std::nullopt,
                                   const PointCuboidOptions& options = {},
                                   const std::vector<PointNoise>* noise = nullptr);

// The ends [a, b] of a uniform distribution that, blurred by Gaussian noise of standard deviation sigma[i] > 0
// for value x[i] and mixed with a share `outlier_share` of outliers uniform over the values' span, makes
// the values most likely (maximum likelihood; golden-section searches of each end in turn). A face seen
// head-on (every value at one place) gives ends about that place, where quantiles lie ~2 sigma out (the
// likelihood hardly tells a width below the noise from none: the ends scatter about the face by up to
// about the noise); a side seen along its length gives its ends, less the noise. A face at one end of a
// side, with most of the values, draws both ends in to itself (the side's values read as outliers): the
// side comes out short.
// At most max_points values are used, evenly over the sorted order of every k-th value (at most 4
// max_points of them).
std::pair<double, double> BlurredUniformEnds(const std::vector<double>& x, const std::vector<double>& sigma,
                                             double outlier_share, int max_points);

// The ground in the camera frame: the plane up_c . p = -camera_height_m.
struct GroundPlane {
  Eigen::Vector3d up_c{0.0, -1.0, 0.0};  // unit normal pointing up (away from the ground)
  double camera_height_m = 1.65;         // KITTI's camera height

  Status Validate() const;
};

struct MonocularCuboidOptions {
  double yaw_step_deg = 5.0;  // grid of the yaw search over [0, 180) deg (a cuboid is symmetric under 180 deg)
  int max_iterations = 30;    // Gauss-Newton iterations per fit
  // Box edges within this distance of the image border are taken as truncated and not fitted.
  double border_px = 1.0;

  Status Validate() const;
};

struct MonocularCuboid {
  Cuboid cuboid;          // T_c_o, size = the prior
  double yaw = 0.0;       // about the ground normal in the ground frame, in [-pi, pi) (KITTI ry when level)
  double rms_px = 0.0;    // RMS of the fitted box edge residuals
  int fitted_edges = 0;   // box edges not truncated by the image border
};

// Places a cuboid of size `size_lwh` (a class prior) standing on the ground so that its projection fits the
// 2D `box`: its bottom centre lies on the ground, starting on the ground ray through the box's bottom centre
// at the distance where the projected height matches the box height, then refined by Gauss-Newton on the
// four box edges (left, top, right, bottom). With `yaw`, the yaw is fixed; without, it is searched on a grid
// and refined to fit the box width. Four box edges constrain the yaw weakly: it is ambiguous up to a mirror
// about the viewing ray, and a pixel of edge noise moves it by 10 deg or more (CubeSLAM adds image edges and
// vanishing points for it); pass the yaw (e.g. the motion direction) when it is known. Fails when the box bottom lies above the horizon or fewer box edges
// than unknowns are untruncated.
Expected<MonocularCuboid> FitCuboidMonocular(const cv::Rect2d& box, const Eigen::Vector3d& size_lwh,
                                             const geometry::PinholeCamera& camera, const GroundPlane& ground,
                                             std::optional<double> yaw = std::nullopt,
                                             const MonocularCuboidOptions& options = {});

}  // namespace dynoflow::tracking
