#include "dynoflow/tracking/cuboid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "dynoflow/common/check.h"

namespace dynoflow::tracking {
namespace {

using geometry::SE3d;

constexpr double kPi = std::numbers::pi;

double WrapAngle(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

// The q-quantile of `values` (linear interpolation between order statistics); reorders `values`.
double Quantile(std::vector<double>& values, double q) {
  DYNOFLOW_CHECK(!values.empty());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, values.size() - 1);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(lo), values.end());
  const double v_lo = values[lo];
  if (hi == lo) return v_lo;
  const double v_hi = *std::min_element(values.begin() + static_cast<std::ptrdiff_t>(lo) + 1, values.end());
  return v_lo + (pos - static_cast<double>(lo)) * (v_hi - v_lo);
}

// The [q, 1 - q] quantiles of ground-frame points along the axes of a box with that yaw (object x, y, z).
std::pair<Eigen::Vector3d, Eigen::Vector3d> QuantileBox(const std::vector<Eigen::Vector3d>& points_g, double yaw,
                                                        double q) {
  const Eigen::Matrix3d R_g_o = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  std::array<std::vector<double>, 3> coords;
  for (auto& c : coords) c.reserve(points_g.size());
  for (const Eigen::Vector3d& p : points_g) {
    const Eigen::Vector3d p_o = R_g_o.transpose() * p;
    for (int k = 0; k < 3; ++k) coords[k].push_back(p_o[k]);
  }
  Eigen::Vector3d lo, hi;
  for (int k = 0; k < 3; ++k) {
    lo[k] = Quantile(coords[k], q);
    hi[k] = Quantile(coords[k], 1.0 - q);
  }
  return {lo, hi};
}

// Yaw (about the ground frame's y) of the longer side of the ground rectangle whose edges the selected
// points lie closest to, with a non-negative component along the ground x axis. Depth points lie on the
// faces a camera sees, so seen from a corner they form an L on the ground; the minimum-area rectangle
// cannot tell that L's rectangle from the one along the L's hypotenuse (a right triangle has the same
// area in both), while the edge closeness can: the closeness criterion of L-shape fitting (Zhang et al.,
// "Efficient L-shape fitting for vehicle detection using laser scanners", 2017). Each yaw in [0, 90 deg)
// scores sum_i 1 / max(d_i, floor_m), d_i the distance of point i to the nearest edge of the points'
// bounding rectangle at that yaw; a 1 deg search, then 0.05 deg around the best. At most ~1000 points
// (evenly strided) are scored.
double EdgeClosenessYaw(const std::vector<Eigen::Vector3d>& points_g, const std::vector<bool>& selected,
                        double floor_m) {
  std::vector<Eigen::Vector2d> ground;
  for (size_t i = 0; i < points_g.size(); ++i) {
    if (selected[i]) ground.emplace_back(points_g[i].x(), points_g[i].z());
  }
  DYNOFLOW_CHECK(!ground.empty());
  const size_t stride = std::max<size_t>(1, ground.size() / 1000);
  if (stride > 1) {
    size_t k = 0;
    for (size_t i = 0; i < ground.size(); i += stride) ground[k++] = ground[i];
    ground.resize(k);
  }
  std::vector<double> c1(ground.size()), c2(ground.size());
  const auto score = [&](double theta) {
    // Rectangle axes e1 = (cos, -sin) (Exp(yaw e_y) e_x on the ground's (x, z)) and e2 perpendicular.
    const Eigen::Vector2d e1(std::cos(theta), -std::sin(theta)), e2(-e1.y(), e1.x());
    for (size_t i = 0; i < ground.size(); ++i) {
      c1[i] = ground[i].dot(e1);
      c2[i] = ground[i].dot(e2);
    }
    const auto [lo1, hi1] = std::minmax_element(c1.begin(), c1.end());
    const auto [lo2, hi2] = std::minmax_element(c2.begin(), c2.end());
    double sum = 0.0;
    for (size_t i = 0; i < ground.size(); ++i) {
      const double d1 = std::min(*hi1 - c1[i], c1[i] - *lo1), d2 = std::min(*hi2 - c2[i], c2[i] - *lo2);
      sum += 1.0 / std::max(std::min(d1, d2), floor_m);
    }
    return std::pair{sum, (*hi1 - *lo1) >= (*hi2 - *lo2)};
  };
  double best_theta = 0.0, best_score = -1.0;
  bool best_e1_longer = true;
  const auto search = [&](double from, double to, double step) {
    for (double theta = from; theta < to + 1e-12; theta += step) {
      const auto [value, e1_longer] = score(theta);
      if (value > best_score) {
        best_score = value;
        best_theta = theta;
        best_e1_longer = e1_longer;
      }
    }
  };
  const double deg = kPi / 180.0;
  search(0.0, 89.0 * deg, deg);
  search(best_theta - deg, best_theta + deg, 0.05 * deg);
  // The longer side is x; of its two directions the one with a non-negative ground x component.
  double yaw = best_e1_longer ? best_theta : best_theta + kPi / 2.0;
  Eigen::Vector2d d(std::cos(yaw), -std::sin(yaw));
  if (d.x() < 0 || (d.x() == 0 && d.y() > 0)) d = -d;
  return std::atan2(-d.y(), d.x());
}

// The monocular fit: a cuboid standing on the ground at ground-frame position (a, b) of its centre (the
// ground frame's origin is the camera's foot point) with a yaw, and the box it should project to.
class MonocularProblem {
 public:
  MonocularProblem(const geometry::PinholeCamera& camera, const GroundPlane& ground, const Eigen::Vector3d& size,
                   const cv::Rect2d& box, const std::array<bool, 4>& fitted)
      : camera_(camera),
        up_c_(ground.up_c.normalized()),
        R_c_g_(GroundRotation(ground.up_c)),
        foot_c_(-ground.camera_height_m * up_c_),
        size_(size),
        box_(box.x, box.y, box.x + box.width, box.y + box.height),
        fitted_(fitted) {}

  SE3d Pose(const Eigen::Vector3d& abyaw) const {
    const Eigen::Vector3d centre_g(abyaw[0], -size_.z() / 2.0, abyaw[1]);
    return SE3d(Eigen::Matrix3d(R_c_g_ * GroundYawRotation(Eigen::Vector3d(0, -1, 0), abyaw[2])),
                Eigen::Vector3d(foot_c_ + R_c_g_ * centre_g));
  }

  // Projected minus measured edges (x1, y1, x2, y2); 0 for truncated edges. nullopt behind the camera.
  std::optional<Eigen::Vector4d> Residual(const Eigen::Vector3d& abyaw) const {
    const std::optional<cv::Rect2d> r = ProjectCuboid(Pose(abyaw), size_, camera_, /*clip=*/false);
    if (!r) return std::nullopt;
    Eigen::Vector4d res = Eigen::Vector4d(r->x, r->y, r->x + r->width, r->y + r->height) - box_;
    for (int i = 0; i < 4; ++i) {
      if (!fitted_[i]) res[i] = 0.0;
    }
    return res;
  }

  // The ground point hit by the ray through the box's bottom centre, in the ground frame (a, b).
  std::optional<Eigen::Vector2d> BottomRayOnGround() const {
    const Eigen::Vector2d uv((box_[0] + box_[2]) / 2.0 - 0.5, box_[3] - 0.5);
    const Eigen::Vector3d ray = camera_.Unproject(uv);
    const double denom = up_c_.dot(ray);
    if (!(denom < -1e-9)) return std::nullopt;  // at or above the horizon
    const Eigen::Vector3d p_c = ray * (-(-foot_c_).dot(up_c_) / denom);
    const Eigen::Vector3d p_g = R_c_g_.transpose() * (p_c - foot_c_);
    return Eigen::Vector2d(p_g.x(), p_g.z());
  }

  // Moves (a, b) along the ray from the foot point until the projected height matches the box height (the
  // projected height falls about as 1 / distance).
  void ScaleToHeight(Eigen::Vector3d& abyaw) const {
    if (!fitted_[1] || !fitted_[3]) return;
    for (int i = 0; i < 8; ++i) {
      const std::optional<cv::Rect2d> r = ProjectCuboid(Pose(abyaw), size_, camera_, false);
      if (!r || !(r->height > 0)) return;
      const double ratio = r->height / (box_[3] - box_[1]);
      abyaw.head<2>() *= ratio;
      if (std::abs(ratio - 1.0) < 1e-6) return;
    }
  }

  // Levenberg-Marquardt on the first `n` of (a, b, yaw) with numeric Jacobians; returns the squared error.
  double Refine(Eigen::Vector3d& abyaw, int n, int max_iterations) const {
    std::optional<Eigen::Vector4d> r = Residual(abyaw);
    if (!r) return std::numeric_limits<double>::infinity();
    double cost = r->squaredNorm();
    double lambda = 1e-3;
    for (int it = 0; it < max_iterations; ++it) {
      Eigen::Matrix<double, 4, 3> J = Eigen::Matrix<double, 4, 3>::Zero();
      bool ok = true;
      for (int k = 0; k < n && ok; ++k) {
        const double h = k < 2 ? 1e-5 * std::max(1.0, abyaw.head<2>().norm()) : 1e-6;
        Eigen::Vector3d plus = abyaw, minus = abyaw;
        plus[k] += h;
        minus[k] -= h;
        const auto rp = Residual(plus), rm = Residual(minus);
        if (!rp || !rm) ok = false;
        else J.col(k) = (*rp - *rm) / (2 * h);
      }
      if (!ok) break;
      const Eigen::MatrixXd Jn = J.leftCols(n);
      Eigen::MatrixXd A = Jn.transpose() * Jn;
      const Eigen::VectorXd g = Jn.transpose() * *r;
      bool improved = false;
      while (lambda < 1e8) {
        Eigen::MatrixXd A_damped = A;
        A_damped.diagonal() += lambda * (A.diagonal().array() + 1e-9).matrix();
        const Eigen::VectorXd step = A_damped.ldlt().solve(-g);
        Eigen::Vector3d trial = abyaw;
        trial.head(n) += step;
        const std::optional<Eigen::Vector4d> rt = Residual(trial);
        if (rt && rt->squaredNorm() < cost) {
          const double gain = cost - rt->squaredNorm();
          abyaw = trial;
          r = rt;
          cost = rt->squaredNorm();
          lambda = std::max(lambda / 10.0, 1e-9);
          improved = true;
          if (gain < 1e-14 * std::max(1.0, cost) || step.norm() < 1e-10) return cost;
          break;
        }
        lambda *= 10.0;
      }
      if (!improved) break;
    }
    return cost;
  }

 private:
  const geometry::PinholeCamera& camera_;
  Eigen::Vector3d up_c_;
  Eigen::Matrix3d R_c_g_;
  Eigen::Vector3d foot_c_;
  Eigen::Vector3d size_;
  Eigen::Vector4d box_;
  std::array<bool, 4> fitted_;
};

}  // namespace

std::array<Eigen::Vector3d, 8> CuboidCorners(const Eigen::Vector3d& size_lwh) {
  const Eigen::Vector3d half(size_lwh.x() / 2.0, size_lwh.z() / 2.0, size_lwh.y() / 2.0);  // x, y, z half extents
  std::array<Eigen::Vector3d, 8> corners;
  for (int i = 0; i < 8; ++i) {
    corners[i] = Eigen::Vector3d((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                                 (i & 4) ? half.z() : -half.z());
  }
  return corners;
}

std::optional<cv::Rect2d> ProjectCuboid(const SE3d& T_c_o, const Eigen::Vector3d& size_lwh,
                                        const geometry::PinholeCamera& camera, bool clip, double min_depth_m) {
  double x1 = std::numeric_limits<double>::infinity(), y1 = x1;
  double x2 = -x1, y2 = -x1;
  for (const Eigen::Vector3d& corner_o : CuboidCorners(size_lwh)) {
    const Eigen::Vector3d p_c = T_c_o * corner_o;
    if (!(p_c.z() >= min_depth_m)) return std::nullopt;
    const std::optional<Eigen::Vector2d> uv = camera.Project(p_c);
    if (!uv) return std::nullopt;
    x1 = std::min(x1, uv->x() + 0.5);
    x2 = std::max(x2, uv->x() + 0.5);
    y1 = std::min(y1, uv->y() + 0.5);
    y2 = std::max(y2, uv->y() + 0.5);
  }
  if (clip) {
    DYNOFLOW_CHECK(camera.width > 0 && camera.height > 0) << "clipping needs the camera's image size";
    x1 = std::max(x1, 0.0);
    y1 = std::max(y1, 0.0);
    x2 = std::min(x2, static_cast<double>(camera.width));
    y2 = std::min(y2, static_cast<double>(camera.height));
    if (!(x2 > x1 && y2 > y1)) return std::nullopt;
  }
  return cv::Rect2d(x1, y1, x2 - x1, y2 - y1);
}

Eigen::Matrix3d GroundRotation(const Eigen::Vector3d& up_x) {
  DYNOFLOW_CHECK(up_x.norm() > 1e-9) << "the ground normal must be non-zero";
  const Eigen::Vector3d y = -up_x.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(y) * y;
  if (x.norm() < 0.1) x = Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ().dot(y) * y;
  x.normalize();
  Eigen::Matrix3d R;
  R << x, y, x.cross(y);
  return R;
}

Eigen::Matrix3d GroundYawRotation(const Eigen::Vector3d& up_x, double yaw) {
  return GroundRotation(up_x) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

Status PointCuboidOptions::Validate() const {
  if (!(percentile >= 0.0 && percentile < 0.5)) return Status::Error("percentile must be in [0, 0.5)");
  if (min_points < 3) return Status::Error("min_points must be >= 3");
  if (!(edge_closeness_floor_m > 0)) return Status::Error("edge_closeness_floor_m must be > 0");
  if (!(min_noise_m > 0)) return Status::Error("min_noise_m must be > 0");
  if (!(outlier_share >= 0.0 && outlier_share < 1.0)) return Status::Error("outlier_share must be in [0, 1)");
  if (max_extent_points < 2) return Status::Error("max_extent_points must be >= 2");
  return Status::Ok();
}

std::pair<double, double> BlurredUniformEnds(const std::vector<double>& x, const std::vector<double>& sigma,
                                             double outlier_share, int max_points) {
  DYNOFLOW_CHECK(!x.empty() && x.size() == sigma.size());
  // Many values: every stride-th first (at most 4 max_points of them to sort).
  const size_t stride = std::max<size_t>(1, x.size() / (4 * static_cast<size_t>(max_points)));
  std::vector<size_t> order;
  order.reserve(x.size() / stride + 1);
  for (size_t i = 0; i < x.size(); i += stride) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](size_t i, size_t j) { return x[i] < x[j]; });
  const size_t n = std::min(order.size(), static_cast<size_t>(max_points));
  std::vector<double> v(n), s(n);
  for (size_t k = 0; k < n; ++k) {
    const size_t i = order[n == 1 ? 0 : k * (order.size() - 1) / (n - 1)];
    v[k] = x[i];
    s[k] = sigma[i];
    DYNOFLOW_CHECK(s[k] > 0) << "BlurredUniformEnds needs positive sigmas";
  }
  const double lo = v.front(), hi = v.back(), mid = v[n / 2];
  if (!(hi > lo)) return {lo, hi};
  const double outlier_density = outlier_share / (hi - lo);
  const auto log_likelihood = [&](double a, double b) {
    const double width = std::max(b - a, 1e-9);
    double sum = 0.0;
    for (size_t k = 0; k < n; ++k) {
      // P(a <= x_true <= b) for x_true ~ N(v_k, s_k), over the width: the blurred uniform's density.
      const double inside = 0.5 * (std::erfc((a - v[k]) / (std::numbers::sqrt2 * s[k])) -
                                   std::erfc((b - v[k]) / (std::numbers::sqrt2 * s[k])));
      sum += std::log((1.0 - outlier_share) * inside / width + outlier_density);
    }
    return sum;
  };
  // Golden-section search for the maximum over [from, to]: the likelihood is unimodal in each end.
  const auto search = [](double from, double to, const auto& f) {
    constexpr double kInvPhi = 0.6180339887498949;
    double c = to - kInvPhi * (to - from), d = from + kInvPhi * (to - from);
    double fc = f(c), fd = f(d);
    for (int it = 0; it < 16; ++it) {  // to 0.05 % of the interval
      if (fc > fd) {
        to = d, d = c, fd = fc;
        c = to - kInvPhi * (to - from), fc = f(c);
      } else {
        from = c, c = d, fc = fd;
        d = from + kInvPhi * (to - from), fd = f(d);
      }
    }
    return 0.5 * (from + to);
  };
  double a = lo, b = hi;
  for (int round = 0; round < 2; ++round) {
    a = search(lo, mid, [&](double t) { return log_likelihood(t, b); });
    b = search(mid, hi, [&](double t) { return log_likelihood(a, t); });
  }
  return {a, b};
}

Expected<Cuboid> FitCuboidToPoints(const std::vector<Eigen::Vector3d>& points_x, const Eigen::Vector3d& up_x,
                                   const std::optional<Eigen::Vector3d>& heading_x,
                                   const PointCuboidOptions& options, const std::vector<PointNoise>* noise) {
  const Status status = options.Validate();
  DYNOFLOW_CHECK(status.ok()) << "invalid PointCuboidOptions: " << status.message();
  if (static_cast<int>(points_x.size()) < options.min_points) {
    return Status::Error("too few points for a cuboid: " + std::to_string(points_x.size()));
  }
  const Eigen::Matrix3d R_x_g = GroundRotation(up_x);
  std::vector<Eigen::Vector3d> points_g;
  points_g.reserve(points_x.size());
  for (const Eigen::Vector3d& p : points_x) points_g.push_back(R_x_g.transpose() * p);

  double yaw = 0.0;
  if (heading_x) {
    const Eigen::Vector3d h = R_x_g.transpose() * *heading_x;
    if (std::hypot(h.x(), h.z()) < 1e-9 * std::max(1.0, h.norm())) {
      return Status::Error("the heading is along the ground normal");
    }
    yaw = std::atan2(-h.z(), h.x());  // Exp(yaw e_y) e_x = (cos yaw, 0, -sin yaw)
  } else {
    // Outliers move the rectangle's edges: fit it, keep the points inside the quantile box at its yaw
    // (grown by 10 %), and fit again on those.
    std::vector<bool> inlier(points_g.size(), true);
    for (int pass = 0; pass < 3; ++pass) {
      yaw = EdgeClosenessYaw(points_g, inlier, options.edge_closeness_floor_m);
      if (pass == 2) break;
      const auto [lo, hi] = QuantileBox(points_g, yaw, options.percentile);
      const Eigen::Vector3d margin = 0.1 * (hi - lo);
      const Eigen::Matrix3d R_g_o = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
      for (size_t i = 0; i < points_g.size(); ++i) {
        const Eigen::Vector3d q = R_g_o.transpose() * points_g[i];
        inlier[i] = ((q.array() >= (lo - margin).array()) && (q.array() <= (hi + margin).array())).all();
      }
    }
  }

  auto [lo, hi] = QuantileBox(points_g, yaw, options.percentile);
  const Eigen::Matrix3d R_g_o = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  if (noise) {
    DYNOFLOW_CHECK(noise->size() == points_x.size()) << "one PointNoise per point";
    const Eigen::Matrix3d R_o_x = (R_x_g * R_g_o).transpose();
    for (const int axis : {0, 2}) {
      std::vector<double> coords(points_x.size()), sigmas(points_x.size());
      for (size_t i = 0; i < points_x.size(); ++i) {
        coords[i] = (R_g_o.transpose() * points_g[i])(axis);
        const double along = (*noise)[i].sigma * (R_o_x * (*noise)[i].ray)(axis);
        sigmas[i] = std::hypot(along, options.min_noise_m);
      }
      std::tie(lo(axis), hi(axis)) =
          BlurredUniformEnds(coords, sigmas, options.outlier_share, options.max_extent_points);
    }
  }
  const Eigen::Vector3d extent = hi - lo;  // along the object's x, y, z
  Cuboid cuboid;
  cuboid.size = Eigen::Vector3d(extent.x(), extent.z(), extent.y());
  const Eigen::Vector3d centre_g = R_g_o * ((lo + hi) / 2.0);
  cuboid.T_x_o = SE3d(Eigen::Matrix3d(R_x_g * R_g_o), Eigen::Vector3d(R_x_g * centre_g));
  return cuboid;
}

Status GroundPlane::Validate() const {
  if (!(std::abs(up_c.norm() - 1.0) < 1e-6)) return Status::Error("up_c must be a unit vector");
  if (!(camera_height_m > 0)) return Status::Error("camera_height_m must be > 0");
  return Status::Ok();
}

Status MonocularCuboidOptions::Validate() const {
  if (!(yaw_step_deg > 0 && yaw_step_deg <= 90)) return Status::Error("yaw_step_deg must be in (0, 90]");
  if (max_iterations < 1) return Status::Error("max_iterations must be >= 1");
  if (!(border_px >= 0)) return Status::Error("border_px must be >= 0");
  return Status::Ok();
}

Expected<MonocularCuboid> FitCuboidMonocular(const cv::Rect2d& box, const Eigen::Vector3d& size_lwh,
                                             const geometry::PinholeCamera& camera, const GroundPlane& ground,
                                             std::optional<double> yaw, const MonocularCuboidOptions& options) {
  for (const Status& s : {options.Validate(), ground.Validate()}) {
    DYNOFLOW_CHECK(s.ok()) << "invalid monocular cuboid input: " << s.message();
  }
  DYNOFLOW_CHECK(size_lwh.minCoeff() > 0) << "the size prior must be positive";
  if (!(box.width > 0 && box.height > 0)) return Status::Error("empty 2D box");

  // Edges on the image border are cut by it and say nothing about the object's extent.
  std::array<bool, 4> fitted = {true, true, true, true};
  if (camera.width > 0 && camera.height > 0) {
    fitted[0] = box.x > options.border_px;
    fitted[1] = box.y > options.border_px;
    fitted[2] = box.x + box.width < camera.width - options.border_px;
    fitted[3] = box.y + box.height < camera.height - options.border_px;
  }
  const int num_fitted = static_cast<int>(std::count(fitted.begin(), fitted.end(), true));
  const int unknowns = yaw ? 2 : 3;
  if (num_fitted < unknowns) return Status::Error("too many box edges truncated by the image border");

  const MonocularProblem problem(camera, ground, size_lwh, box, fitted);
  const std::optional<Eigen::Vector2d> start = problem.BottomRayOnGround();
  if (!start) return Status::Error("the box bottom lies at or above the horizon");

  const auto fit_at_yaw = [&](double y, Eigen::Vector3d& abyaw) {
    abyaw = Eigen::Vector3d(start->x(), start->y(), y);
    problem.ScaleToHeight(abyaw);
    return problem.Refine(abyaw, 2, options.max_iterations);
  };

  Eigen::Vector3d best(0, 0, 0);
  double best_cost = std::numeric_limits<double>::infinity();
  if (yaw) {
    best_cost = fit_at_yaw(*yaw, best);
  } else {
    const double step = options.yaw_step_deg * kPi / 180.0;
    for (double y = 0.0; y < kPi - 1e-9; y += step) {
      Eigen::Vector3d candidate;
      const double cost = fit_at_yaw(y, candidate);
      if (cost < best_cost) {
        best_cost = cost;
        best = candidate;
      }
    }
    if (std::isfinite(best_cost)) best_cost = problem.Refine(best, 3, options.max_iterations);
  }
  if (!std::isfinite(best_cost)) return Status::Error("no cuboid in front of the camera fits the box");

  MonocularCuboid out;
  out.yaw = WrapAngle(best[2]);
  best[2] = out.yaw;
  out.cuboid.T_x_o = problem.Pose(best);
  out.cuboid.size = size_lwh;
  out.fitted_edges = num_fitted;
  out.rms_px = std::sqrt(best_cost / num_fitted);
  return out;
}

}  // namespace dynoflow::tracking
