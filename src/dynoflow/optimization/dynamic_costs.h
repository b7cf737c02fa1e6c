#pragma once
// Cost functors for the dynamic-object part of a joint camera-object bundle adjustment (DynoSAM, VDO-SLAM
// style); Ceres autodiff, in the conventions of cost_functions.h.
//
// Parameter blocks: camera poses T_w_c and object poses T_w_o in the 7-double layout of geometry/manifold.h
// ([qx qy qz qw tx ty tz], used with geometry::SE3Manifold); points are 3 doubles in metres, p_w in the world
// or p_o in an object frame. An object frame has its origin at the object's 3D box centre, x along the
// length (heading), y down along the height, z along the width (io::ObjectGt's object frame), so a point
// of the object is seen by camera c at p_c = T_w_c^-1 * T_w_o * p_o.
// Every residual is whitened: predicted minus measured, divided by the measurement's sigma (pixels for image
// measurements, metres for depth, rad / m for motion priors), so a residual of 1 is one standard deviation.

#include <array>
#include <utility>

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

#include "dynoflow/common/check.h"
#include "dynoflow/geometry/manifold.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/optimization/cost_functions.h"

namespace dynoflow::optimization {

namespace internal {

// The world point p_w = T_w_o * p_o of an object point.
template <typename T>
geometry::Vector3<T> ObjectToWorld(const T* pose_w_o, const T* p_o) {
  return geometry::SE3FromParams(pose_w_o) * geometry::Vector3<T>(p_o[0], p_o[1], p_o[2]);
}

// The camera point p_c = T_w_c^-1 * T_w_o * p_o of an object point.
template <typename T>
geometry::Vector3<T> ObjectToCamera(const T* pose_w_c, const T* pose_w_o, const T* p_o) {
  const geometry::Vector3<T> p_w = ObjectToWorld(pose_w_o, p_o);
  return WorldToCamera(pose_w_c, p_w.data());
}

// Divides residual[0..n-1] by sigma.
template <typename T>
void Whiten(int n, double sigma, T* residual) {
  const T inv_sigma = T(1.0 / sigma);
  for (int k = 0; k < n; ++k) residual[k] *= inv_sigma;
}

// Writes the se(3) tangent vector xi = [rho; phi] into residual[0..5], the translation part divided by
// sigma_trans_m and the rotation part by sigma_rot_rad.
template <typename T>
void WhitenTangent(const geometry::Vector6<T>& xi, double sigma_rot_rad, double sigma_trans_m, T* residual) {
  for (int k = 0; k < 3; ++k) {
    residual[k] = xi[k] / T(sigma_trans_m);
    residual[3 + k] = xi[3 + k] / T(sigma_rot_rad);
  }
}

}  // namespace internal

// Any functor of cost_functions.h on blocks (T_w_c, p_w) applied to a point of a moving object: blocks
// (T_w_c, T_w_o, p_o), the functor evaluated at p_w = T_w_o * p_o and its residual divided by sigma (in the
// functor's units; 1 when the functor already whitens, as PointToPlaneError does). E.g.
// ObjectPointError<StereoReprojectionError> for a general (unrectified) stereo rig.
template <typename StaticFunctor>
class ObjectPointError {
 public:
  static constexpr int kResiduals = StaticFunctor::kResiduals;

  explicit ObjectPointError(StaticFunctor functor, double sigma = 1.0) : functor_(std::move(functor)), sigma_(sigma) {
    DYNOFLOW_CHECK_GT(sigma_, 0.0);
  }

  template <typename T>
  bool operator()(const T* pose_w_c, const T* pose_w_o, const T* p_o, T* residual) const {
    const geometry::Vector3<T> p_w = internal::ObjectToWorld(pose_w_o, p_o);
    if (!functor_(pose_w_c, p_w.data(), residual)) return false;
    internal::Whiten(kResiduals, sigma_, residual);
    return true;
  }

  static ceres::CostFunction* Create(StaticFunctor functor, double sigma = 1.0) {
    return new ceres::AutoDiffCostFunction<ObjectPointError, kResiduals, geometry::kSE3ParamSize,
                                           geometry::kSE3ParamSize, kPointParamSize>(
        new ObjectPointError(std::move(functor), sigma));
  }

 private:
  StaticFunctor functor_;
  double sigma_;
};

// Monocular reprojection of an object point: blocks (T_w_c, T_w_o, p_o), observation (u, v) in undistorted
// pixels, residual (du, dv) / sigma_px. Evaluation fails behind the camera.
struct DynamicReprojectionError : ObjectPointError<ReprojectionError> {
  DynamicReprojectionError(const Intrinsics& K, const Eigen::Vector2d& uv, double sigma_px = 1.0)
      : ObjectPointError(ReprojectionError(K, uv), sigma_px) {}

  static ceres::CostFunction* Create(const Intrinsics& K, const Eigen::Vector2d& uv, double sigma_px = 1.0) {
    return new ceres::AutoDiffCostFunction<DynamicReprojectionError, kResiduals, geometry::kSE3ParamSize,
                                           geometry::kSE3ParamSize, kPointParamSize>(
        new DynamicReprojectionError(K, uv, sigma_px));
  }
};

// Rectified stereo reprojection of an object point (right camera at (baseline, 0, 0) in the left frame, as
// RectifiedStereoReprojectionError): blocks (T_w_c, T_w_o, p_o), observation (u_l, v_l, u_r), residual
// (du_l, dv_l, du_r) / sigma_px. RGB-D enters as virtual stereo (CameraModel::VirtualStereo).
struct RectifiedStereoDynamicReprojectionError : ObjectPointError<RectifiedStereoReprojectionError> {
  RectifiedStereoDynamicReprojectionError(const Intrinsics& K_left, const Intrinsics& K_right, double baseline_m,
                                          const Eigen::Vector3d& uvu, double sigma_px = 1.0)
      : ObjectPointError(RectifiedStereoReprojectionError(K_left, K_right, baseline_m, uvu), sigma_px) {}

  static ceres::CostFunction* Create(const Intrinsics& K_left, const Intrinsics& K_right, double baseline_m,
                                     const Eigen::Vector3d& uvu, double sigma_px = 1.0) {
    return new ceres::AutoDiffCostFunction<RectifiedStereoDynamicReprojectionError, kResiduals,
                                           geometry::kSE3ParamSize, geometry::kSE3ParamSize, kPointParamSize>(
        new RectifiedStereoDynamicReprojectionError(K_left, K_right, baseline_m, uvu, sigma_px));
  }
};

// Point-to-plane ICP term of RGB-D (DynoSAM): the landmark p_w, seen in camera c at p_c = T_w_c^-1 * p_w,
// should lie on the plane through the measured point q_c (metres, camera frame, back-projected from the
// depth image) with unit surface normal n_c (camera frame). Blocks (T_w_c, p_w); one residual, the signed
// distance n_c . (p_c - q_c) / sigma_m. It constrains only the direction of the normal, so a cloud of such
// terms needs surfaces of more than one orientation to fix a pose.
struct PointToPlaneError {
  static constexpr int kResiduals = 1;
  PointToPlaneError(const Eigen::Vector3d& q_c, const Eigen::Vector3d& n_c, double sigma_m)
      : q_c_(q_c), n_c_(n_c), sigma_m_(sigma_m) {
    DYNOFLOW_CHECK_GT(sigma_m_, 0.0);
  }

  template <typename T>
  bool operator()(const T* pose_w_c, const T* p_w, T* residual) const {
    const geometry::Vector3<T> p_c = internal::WorldToCamera(pose_w_c, p_w);
    residual[0] = n_c_.cast<T>().dot(p_c - q_c_.cast<T>()) / T(sigma_m_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& q_c, const Eigen::Vector3d& n_c, double sigma_m) {
    return new ceres::AutoDiffCostFunction<PointToPlaneError, kResiduals, geometry::kSE3ParamSize,
                                           kPointParamSize>(new PointToPlaneError(q_c, n_c, sigma_m));
  }

 private:
  Eigen::Vector3d q_c_;
  Eigen::Vector3d n_c_;
  double sigma_m_;
};

// The point-to-plane term for an object point: blocks (T_w_c, T_w_o, p_o), residual n_c . (p_c - q_c) /
// sigma_m with p_c = T_w_c^-1 * T_w_o * p_o.
struct DynamicPointToPlaneError : ObjectPointError<PointToPlaneError> {
  DynamicPointToPlaneError(const Eigen::Vector3d& q_c, const Eigen::Vector3d& n_c, double sigma_m)
      : ObjectPointError(PointToPlaneError(q_c, n_c, sigma_m)) {}

  static ceres::CostFunction* Create(const Eigen::Vector3d& q_c, const Eigen::Vector3d& n_c, double sigma_m) {
    return new ceres::AutoDiffCostFunction<DynamicPointToPlaneError, kResiduals, geometry::kSE3ParamSize,
                                           geometry::kSE3ParamSize, kPointParamSize>(
        new DynamicPointToPlaneError(q_c, n_c, sigma_m));
  }
};

// Smooth-motion prior on one object over three frames k-1, k, k+1 with equal time steps: blocks (T_w_o at
// k-1, k, k+1). With the body-frame motions H_a = T_{k-1}^-1 T_k and H_b = T_k^-1 T_{k+1} (the motion of the
// object expressed in its own frame, T_{o_{k-1} o_k}), the residual is the change of motion
// Log(H_a^-1 H_b) = [rho; phi] (se3.h order: residual[0..2] the translation-like part / sigma_trans_m,
// residual[3..5] the rotation / sigma_rot_rad). Zero for an object moving at constant linear and angular
// velocity in its own frame (e.g. a car on a circular arc at constant speed).
struct ObjectConstantVelocityError {
  static constexpr int kResiduals = 6;
  ObjectConstantVelocityError(double sigma_rot_rad, double sigma_trans_m)
      : sigma_rot_rad_(sigma_rot_rad), sigma_trans_m_(sigma_trans_m) {
    DYNOFLOW_CHECK_GT(sigma_rot_rad_, 0.0);
    DYNOFLOW_CHECK_GT(sigma_trans_m_, 0.0);
  }

  template <typename T>
  bool operator()(const T* pose_w_o_prev, const T* pose_w_o, const T* pose_w_o_next, T* residual) const {
    const geometry::SE3<T> T_w_prev = geometry::SE3FromParams(pose_w_o_prev);
    const geometry::SE3<T> T_w_cur = geometry::SE3FromParams(pose_w_o);
    const geometry::SE3<T> T_w_next = geometry::SE3FromParams(pose_w_o_next);
    const geometry::SE3<T> H_a = T_w_prev.inverse() * T_w_cur;
    const geometry::SE3<T> H_b = T_w_cur.inverse() * T_w_next;
    internal::WhitenTangent<T>((H_a.inverse() * H_b).Log(), sigma_rot_rad_, sigma_trans_m_, residual);
    return true;
  }

  static ceres::CostFunction* Create(double sigma_rot_rad, double sigma_trans_m) {
    return new ceres::AutoDiffCostFunction<ObjectConstantVelocityError, kResiduals, geometry::kSE3ParamSize,
                                           geometry::kSE3ParamSize, geometry::kSE3ParamSize>(
        new ObjectConstantVelocityError(sigma_rot_rad, sigma_trans_m));
  }

 private:
  double sigma_rot_rad_;
  double sigma_trans_m_;
};

// Motion prior between two poses of one object, e.g. at the edge of a sliding window where the frame before
// is gone: blocks (T_w_o at a, T_w_o at b), an expected body-frame motion H_a_b = T_{o_a o_b} (e.g. the last
// window's estimate), residual Log(H_a_b^-1 (T_a^-1 T_b)) = [rho; phi] whitened as in
// ObjectConstantVelocityError.
struct ObjectMotionPriorError {
  static constexpr int kResiduals = 6;
  ObjectMotionPriorError(const geometry::SE3d& H_a_b, double sigma_rot_rad, double sigma_trans_m)
      : H_b_a_(H_a_b.inverse()), sigma_rot_rad_(sigma_rot_rad), sigma_trans_m_(sigma_trans_m) {
    DYNOFLOW_CHECK_GT(sigma_rot_rad_, 0.0);
    DYNOFLOW_CHECK_GT(sigma_trans_m_, 0.0);
  }

  template <typename T>
  bool operator()(const T* pose_w_o_a, const T* pose_w_o_b, T* residual) const {
    const geometry::SE3<T> H = geometry::SE3FromParams(pose_w_o_a).inverse() * geometry::SE3FromParams(pose_w_o_b);
    internal::WhitenTangent<T>((H_b_a_.cast<T>() * H).Log(), sigma_rot_rad_, sigma_trans_m_, residual);
    return true;
  }

  static ceres::CostFunction* Create(const geometry::SE3d& H_a_b, double sigma_rot_rad, double sigma_trans_m) {
    return new ceres::AutoDiffCostFunction<ObjectMotionPriorError, kResiduals, geometry::kSE3ParamSize,
                                           geometry::kSE3ParamSize>(
        new ObjectMotionPriorError(H_a_b, sigma_rot_rad, sigma_trans_m));
  }

 private:
  geometry::SE3d H_b_a_;
  double sigma_rot_rad_;
  double sigma_trans_m_;
};

// Extent of an object's 3D box along the axes of its object frame (metres): x the length, y (down) the
// height, z the width; the box is centred on the frame's origin. Beware that io::ObjectGt::size lists
// (length, width, height), another order.
struct CuboidSize {
  double length = 0.0;  // along x
  double height = 0.0;  // along y
  double width = 0.0;   // along z
};

// 2D detection box against the projected 3D cuboid: blocks (T_w_c, T_w_o); constants the cuboid size, the
// intrinsics and the measured box (x1, y1, x2, y2) in undistorted pixels (x1 < x2, y1 < y2), and the cuboid's
// pose T_o_box in the object frame (identity: centred on it, along its axes; else e.g. a box that sits in a
// body frame fixed to the object). The 8 corners (+-length/2, +-height/2, +-width/2) of the cuboid, moved by
// T_o_box into the object frame, are projected into camera c; the residual is their
// bounding box (u_min, v_min, u_max, v_max) minus the measured one, / sigma_px (4 residuals). Evaluation fails
// when a corner is behind the camera. The residual is piecewise smooth: which corner is extreme changes
// with the pose.
struct CuboidBoxError {
  static constexpr int kResiduals = 4;
  CuboidBoxError(const CuboidSize& size, const Intrinsics& K, const Eigen::Vector4d& box, double sigma_px,
                 const geometry::SE3d& T_o_box = geometry::SE3d())
      : K_(K), box_(box), sigma_px_(sigma_px) {
    DYNOFLOW_CHECK_GT(sigma_px_, 0.0);
    const Eigen::Vector3d half(size.length / 2.0, size.height / 2.0, size.width / 2.0);
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d c((corner & 1) ? half.x() : -half.x(), (corner & 2) ? half.y() : -half.y(),
                              (corner & 4) ? half.z() : -half.z());
      corners_o_[corner] = T_o_box * c;
    }
  }

  template <typename T>
  bool operator()(const T* pose_w_c, const T* pose_w_o, T* residual) const {
    T extremes[4] = {T(0), T(0), T(0), T(0)};  // u_min, v_min, u_max, v_max
    for (int corner = 0; corner < 8; ++corner) {
      const T p_o[3] = {T(corners_o_[corner].x()), T(corners_o_[corner].y()), T(corners_o_[corner].z())};
      // The projection itself: the reprojection residual against (0, 0).
      T uv[2];
      if (!internal::ProjectResidual(K_, internal::ObjectToCamera(pose_w_c, pose_w_o, p_o), 0.0, 0.0, uv)) {
        return false;
      }
      for (int k = 0; k < 2; ++k) {
        if (corner == 0 || uv[k] < extremes[k]) extremes[k] = uv[k];
        if (corner == 0 || uv[k] > extremes[2 + k]) extremes[2 + k] = uv[k];
      }
    }
    for (int k = 0; k < 4; ++k) residual[k] = extremes[k] - T(box_[k]);
    internal::Whiten(kResiduals, sigma_px_, residual);
    return true;
  }

  static ceres::CostFunction* Create(const CuboidSize& size, const Intrinsics& K, const Eigen::Vector4d& box,
                                     double sigma_px, const geometry::SE3d& T_o_box = geometry::SE3d()) {
    return new ceres::AutoDiffCostFunction<CuboidBoxError, kResiduals, geometry::kSE3ParamSize,
                                           geometry::kSE3ParamSize>(
        new CuboidBoxError(size, K, box, sigma_px, T_o_box));
  }

 private:
  std::array<Eigen::Vector3d, 8> corners_o_;  // the cuboid's corners in the object frame
  Intrinsics K_;
  Eigen::Vector4d box_;
  double sigma_px_;
};

}  // namespace dynoflow::optimization
