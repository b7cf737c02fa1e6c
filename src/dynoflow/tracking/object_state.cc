#include "dynoflow/tracking/object_state.h"

#include <Eigen/Cholesky>

#include "dynoflow/common/check.h"

namespace dynoflow::tracking {
namespace {

using geometry::SE3d;

Vector6d BodyTwist(const ObjectState& s) {
  const Eigen::Matrix3d R_o_w = s.T_w_o.rotationMatrix().transpose();
  Vector6d xi;
  xi << R_o_w * s.v_w, R_o_w * s.omega_w;
  return xi;
}

}  // namespace

ObjectState Extrapolate(const ObjectState& state, TimeNs t_ns) {
  ObjectState out = state;
  const double dt = NsToSeconds(t_ns - state.t_ns);
  out.T_w_o = state.T_w_o * SE3d::Exp(BodyTwist(state) * dt);
  const Eigen::Matrix3d R = out.T_w_o.rotationMatrix() * state.T_w_o.rotationMatrix().transpose();
  out.v_w = R * state.v_w;
  out.omega_w = R * state.omega_w;
  out.t_ns = t_ns;
  return out;
}

Status ObjectMotionFilterOptions::Validate() const {
  if (!(pose_sigma_m > 0) || !(pose_sigma_rad > 0)) return Status::Error("pose sigmas must be > 0");
  if (!(linear_accel_sigma > 0) || !(angular_accel_sigma > 0)) {
    return Status::Error("acceleration sigmas must be > 0");
  }
  if (!(initial_linear_velocity_sigma > 0) || !(initial_angular_velocity_sigma > 0)) {
    return Status::Error("initial velocity sigmas must be > 0");
  }
  return Status::Ok();
}

ObjectMotionFilter::ObjectMotionFilter(const ObjectMotionFilterOptions& options) : options_(options) {
  const Status status = options_.Validate();
  DYNOFLOW_CHECK(status.ok()) << "invalid ObjectMotionFilterOptions: " << status.message();
}

void ObjectMotionFilter::Initialize(const SE3d& T_w_o, TimeNs t_ns) {
  initialized_ = true;
  t_ns_ = t_ns;
  T_w_o_ = T_w_o;
  xi_o_.setZero();
  Eigen::Matrix<double, 12, 1> sigma;
  const double sp = options_.pose_sigma_m, sr = options_.pose_sigma_rad;
  const double sv = options_.initial_linear_velocity_sigma, sw = options_.initial_angular_velocity_sigma;
  sigma << sp, sp, sp, sr, sr, sr, sv, sv, sv, sw, sw, sw;
  P_ = sigma.cwiseProduct(sigma).asDiagonal();
}

void ObjectMotionFilter::Predict(TimeNs t_ns) {
  DYNOFLOW_CHECK(initialized_) << "Predict before Initialize";
  DYNOFLOW_CHECK_GE(t_ns, t_ns_) << "the motion filter only predicts forward in time";
  const double dt = NsToSeconds(t_ns - t_ns_);
  if (dt == 0.0) return;
  const Vector6d step = xi_o_ * dt;
  // Error propagation of T' = T Exp(xi dt) with T = T_hat Exp(delta), xi = xi_hat + d_xi:
  //   delta' = Ad(Exp(-xi dt)) delta + dt J_r(xi dt) d_xi.
  Matrix12d F = Matrix12d::Identity();
  F.topLeftCorner<6, 6>() = SE3d::Exp(-step).Adj();
  F.topRightCorner<6, 6>() = dt * geometry::SE3RightJacobian<double>(step);
  // White acceleration noise integrated over dt (the standard constant-velocity discretisation).
  Vector6d s;
  const double a = options_.linear_accel_sigma, w = options_.angular_accel_sigma;
  s << a * a, a * a, a * a, w * w, w * w, w * w;
  const Matrix6d S = s.asDiagonal();
  Matrix12d Q;
  Q << S * (dt * dt * dt / 3.0), S * (dt * dt / 2.0), S * (dt * dt / 2.0), S * dt;
  T_w_o_ = T_w_o_ * SE3d::Exp(step);
  P_ = F * P_ * F.transpose() + Q;
  t_ns_ = t_ns;
}

Matrix6d ObjectMotionFilter::MeasurementCovariance() const {
  Vector6d sigma;
  const double sp = options_.pose_sigma_m, sr = options_.pose_sigma_rad;
  sigma << sp, sp, sp, sr, sr, sr;
  return sigma.cwiseProduct(sigma).asDiagonal();
}

void ObjectMotionFilter::Update(const SE3d& T_w_o_measured, TimeNs t_ns) {
  Update(T_w_o_measured, t_ns, MeasurementCovariance());
}

double ObjectMotionFilter::InnovationChi2(const SE3d& T_w_o_measured, TimeNs t_ns) const {
  if (!initialized_) return 0.0;
  ObjectMotionFilter predicted = *this;
  predicted.Predict(t_ns);
  const Vector6d r = (predicted.T_w_o_.inverse() * T_w_o_measured).Log();
  const Matrix6d H = geometry::SE3LeftJacobianInverse<double>(r);
  const Matrix6d S = H * predicted.P_.topLeftCorner<6, 6>() * H.transpose() + MeasurementCovariance();
  return r.dot(S.ldlt().solve(r));
}

void ObjectMotionFilter::Update(const SE3d& T_w_o_measured, TimeNs t_ns, const Matrix6d& covariance) {
  if (!initialized_) {
    Initialize(T_w_o_measured, t_ns);
    P_.topLeftCorner<6, 6>() = covariance;
    return;
  }
  Predict(t_ns);
  // Residual r = Log(T_hat^-1 T_meas); with T = T_hat Exp(delta) it is r - J_l^-1(r) delta to first order.
  const Vector6d r = (T_w_o_.inverse() * T_w_o_measured).Log();
  Eigen::Matrix<double, 6, 12> H = Eigen::Matrix<double, 6, 12>::Zero();
  H.leftCols<6>() = geometry::SE3LeftJacobianInverse<double>(r);
  const Matrix6d S = H * P_ * H.transpose() + covariance;
  const Eigen::LLT<Matrix6d> llt(S);
  DYNOFLOW_CHECK(llt.info() == Eigen::Success) << "innovation covariance is not positive definite";
  const Eigen::Matrix<double, 12, 6> K = llt.solve(H * P_).transpose();
  const Eigen::Matrix<double, 12, 1> dx = K * r;
  T_w_o_ = T_w_o_ * SE3d::Exp(dx.head<6>());
  xi_o_ += dx.tail<6>();
  // Joseph form: stays symmetric positive semi-definite.
  const Matrix12d I_KH = Matrix12d::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + K * covariance * K.transpose();
}

SE3d ObjectMotionFilter::PredictPose(TimeNs t_ns) const {
  DYNOFLOW_CHECK(initialized_) << "PredictPose before Initialize";
  return T_w_o_ * SE3d::Exp(xi_o_ * NsToSeconds(t_ns - t_ns_));
}

Eigen::Vector3d ObjectMotionFilter::LinearVelocityWorld() const {
  return T_w_o_.rotationMatrix() * xi_o_.head<3>();
}

Eigen::Vector3d ObjectMotionFilter::AngularVelocityWorld() const {
  return T_w_o_.rotationMatrix() * xi_o_.tail<3>();
}

void ObjectMotionFilter::WriteTo(ObjectState* state) const {
  DYNOFLOW_CHECK(state != nullptr);
  state->t_ns = t_ns_;
  state->T_w_o = T_w_o_;
  state->v_w = LinearVelocityWorld();
  state->omega_w = AngularVelocityWorld();
}

}  // namespace dynoflow::tracking
