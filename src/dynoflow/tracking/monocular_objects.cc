#include "dynoflow/tracking/monocular_objects.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "dynoflow/common/check.h"
#include "dynoflow/tracking/size_priors.h"

namespace dynoflow::tracking {

using Eigen::Vector3d;
using geometry::SE3d;

Status GroundHeightOptions::Validate() const {
  if (!(max_tilt_deg > 0 && max_tilt_deg < 90)) return Status::Error("max_tilt_deg must be in (0, 90)");
  if (!(inlier_ratio > 0)) return Status::Error("inlier_ratio must be > 0");
  if (min_inliers < 3) return Status::Error("min_inliers must be >= 3");
  if (iterations < 1) return Status::Error("iterations must be >= 1");
  if (!(min_support_ratio > 0 && min_support_ratio <= 1)) return Status::Error("min_support_ratio must be in (0, 1]");
  if (max_planes < 1) return Status::Error("max_planes must be >= 1");
  return Status::Ok();
}

std::optional<double> EstimateCameraHeight(const std::vector<Vector3d>& points_c, const Vector3d& up_c,
                                           const GroundHeightOptions& options) {
  const Status status = options.Validate();
  DYNOFLOW_CHECK(status.ok()) << "invalid GroundHeightOptions: " << status.message();
  std::vector<Vector3d> below;
  std::vector<double> distance;
  for (const Vector3d& p : points_c) {
    if (p.dot(up_c) < 0) {
      below.push_back(p);
      distance.push_back(p.norm());
    }
  }
  if (static_cast<int>(below.size()) < options.min_inliers) return std::nullopt;
  std::nth_element(distance.begin(), distance.begin() + static_cast<std::ptrdiff_t>(distance.size() / 2),
                   distance.end());
  const double tolerance = options.inlier_ratio * distance[distance.size() / 2];
  const double min_cos = std::cos(options.max_tilt_deg * std::numbers::pi / 180.0);

  std::mt19937 rng(17);
  // The plane with the most inliers among `candidates` (nullopt below min_inliers); its inliers are removed.
  const auto best_plane = [&](std::vector<Vector3d>& candidates) -> std::optional<std::pair<int, double>> {
    if (static_cast<int>(candidates.size()) < options.min_inliers) return std::nullopt;
    std::uniform_int_distribution<size_t> pick(0, candidates.size() - 1);
    int best_inliers = 0;
    Vector3d best_n = Vector3d::Zero();
    double best_offset = 0.0;
    for (int it = 0; it < options.iterations; ++it) {
      const Vector3d& a = candidates[pick(rng)];
      const Vector3d& b = candidates[pick(rng)];
      const Vector3d& c = candidates[pick(rng)];
      Vector3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-12) continue;
      n.normalize();
      if (n.dot(up_c) < 0) n = -n;
      if (n.dot(up_c) < min_cos) continue;
      // The plane n . p = n . a; the camera (origin) lies -n . a above it.
      const double offset = n.dot(a);
      if (!(offset < 0)) continue;
      int inliers = 0;
      for (const Vector3d& p : candidates) inliers += std::abs(n.dot(p) - offset) <= tolerance;
      if (inliers > best_inliers) {
        best_inliers = inliers;
        best_n = n;
        best_offset = offset;
      }
    }
    if (best_inliers < options.min_inliers) return std::nullopt;
    double sum = 0.0;
    std::vector<Vector3d> rest;
    for (const Vector3d& p : candidates) {
      if (std::abs(best_n.dot(p) - best_offset) <= tolerance) {
        sum += best_n.dot(p);
      } else {
        rest.push_back(p);
      }
    }
    candidates.swap(rest);
    return std::pair{best_inliers, -sum / best_inliers};  // refitted: the inliers' mean offset
  };
  // The ground is the lowest well-supported level plane: tables, seats and car roofs lie above it, and
  // indoors they may hold more points than the floor. Planes are found one after another, each without the
  // points of those before.
  std::optional<double> lowest;
  int first_inliers = 0;
  for (int round = 0; round < options.max_planes; ++round) {
    const auto plane = best_plane(below);
    if (!plane) break;
    if (round == 0) first_inliers = plane->first;
    if (plane->first < options.min_support_ratio * first_inliers) break;
    if (!lowest || plane->second > *lowest) lowest = plane->second;
  }
  return lowest;
}

Status MonocularObjectOptions::Validate() const {
  if (!(camera_height_m > 0)) return Status::Error("camera_height_m must be > 0");
  if (up_w && !(std::abs(up_w->norm() - 1.0) < 1e-6)) return Status::Error("up_w must be a unit vector");
  if (min_box_px < 1) return Status::Error("min_box_px must be >= 1");
  if (scale_window < 1) return Status::Error("scale_window must be >= 1");
  if (!(min_heading_displacement_m > 0)) return Status::Error("min_heading_displacement_m must be > 0");
  if (max_lost_frames < 0) return Status::Error("max_lost_frames must be >= 0");
  if (const Status s = cuboid.Validate(); !s.ok()) return Status::Error("cuboid: " + s.message());
  if (const Status s = ground.Validate(); !s.ok()) return Status::Error("ground: " + s.message());
  if (const Status s = filter.Validate(); !s.ok()) return Status::Error("filter: " + s.message());
  return Status::Ok();
}

MonocularObjectEstimator::MonocularObjectEstimator(const geometry::PinholeCamera& camera,
                                                   const MonocularObjectOptions& options)
    : camera_(camera), options_(options), up_w_(options.up_w) {
  const Status status = options_.Validate();
  DYNOFLOW_CHECK(status.ok()) << "invalid MonocularObjectOptions: " << status.message();
}

std::optional<double> MonocularObjectEstimator::MetresPerUnit() const {
  if (scales_.empty()) return std::nullopt;
  std::vector<double> s(scales_.begin(), scales_.end());
  std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
  return s[s.size() / 2];
}

std::vector<ObjectEstimate> MonocularObjectEstimator::Process(
    const cv::Mat& instance_mask, const std::unordered_map<int64_t, io::ObjectClass>& classes, const SE3d& T_w_c,
    TimeNs t_ns, const std::vector<Vector3d>& ground_points_c) {
  DYNOFLOW_CHECK(instance_mask.empty() || instance_mask.type() == CV_32SC1) << "the instance mask must be CV_32S";
  if (!up_w_) up_w_ = T_w_c.so3() * Vector3d(0, -1, 0);
  const Vector3d up_c = T_w_c.so3().inverse() * *up_w_;
  if (const auto height = EstimateCameraHeight(ground_points_c, up_c, options_.ground)) {
    scales_.push_back(options_.camera_height_m / *height);
    while (static_cast<int>(scales_.size()) > options_.scale_window) scales_.pop_front();
  }
  const std::optional<double> metres_per_unit = MetresPerUnit();

  // Each instance's bounding box.
  std::map<int64_t, cv::Rect> boxes;
  for (int r = 0; r < instance_mask.rows; ++r) {
    const int32_t* m = instance_mask.ptr<int32_t>(r);
    for (int c = 0; c < instance_mask.cols; ++c) {
      if (m[c] <= 0) continue;
      auto [it, added] = boxes.try_emplace(m[c], c, r, 1, 1);
      if (!added) it->second |= cv::Rect(c, r, 1, 1);
    }
  }

  std::vector<ObjectEstimate> out;
  for (auto& [id, track] : tracks_) ++track.lost_frames;
  if (!metres_per_unit) return out;
  GroundPlane ground;
  ground.up_c = up_c;
  ground.camera_height_m = options_.camera_height_m;
  const Eigen::Matrix3d R_g_w = GroundRotation(up_c).transpose() * T_w_c.so3().inverse().matrix();
  for (const auto& [id, box] : boxes) {
    const auto cls_it = classes.find(id);
    const io::ObjectClass cls = cls_it != classes.end() ? cls_it->second : io::ObjectClass::kUnknown;
    const std::optional<SizePrior> prior = ClassSizePrior(cls);
    if (!prior || box.width < options_.min_box_px || box.height < options_.min_box_px) continue;
    Track& track =
        tracks_.try_emplace(id, Track{ObjectMotionFilter(options_.filter), std::nullopt, 0, 0}).first->second;

    // The yaw from the ground travel once it is long enough (in the camera's ground frame of the fit).
    std::optional<double> yaw;
    if (track.first_position_w && track.filter.initialized()) {
      Vector3d d_w = track.filter.T_w_o().translation() - *track.first_position_w;
      d_w -= *up_w_ * up_w_->dot(d_w);
      if (d_w.norm() * *metres_per_unit >= options_.min_heading_displacement_m) {
        const Vector3d h_g = R_g_w * d_w;
        yaw = std::atan2(-h_g.z(), h_g.x());
      }
    }
    const Expected<MonocularCuboid> fit =
        FitCuboidMonocular(cv::Rect2d(box), prior->size, camera_, ground, yaw, options_.cuboid);
    if (!fit.ok()) continue;
    // Metric camera frame -> odometry units.
    const SE3d T_c_o(fit->cuboid.T_x_o.so3(), fit->cuboid.T_x_o.translation() / *metres_per_unit);
    SE3d T_w_o = T_w_c * T_c_o;
    // A cuboid is the same turned by 180 degrees about the ground normal: keep the turn nearer the track's
    // last orientation, so that the yaw search's wrap-around does not read as a half turn.
    if (track.filter.initialized()) {
      const Vector3d x_last = track.filter.T_w_o().so3() * Vector3d::UnitX();
      if ((T_w_o.so3() * Vector3d::UnitX()).dot(x_last) < 0) {
        T_w_o.so3() = geometry::SO3d::Exp(std::numbers::pi * *up_w_) * T_w_o.so3();
      }
    }
    track.filter.Update(T_w_o, t_ns);
    if (!track.first_position_w) track.first_position_w = T_w_o.translation();
    track.lost_frames = 0;
    ++track.frames;

    ObjectEstimate e;
    e.observation = track.frames == 1 ? ObjectObservation::kNew : ObjectObservation::kTracked;
    e.confirmed = true;
    track.filter.WriteTo(&e.state);
    e.state.id = ObjectId(id);
    e.state.cls = cls;
    e.state.t_ns = t_ns;
    e.state.T_w_o = T_w_o;  // the measured pose; the filter gives the velocities
    e.state.size = prior->size / *metres_per_unit;
    e.T_w_b = T_w_o;
    e.cuboid.T_x_o = T_w_o;
    e.cuboid.size = e.state.size;
    out.push_back(std::move(e));
  }
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    it = it->second.lost_frames > options_.max_lost_frames ? tracks_.erase(it) : std::next(it);
  }
  return out;
}

}  // namespace dynoflow::tracking
