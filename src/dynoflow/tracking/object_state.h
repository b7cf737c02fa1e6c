#pragma once
// The 3D state of a tracked object and the motion filter that smooths its pose and gives its velocity.
//
// Object frame (as io::ObjectGt): origin at the 3D box centre, x along the length (heading), y down along the
// height, z along the width; size = (length, width, height) in metres. T_w_o maps object points into the
// world: p_w = T_w_o * p_o.

#include <vector>

#include <Eigen/Core>

#include "dynoflow/common/ids.h"
#include "dynoflow/common/status.h"
#include "dynoflow/common/time.h"
#include "dynoflow/geometry/se3.h"
#include "dynoflow/io/frame_input.h"

namespace dynoflow::tracking {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;

struct ObjectState {
  ObjectId id;
  io::ObjectClass cls = io::ObjectClass::kUnknown;
  TimeNs t_ns = 0;
  geometry::SE3d T_w_o;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();      // velocity of the box centre in the world (m/s)
  Eigen::Vector3d omega_w = Eigen::Vector3d::Zero();  // angular velocity in the world (rad/s)
  Eigen::Vector3d size = Eigen::Vector3d::Zero();     // length, width, height (m)
  std::vector<Eigen::Vector3d> points_o;              // the object's points in its own frame (m)
};

// The state moved to time t under constant velocity: T_w_o(t) = T_w_o * Exp([v_o; w_o] (t - t_ns)) with the
// body-frame twist v_o = R_w_o^T v_w, w_o = R_w_o^T omega_w (a screw motion: constant speed and yaw rate
// drive a circle). Velocities stay the same in the body frame.
ObjectState Extrapolate(const ObjectState& state, TimeNs t_ns);

struct ObjectMotionFilterOptions {
  // Measurement noise of a pose (standard deviations, body frame: T_meas = T_true * Exp(n)).
  double pose_sigma_m = 0.1;
  double pose_sigma_rad = 0.02;
  // Process noise: white linear and angular acceleration (standard deviation densities, body frame).
  double linear_accel_sigma = 2.0;   // m/s^2 / sqrt(Hz)
  double angular_accel_sigma = 0.5;  // rad/s^2 / sqrt(Hz)
  // Prior on the velocities when the filter starts (at rest).
  double initial_linear_velocity_sigma = 10.0;   // m/s
  double initial_angular_velocity_sigma = 1.0;   // rad/s

  Status Validate() const;
};

// Constant-velocity motion on SE(3): an error-state Kalman filter over the pose T_w_o and the body twist
// xi_o = [v_o; w_o] (twelve dimensions: the pose error on the right, T = T_hat * Exp(delta), then the twist
// error). Prediction: T(t + dt) = T(t) * Exp(xi_o dt); a measurement is a full pose.
class ObjectMotionFilter {
 public:
  explicit ObjectMotionFilter(const ObjectMotionFilterOptions& options = {});

  bool initialized() const { return initialized_; }
  // Starts at a pose, at rest, with the options' velocity prior.
  void Initialize(const geometry::SE3d& T_w_o, TimeNs t_ns);
  // Propagates to t >= the filter's time.
  void Predict(TimeNs t_ns);
  // Predicts to t, then fuses a measured pose (Initialize when not initialized). The second form takes the
  // measurement covariance of [rho; phi] in the body frame.
  void Update(const geometry::SE3d& T_w_o_measured, TimeNs t_ns);
  void Update(const geometry::SE3d& T_w_o_measured, TimeNs t_ns, const Matrix6d& covariance);
  // The pose at t >= the filter's time, without changing the filter.
  geometry::SE3d PredictPose(TimeNs t_ns) const;
  // Squared Mahalanobis norm of a measured pose at t against the prediction (chi-square with 6 dof for a
  // measurement that fits the model; the options' measurement noise), without changing the filter. 0 before
  // Initialize.
  double InnovationChi2(const geometry::SE3d& T_w_o_measured, TimeNs t_ns) const;

  TimeNs t_ns() const { return t_ns_; }
  const geometry::SE3d& T_w_o() const { return T_w_o_; }
  const Vector6d& twist_o() const { return xi_o_; }
  Eigen::Vector3d LinearVelocityWorld() const;   // of the box centre, m/s
  Eigen::Vector3d AngularVelocityWorld() const;  // rad/s
  const Matrix12d& covariance() const { return P_; }
  // Writes t_ns, T_w_o, v_w and omega_w into `state`.
  void WriteTo(ObjectState* state) const;

 private:
  Matrix6d MeasurementCovariance() const;  // of the options' pose sigmas

  ObjectMotionFilterOptions options_;
  bool initialized_ = false;
  TimeNs t_ns_ = 0;
  geometry::SE3d T_w_o_;
  Vector6d xi_o_ = Vector6d::Zero();
  Matrix12d P_ = Matrix12d::Identity();
};

}  // namespace dynoflow::tracking
