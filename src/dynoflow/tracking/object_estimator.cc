#include "dynoflow/tracking/object_estimator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <unordered_map>
#include <utility>

#include <opencv2/flann/dist.h>
#include <opencv2/flann/kdtree_single_index.h>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "dynoflow/common/check.h"
#include "dynoflow/geometry/align.h"
#include "dynoflow/perception/rigid_clustering.h"
#include "dynoflow/tracking/size_priors.h"

namespace dynoflow::tracking {
namespace {

using geometry::SE3d;
using perception::PointCorrespondence;
using Eigen::Vector2d;
using Eigen::Vector3d;

double Median(std::vector<double> values) {
  DYNOFLOW_CHECK(!values.empty());
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

std::optional<SE3d> Align(const std::vector<Vector3d>& src, const std::vector<Vector3d>& dst) {
  const auto S = geometry::AlignSE3(src, dst);
  if (!S.ok()) return std::nullopt;
  return S->ToSE3();
}

// The label of the pixel nearest to uv; 0 outside the image.
int LabelAt(const cv::Mat& mask, const Vector2d& uv) {
  const long c = std::lround(uv.x()), r = std::lround(uv.y());
  if (c < 0 || r < 0 || c >= mask.cols || r >= mask.rows) return 0;
  return mask.at<int32_t>(static_cast<int>(r), static_cast<int>(c));
}

// Each point whose noise sigma exceeds `floor` moved along its (unit) ray towards the points' component-wise
// median by k sigma, and not past the median's projection on the ray.
std::vector<Vector3d> PullTowardsMedian(const std::vector<Vector3d>& points, const std::vector<PointNoise>& noise,
                                        double k, double floor) {
  if (points.empty() || !(k > 0)) return points;
  Vector3d median;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> c(points.size());
    for (size_t i = 0; i < points.size(); ++i) c[i] = points[i](a);
    median(a) = Median(std::move(c));
  }
  std::vector<Vector3d> pulled(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& [sigma, ray] = noise[i];
    const double s = (points[i] - median).dot(ray);
    const double pull = sigma > floor ? std::min(k * sigma, std::abs(s)) : 0.0;
    pulled[i] = points[i] - ray * std::copysign(pull, s);
  }
  return pulled;
}

// How the camera saw an object's box (frame x of the fit) in this frame.
struct BoxView {
  Vector3d camera_x;      // camera centre
  double depth_sigma_m;   // depth noise at the object
  bool cut_top = false, cut_bottom = false;
  double min_seen_share = 0.0;
  std::optional<Vector3d> cut_side_x;  // unit direction in which the object leaves the image at its left or right
};

// Sides of a ground-aligned box shorter than the class prior are grown to it unless they were seen whole
// in this view or, as `seen_whole` (length, width, height; updated) says, in an earlier one.
// A ground side (length: axis x, size 0; width: axis z, size 1) is seen whole when the camera sees the face
// that spans it, at more than `min_view_angle_rad` from grazing, the depth noise is at most `max_sigma_m`,
// and the side does not run towards an image border (left or right) that cuts the
// object: then the measured extent is the object's, even when it is shorter than the prior. Seen face-on
// (from within the other side's slab), through noisy depth or cut by the image, a side is grown: towards
// the cut when it runs that way, else away from the camera (from within its own slab there is no away,
// and it stays). The height (axis y, down; size 2) is seen whole unless the image cuts the object at the
// top or bottom; it grows beyond the cut (both ways when cut at both).
void CompleteWithPrior(Cuboid& cuboid, const Vector3d& prior_lwh, const BoxView& view, double min_view_angle_rad,
                       double max_sigma_m, std::array<bool, 3>& seen_whole) {
  const Eigen::Matrix3d R_o_x = cuboid.T_x_o.so3().inverse().matrix();
  const Vector3d c_o = cuboid.T_x_o.inverse() * view.camera_x;
  const std::optional<Vector3d> cut_o =
      view.cut_side_x ? std::optional<Vector3d>(R_o_x * *view.cut_side_x) : std::nullopt;
  const double min_offset = std::sin(min_view_angle_rad) * c_o.norm();
  Vector3d shift_o = Vector3d::Zero();
  Vector3d size = cuboid.size;
  for (const auto& [axis, size_index, face_axis, face_size] : {std::array{0, 0, 2, 1}, std::array{2, 1, 0, 0}}) {
    const double extent = cuboid.size(size_index), prior = prior_lwh(size_index);
    // The face spanning this side lies across the other ground axis; the camera sees it from outside that
    // axis's slab.
    const bool face_seen = std::abs(c_o(face_axis)) - cuboid.size(face_size) / 2.0 > min_offset;
    // The image cuts the sides that run towards the cut (both at 45 degrees).
    const bool cut = cut_o && std::abs((*cut_o)(axis)) >= 0.5;
    const bool credible = extent >= view.min_seen_share * prior;
    if (face_seen && view.depth_sigma_m <= max_sigma_m && !cut && credible) seen_whole[size_index] = true;
    if ((seen_whole[size_index] && credible) || !(extent < prior)) continue;
    double direction = 0.0;
    if (cut) {
      direction = (*cut_o)(axis) > 0 ? 1.0 : -1.0;
    } else if (std::abs(c_o(axis)) > extent / 2.0) {
      direction = c_o(axis) > 0 ? -1.0 : 1.0;
    } else {
      continue;
    }
    shift_o(axis) = direction * (prior - extent) / 2.0;
    size(size_index) = prior;
  }
  if (!view.cut_top && !view.cut_bottom) seen_whole[2] = true;
  if (!seen_whole[2] && cuboid.size.z() < prior_lwh.z()) {
    const double half_grow = (prior_lwh.z() - cuboid.size.z()) / 2.0;
    shift_o.y() = view.cut_top == view.cut_bottom ? 0.0 : (view.cut_bottom ? half_grow : -half_grow);
    size.z() = prior_lwh.z();
  }
  cuboid.size = size;
  cuboid.T_x_o.translation() += cuboid.T_x_o.so3() * shift_o;
}

}  // namespace

Status ObjectEstimatorOptions::Validate() const {
  if (grid_step_px < 1) return Status::Error("grid_step_px must be >= 1");
  if (max_points_per_object < 3) return Status::Error("max_points_per_object must be >= 3");
  if (min_points < 3) return Status::Error("min_points must be >= 3");
  if (!(depth_band_mad_factor > 0)) return Status::Error("depth_band_mad_factor must be > 0");
  if (!(min_depth_band_m > 0 && max_depth_band_m >= min_depth_band_m)) {
    return Status::Error("need 0 < min_depth_band_m <= max_depth_band_m");
  }
  if (!(max_depth_step_rel > 0)) return Status::Error("max_depth_step_rel must be > 0");
  if (occluder_margin_px < 0 || background_margin_px < 0) {
    return Status::Error("occluder_margin_px and background_margin_px must be >= 0");
  }
  if (!(seen_side_min_view_angle_deg >= 0 && seen_side_min_view_angle_deg < 90)) {
    return Status::Error("seen_side_min_view_angle_deg must be in [0, 90)");
  }
  if (!(seen_side_max_noise_ratio >= 0)) return Status::Error("seen_side_max_noise_ratio must be >= 0");
  if (cut_border_px < 0) return Status::Error("cut_border_px must be >= 0");
  if (const Status s = noise.Validate(); !s.ok()) return Status::Error("noise: " + s.message());
  if (!noise.uses_depth()) return Status::Error("noise must have a depth model (stereo or RGB-D)");
  if (!(inlier_probability > 0 && inlier_probability < 1)) return Status::Error("inlier_probability must be in (0, 1)");
  if (ransac_iterations < 1) return Status::Error("ransac_iterations must be >= 1");
  if (refine_iterations < 0) return Status::Error("refine_iterations must be >= 0");
  if (min_inliers < 3) return Status::Error("min_inliers must be >= 3");
  if (!(min_inlier_ratio >= 0 && min_inlier_ratio <= 1)) return Status::Error("min_inlier_ratio must be in [0, 1]");
  if (icp_iterations < 1) return Status::Error("icp_iterations must be >= 1");
  if (!(icp_max_distance_m > 0)) return Status::Error("icp_max_distance_m must be > 0");
  if (!(icp_min_inlier_ratio >= 0 && icp_min_inlier_ratio <= 1)) {
    return Status::Error("icp_min_inlier_ratio must be in [0, 1]");
  }
  if (max_lost_frames < 0) return Status::Error("max_lost_frames must be >= 0");
  if (!(motion_gate_chi2 >= 0.0)) return Status::Error("motion_gate_chi2 must be >= 0");
  if (gate_after_frames < 1) return Status::Error("gate_after_frames must be >= 1");
  if (gate_reset_frames < 0) return Status::Error("gate_reset_frames must be >= 0");
  if (!(stationary_max_lr >= 0.0 && moving_min_lr >= stationary_max_lr)) {
    return Status::Error("need 0 <= stationary_max_lr <= moving_min_lr");
  }
  if (stationary_frames < 1 || moving_frames < 1) return Status::Error("stationary_frames and moving_frames must be >= 1");
  if (!(max_tilt_deg > 0.0) || max_tilt_deg > 180.0) return Status::Error("max_tilt_deg must be in (0, 180]");
  if (!(max_turn_rate_rad_s > 0.0) || !(max_vehicle_turn_rate_rad_s > 0.0)) {
    return Status::Error("max_turn_rate_rad_s and max_vehicle_turn_rate_rad_s must be > 0");
  }
  if (!(voxel_size_m > 0)) return Status::Error("voxel_size_m must be > 0");
  if (max_model_points < cuboid.min_points) return Status::Error("max_model_points must be >= cuboid.min_points");
  if (up_w && !(std::abs(up_w->norm() - 1.0) < 1e-6)) return Status::Error("up_w must be a unit vector");
  if (const Status s = cuboid.Validate(); !s.ok()) return Status::Error("cuboid: " + s.message());
  if (!(box_noise_pull >= 0)) return Status::Error("box_noise_pull must be >= 0");
  if (!(min_seen_vehicle_side_share >= 0 && min_seen_vehicle_side_share <= 1)) {
    return Status::Error("min_seen_vehicle_side_share must be in [0, 1]");
  }
  if (!(min_heading_displacement_m > 0)) return Status::Error("min_heading_displacement_m must be > 0");
  if (confirm_frames < 1) return Status::Error("confirm_frames must be >= 1");
  if (!(max_centre_shift_m >= 0)) return Status::Error("max_centre_shift_m must be >= 0");
  if (!(centre_shift_fraction >= 0 && centre_shift_fraction <= 1)) {
    return Status::Error("centre_shift_fraction must be in [0, 1]");
  }
  if (const Status s = filter.Validate(); !s.ok()) return Status::Error("filter: " + s.message());
  return Status::Ok();
}

ObjectEstimator::ObjectEstimator(const geometry::PinholeCamera& camera, const ObjectEstimatorOptions& options)
    : camera_(camera), options_(options) {
  const Status status = options_.Validate();
  DYNOFLOW_CHECK(status.ok()) << "invalid ObjectEstimatorOptions: " << status.message();
  DYNOFLOW_CHECK(camera_.width > 0 && camera_.height > 0) << "the camera needs its image size";
}

std::map<ObjectId, ObjectEstimator::ObjectSamples> ObjectEstimator::SampleObjects(const cv::Mat& mask,
                                                                                   const cv::Mat& depth) const {
  // Areas first, so that large objects get a coarser grid; with them, the image borders each instance
  // reaches and its pixels' extremes (c_min, r_min, c_max, r_max).
  struct Extent {
    int area = 0;
    ImageCut cut;
    Eigen::Vector4i bounds = Eigen::Vector4i::Zero();
  };
  std::unordered_map<int32_t, Extent> extents;
  // The other instances each instance touches above, below, left and right of it: those nearer hide it
  // there, and it goes on behind them.
  enum Side { kTop, kBottom, kLeft, kRight };
  std::map<std::pair<int32_t, int32_t>, std::array<bool, 4>> touches;  // (instance, other) -> sides
  const auto touch = [&](int32_t label, int32_t other, Side side) {
    if (other > 0 && other != label) touches[{label, other}][side] = true;
  };
  const int border = options_.cut_border_px;
  for (int r = 0; r < mask.rows; ++r) {
    const int32_t* m = mask.ptr<int32_t>(r);
    const bool top = r <= border, bottom = r >= mask.rows - 1 - border;
    for (int c = 0; c < mask.cols; ++c) {
      if (m[c] <= 0) continue;
      Extent& e = extents[m[c]];
      Eigen::Vector4i& b = e.bounds;
      if (++e.area == 1) {
        b = Eigen::Vector4i(c, r, c, r);
      } else {  // rows come in order: the first row is the top one, the current row the bottom one
        b[0] = std::min(b[0], c);
        b[2] = std::max(b[2], c);
        b[3] = r;
      }
      ImageCut& k = e.cut;
      k.top |= top;
      k.bottom |= bottom;
      k.left |= c <= border;
      k.right |= c >= mask.cols - 1 - border;
      if (r > 0) touch(m[c], mask.ptr<int32_t>(r - 1)[c], kTop);
      if (r + 1 < mask.rows) touch(m[c], mask.ptr<int32_t>(r + 1)[c], kBottom);
      if (c > 0) touch(m[c], m[c - 1], kLeft);
      if (c + 1 < mask.cols) touch(m[c], m[c + 1], kRight);
    }
  }
  std::unordered_map<int32_t, int> stride;
  for (const auto& [label, e] : extents) {
    int s = options_.grid_step_px;
    while (static_cast<double>(e.area) / (static_cast<double>(s) * s) > options_.max_points_per_object) ++s;
    stride[label] = s;
  }
  std::map<ObjectId, std::vector<Sample>> raw;
  for (int r = 0; r < mask.rows; ++r) {
    const int32_t* m = mask.ptr<int32_t>(r);
    const float* d = depth.ptr<float>(r);
    for (int c = 0; c < mask.cols; ++c) {
      if (m[c] <= 0) continue;
      const int s = stride[m[c]];
      if (r % s != 0 || c % s != 0) continue;
      const double z = d[c];
      if (!(z > 0) || !std::isfinite(z)) continue;
      raw[ObjectId(m[c])].push_back({Vector2d(c, r), z});
    }
  }
  std::map<int32_t, double> median_depth;
  for (const auto& [id, samples] : raw) {
    std::vector<double> z;
    z.reserve(samples.size());
    for (const Sample& s : samples) z.push_back(s.z);
    median_depth[static_cast<int32_t>(id.value())] = Median(std::move(z));
  }
  DropEdgeSamples(mask, median_depth, raw);
  for (const auto& [pair, sides] : touches) {
    const auto self = median_depth.find(pair.first), other = median_depth.find(pair.second);
    if (self == median_depth.end() || other == median_depth.end() || !(other->second < self->second)) continue;
    ImageCut& k = extents.at(pair.first).cut;
    k.top |= sides[kTop];
    k.bottom |= sides[kBottom];
    k.left |= sides[kLeft];
    k.right |= sides[kRight];
  }
  std::map<ObjectId, ObjectSamples> out;
  for (auto& [id, samples] : raw) {
    if (static_cast<int>(samples.size()) < options_.min_points) continue;
    std::vector<double> z;
    z.reserve(samples.size());
    for (const Sample& s : samples) z.push_back(s.z);
    const double z_med = median_depth.at(static_cast<int32_t>(id.value()));
    for (double& zi : z) zi = std::abs(zi - z_med);
    const double mad = Median(z);
    const double band = std::clamp(options_.depth_band_mad_factor * 1.4826 * mad, options_.min_depth_band_m,
                                   options_.max_depth_band_m);
    ObjectSamples o;
    o.band = {z_med - band, z_med + band};
    const Extent& e = extents.at(static_cast<int32_t>(id.value()));
    o.cut = e.cut;
    o.image_box = e.bounds.cast<double>() + Eigen::Vector4d(-0.5, -0.5, 0.5, 0.5);
    for (const Sample& s : samples) {
      if (o.band.Contains(s.z)) o.samples.push_back(s);
    }
    if (static_cast<int>(o.samples.size()) >= options_.min_points) out.emplace(id, std::move(o));
  }
  return out;
}

void ObjectEstimator::DropEdgeSamples(const cv::Mat& mask, const std::map<int32_t, double>& median_depth,
                                      std::map<ObjectId, std::vector<Sample>>& samples) const {
  const int r_near = options_.occluder_margin_px, r_bg = options_.background_margin_px;
  if ((r_near <= 0 && r_bg <= 0) || samples.empty()) return;
  // Per pixel, the nearest instance (by median depth) within r_near, and whether the background lies
  // within r_bg: min filters (erosions) over squares.
  cv::Mat depth_rank(mask.size(), CV_32F), on_object(mask.size(), CV_8U);
  const auto rank_of = [&](int32_t label) {
    const auto it = label > 0 ? median_depth.find(label) : median_depth.end();
    return it != median_depth.end() ? static_cast<float>(it->second) : std::numeric_limits<float>::max();
  };
  int32_t last_label = 0;  // labels come in runs along a row: one lookup per run
  float last_rank = rank_of(0);
  for (int r = 0; r < mask.rows; ++r) {
    const int32_t* m = mask.ptr<int32_t>(r);
    float* d = depth_rank.ptr<float>(r);
    uint8_t* o = on_object.ptr<uint8_t>(r);
    for (int c = 0; c < mask.cols; ++c) {
      if (m[c] != last_label) last_label = m[c], last_rank = rank_of(m[c]);
      d[c] = last_rank;
      o[c] = m[c] > 0 ? 1 : 0;
    }
  }
  cv::Mat nearest, object_around;
  if (r_near > 0) cv::erode(depth_rank, nearest, cv::Mat::ones(2 * r_near + 1, 2 * r_near + 1, CV_8U));
  if (r_bg > 0) cv::erode(on_object, object_around, cv::Mat::ones(2 * r_bg + 1, 2 * r_bg + 1, CV_8U));
  for (auto& [id, list] : samples) {
    const float own = static_cast<float>(median_depth.at(static_cast<int32_t>(id.value())));
    std::vector<Sample> kept;
    kept.reserve(list.size());
    for (const Sample& s : list) {
      const int c = static_cast<int>(s.uv.x()), r = static_cast<int>(s.uv.y());
      if (r_near > 0 && nearest.at<float>(r, c) < own) continue;
      if (r_bg > 0 && object_around.at<uint8_t>(r, c) == 0) continue;
      kept.push_back(s);
    }
    // A small object keeps its edges: without them it would not be measured at all.
    if (static_cast<int>(kept.size()) >= options_.min_points) list = std::move(kept);
  }
}

std::map<ObjectId, std::vector<PointCorrespondence>> ObjectEstimator::Correspondences(
    const ObjectFrameInput& frame, const std::map<ObjectId, ObjectSamples>& cur) const {
  std::map<ObjectId, std::vector<PointCorrespondence>> out;
  if (!has_prev_) return out;
  const double step = options_.max_depth_step_rel;
  // The current end of a correspondence: on the same id, with a depth inside the id's current band.
  auto add_cur = [&](ObjectId id, const Vector2d& uv_prev, double z_prev, const Vector2d& uv_cur) {
    const auto it = cur.find(id);
    if (it == cur.end() || LabelAt(frame.instance_mask, uv_cur) != id.value()) return;
    const auto z_cur = perception::InterpolateDepth(frame.depth, uv_cur, step);
    if (!z_cur || !it->second.band.Contains(*z_cur)) return;
    out[id].push_back({uv_prev, uv_cur, z_prev, *z_cur});
  };
  if (!frame.flow.empty()) {
    for (const auto& [id, prev] : prev_samples_) {
      if (!cur.contains(id)) continue;
      for (const Sample& s : prev.samples) {
        const cv::Vec2f f = frame.flow.at<cv::Vec2f>(static_cast<int>(s.uv.y()), static_cast<int>(s.uv.x()));
        if (!std::isfinite(f[0]) || !std::isfinite(f[1])) continue;
        add_cur(id, s.uv, s.z, s.uv + Vector2d(f[0], f[1]));
      }
    }
  }
  for (const PixelTrack& t : frame.tracks) {
    const int label = LabelAt(prev_mask_, t.uv_prev);
    if (label <= 0) continue;
    const auto prev = prev_samples_.find(ObjectId(label));
    if (prev == prev_samples_.end()) continue;
    const auto z_prev = perception::InterpolateDepth(prev_depth_, t.uv_prev, step);
    if (!z_prev || !prev->second.band.Contains(*z_prev)) continue;
    add_cur(ObjectId(label), t.uv_prev, *z_prev, t.uv_cur);
  }
  return out;
}

std::optional<SE3d> ObjectEstimator::EstimateMotion(const std::vector<PointCorrespondence>& points,
                                                    uint64_t stream, std::vector<int>* inliers,
                                                    std::vector<double>* inlier_chi2, double* rmse_m) const {
  const int n = static_cast<int>(points.size());
  if (n < options_.min_inliers) return std::nullopt;
  const double threshold = perception::ChiSquareQuantile(options_.inlier_probability, 3);
  std::vector<Vector3d> p_prev(n), p_cur(n);
  for (int i = 0; i < n; ++i) {
    p_prev[i] = camera_.Unproject(points[i].uv_prev, points[i].depth_prev);
    p_cur[i] = camera_.Unproject(points[i].uv_cur, points[i].depth_cur);
  }
  // The inliers of T, and with `chi2` their scene-flow chi2 under it.
  auto inliers_of = [&](const SE3d& T, std::vector<double>* chi2 = nullptr) {
    std::vector<int> in;
    if (chi2) chi2->clear();
    for (int i = 0; i < n; ++i) {
      const double c = perception::SceneFlowResidual(points[i], camera_, T, options_.noise).chi2;
      if (c > threshold) continue;
      in.push_back(i);
      if (chi2) chi2->push_back(c);
    }
    return in;
  };
  auto fit = [&](const std::vector<int>& idx) {
    std::vector<Vector3d> src, dst;
    for (int i : idx) {
      src.push_back(p_prev[i]);
      dst.push_back(p_cur[i]);
    }
    return Align(src, dst);
  };

  std::mt19937_64 rng(options_.seed * 0x9E3779B97F4A7C15ULL + stream);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<int> best;
  SE3d T_best;
  int max_iterations = options_.ransac_iterations;
  for (int it = 0; it < max_iterations; ++it) {
    std::array<int, 3> s{pick(rng), pick(rng), pick(rng)};
    if (s[0] == s[1] || s[0] == s[2] || s[1] == s[2]) continue;
    const auto T = fit({s[0], s[1], s[2]});
    if (!T) continue;
    std::vector<int> in = inliers_of(*T);
    if (in.size() > best.size()) {
      best = std::move(in);
      T_best = *T;
      // Iterations for a 99.9 % chance of one all-inlier sample at the best inlier share so far.
      const double w = static_cast<double>(best.size()) / n;
      const double miss = 1.0 - w * w * w;
      if (miss <= 0.0) break;
      const double needed = std::ceil(std::log(1e-3) / std::log(miss));
      max_iterations = std::min(options_.ransac_iterations, static_cast<int>(std::max(needed, 1.0)));
    }
  }
  auto enough = [&](const std::vector<int>& in) {
    return static_cast<int>(in.size()) >= options_.min_inliers &&
           static_cast<double>(in.size()) >= options_.min_inlier_ratio * n;
  };
  if (!enough(best)) return std::nullopt;
  // Least squares on the inliers (Umeyama), then the noise-weighted refinement, until the inliers settle.
  if (const auto T = fit(best)) T_best = *T;
  for (int round = 0; round < 3; ++round) {
    T_best = perception::RefineRigidMotion(points, best, camera_, options_.noise, T_best,
                                           options_.refine_iterations);
    std::vector<int> in = inliers_of(T_best, inlier_chi2);
    if (!enough(in)) return std::nullopt;
    const bool same = in == best;
    best = std::move(in);
    if (same) break;
  }
  double sq = 0.0;
  for (int i : best) sq += (p_cur[i] - T_best * p_prev[i]).squaredNorm();
  *rmse_m = std::sqrt(sq / static_cast<double>(best.size()));
  *inliers = std::move(best);  // inlier_chi2 holds their chi2: the refinement loop ends on inliers_of(T_best)
  return T_best;
}

bool ObjectEstimator::MovesRigidly(const std::vector<PointCorrespondence>& points, uint64_t stream) const {
  std::vector<int> inliers;
  std::vector<double> chi2;
  double rmse = 0.0;
  return EstimateMotion(points, stream, &inliers, &chi2, &rmse).has_value();
}

double ObjectEstimator::MotionLikelihoodRatio(const std::vector<PointCorrespondence>& points,
                                              const std::vector<int>& inliers, const std::vector<double>& inlier_chi2,
                                              const SE3d& T_static) const {
  // Inliers lie within the cap under the motion already.
  const double cap = perception::ChiSquareQuantile(options_.inlier_probability, 3);
  double ratio = 0.0;
  for (size_t k = 0; k < inliers.size(); ++k) {
    const double still = perception::SceneFlowResidual(points[inliers[k]], camera_, T_static, options_.noise).chi2;
    ratio += std::min(still, cap) - inlier_chi2[k];
  }
  return ratio;
}

bool ObjectEstimator::HoldStationary(Track& track, double likelihood_ratio) const {
  if (likelihood_ratio > options_.moving_min_lr) track.seen_moving = true;
  if (!options_.hold_stationary) return false;
  // Votes count towards a change of state and reset at a vote against it.
  const bool vote = track.stationary ? likelihood_ratio > options_.moving_min_lr
                                     : likelihood_ratio <= options_.stationary_max_lr;
  track.stationary_votes = vote ? track.stationary_votes + 1 : 0;
  if (track.stationary_votes >= (track.stationary ? options_.moving_frames : options_.stationary_frames)) {
    track.stationary = !track.stationary;
    track.stationary_votes = 0;
  }
  return track.stationary;
}

SE3d ObjectEstimator::PlanarMotion(const SE3d& H_w, const Vector3d& up_w, const std::vector<PointCorrespondence>& points,
                                   const std::vector<int>& inliers, const SE3d& T_w_c_prev, const SE3d& T_w_c) const {
  // In the ground frame g (y = -up) the closest rotation about y to R_g is the yaw atan2(r02 - r20, r00 + r22).
  const Eigen::Matrix3d G = GroundRotation(up_w);
  const Eigen::Matrix3d R_g = G.transpose() * H_w.rotationMatrix() * G;
  const double yaw = std::atan2(R_g(0, 2) - R_g(2, 0), R_g(0, 0) + R_g(2, 2));
  const Eigen::Matrix3d R = G * Eigen::AngleAxisd(yaw, Vector3d::UnitY()).toRotationMatrix() * G.transpose();
  Vector3d sum = Vector3d::Zero();
  double weight = 0.0;
  for (int i : inliers) {
    const PointCorrespondence& c = points[i];
    const Vector3d p_prev = T_w_c_prev * camera_.Unproject(c.uv_prev, c.depth_prev);
    const Vector3d p_cur = T_w_c * camera_.Unproject(c.uv_cur, c.depth_cur);
    const double s_prev = options_.noise.DepthSigma(c.depth_prev), s_cur = options_.noise.DepthSigma(c.depth_cur);
    const double w = 1.0 / (s_prev * s_prev + s_cur * s_cur);
    sum += w * (p_cur - R * p_prev);
    weight += w;
  }
  if (!(weight > 0)) return H_w;
  return SE3d(R, sum / weight);
}

std::optional<Cuboid> ObjectEstimator::FitBox(const BoxPointSet& set, const Vector3d& up_x,
                                              const std::optional<Vector3d>& heading, io::ObjectClass cls,
                                              const SE3d& T_x_c, ImageCut cut,
                                              std::array<bool, 3>& seen_whole) const {
  const std::vector<Vector3d>& points_x = set.pulled;
  std::optional<Vector3d> along = heading;
  if (!along && options_.noisy_vehicles_along_view && io::IsVehicle(cls) && !points_x.empty()) {
    // Too noisy for the L-shape: vehicles on a road mostly point the way the camera looks.
    Vector3d mean = Vector3d::Zero();
    for (const Vector3d& p : points_x) mean += p;
    mean /= static_cast<double>(points_x.size());
    if (options_.noise.DepthSigma((mean - T_x_c.translation()).norm()) > PullFloor(cls)) {
      along = Vector3d(T_x_c.so3() * Vector3d::UnitZ());
    }
  }
  auto fit = FitCuboidToPoints(points_x, up_x, along, options_.cuboid);
  if (!fit.ok()) return std::nullopt;
  Cuboid box = *fit;
  const auto prior = options_.complete_with_size_prior ? ClassSizePrior(cls) : std::nullopt;
  if (!prior) return box;
  if (!along) {
    // Without a heading the rectangle's longer side is taken as the length; a car seen from behind shows
    // only its width, so the side whose measured extent is closer (in ratio) to the prior width is the width.
    const double l = box.size.x();
    if (l > 0 && std::abs(std::log(l / prior->size.y())) < std::abs(std::log(l / prior->size.x()))) {
      const auto turned = FitCuboidToPoints(points_x, up_x, Vector3d(box.T_x_o.so3() * Vector3d::UnitZ()),
                                            options_.cuboid);
      if (turned.ok()) box = *turned;
    }
  }
  if (options_.noise_aware_extents && !set.raw.empty()) {
    // The orientation found, the extents come from the points as measured, through their noise.
    const auto refit = FitCuboidToPoints(set.raw, up_x, Vector3d(box.T_x_o.so3() * Vector3d::UnitX()),
                                         options_.cuboid, &set.noise);
    if (refit.ok()) box = *refit;
  }
  BoxView view;
  view.camera_x = T_x_c.translation();
  view.depth_sigma_m = options_.noise.DepthSigma((box.T_x_o.translation() - view.camera_x).norm());
  view.cut_top = cut.top;
  view.cut_bottom = cut.bottom;
  if (cut.left != cut.right) view.cut_side_x = T_x_c.so3() * Vector3d(cut.right ? 1.0 : -1.0, 0.0, 0.0);
  if (io::IsVehicle(cls)) view.min_seen_share = options_.min_seen_vehicle_side_share;
  CompleteWithPrior(box, prior->size, view, options_.seen_side_min_view_angle_deg * std::numbers::pi / 180.0,
                    PullFloor(cls), seen_whole);
  return box;
}

std::optional<SE3d> ObjectEstimator::AlignToModel(const Track& track, const std::vector<Vector3d>& p_c,
                                                  const SE3d& T_b_c_init, int* num_inliers, double* rmse_m) const {
  const std::vector<Vector3d> model = ModelPoints(track);
  if (model.size() < 3 || p_c.size() < 3) return std::nullopt;
  // At most ~400 query points, each paired with its nearest model point through an exact k-d tree.
  const size_t stride = std::max<size_t>(1, p_c.size() / 400);
  std::vector<Vector3d> query;
  for (size_t i = 0; i < p_c.size(); i += stride) query.push_back(p_c[i]);
  std::vector<float> model_f;
  model_f.reserve(3 * model.size());
  for (const Vector3d& m : model) {
    for (int k = 0; k < 3; ++k) model_f.push_back(static_cast<float>(m(k)));
  }
  const cvflann::Matrix<float> model_m(model_f.data(), model.size(), 3);
  cvflann::KDTreeSingleIndex<cvflann::L2_Simple<float>> tree(model_m, cvflann::KDTreeSingleIndexParams());
  tree.buildIndex();
  // For each query point moved by T_b_c: its nearest model point and the distance to it.
  std::vector<float> moved(3 * query.size()), dist_sq(query.size());
  std::vector<int> index(query.size());
  cvflann::Matrix<float> moved_m(moved.data(), query.size(), 3), dist_m(dist_sq.data(), query.size(), 1);
  cvflann::Matrix<int> index_m(index.data(), query.size(), 1);
  std::vector<std::pair<size_t, double>> pairs(query.size());
  auto nearest = [&](const SE3d& T_b_c) {
    for (size_t i = 0; i < query.size(); ++i) {
      const Vector3d q = T_b_c * query[i];
      for (int k = 0; k < 3; ++k) moved[3 * i + k] = static_cast<float>(q(k));
    }
    tree.knnSearch(moved_m, index_m, dist_m, 1, cvflann::SearchParams(cvflann::FLANN_CHECKS_UNLIMITED));
    for (size_t i = 0; i < query.size(); ++i) {
      const auto j = static_cast<size_t>(index[i]);
      pairs[i] = {j, (model[j] - T_b_c * query[i]).norm()};
    }
  };
  // A point fits the model within two voxels plus its depth noise.
  auto tolerance = [&](const Vector3d& q_c) {
    return 2.0 * track.voxel_m + 2.0 * options_.noise.DepthSigma(q_c.z());
  };

  SE3d T_b_c = T_b_c_init;
  for (int it = 0; it < options_.icp_iterations; ++it) {
    const double frac = 1.0 - static_cast<double>(it) / options_.icp_iterations;
    const double max_d = std::max(options_.icp_max_distance_m * frac, 2.0 * track.voxel_m);
    nearest(T_b_c);
    std::vector<Vector3d> src, dst;
    for (size_t i = 0; i < query.size(); ++i) {
      if (pairs[i].second <= std::max(max_d, tolerance(query[i]))) {
        src.push_back(query[i]);
        dst.push_back(model[pairs[i].first]);
      }
    }
    if (static_cast<int>(src.size()) < options_.min_inliers) return std::nullopt;
    const auto T = Align(src, dst);
    if (!T) return std::nullopt;
    const SE3d delta = *T * T_b_c.inverse();
    T_b_c = *T;
    if (delta.translation().norm() < 1e-5 && delta.so3().Log().norm() < 1e-6) break;
  }
  nearest(T_b_c);
  int inliers = 0;
  double sq = 0.0;
  for (size_t i = 0; i < query.size(); ++i) {
    const double d = pairs[i].second;
    if (d <= tolerance(query[i])) {
      ++inliers;
      sq += d * d;
    }
  }
  if (inliers < options_.min_inliers ||
      static_cast<double>(inliers) < options_.icp_min_inlier_ratio * static_cast<double>(query.size())) {
    return std::nullopt;
  }
  *num_inliers = inliers;
  *rmse_m = std::sqrt(sq / inliers);
  return T_b_c;
}

std::vector<Vector3d> ObjectEstimator::ModelPoints(const Track& track) {
  std::vector<Vector3d> points;
  points.reserve(track.model.size());
  for (const auto& [key, v] : track.model) points.push_back(v.Mean());
  return points;
}

ObjectEstimator::BoxPointSet ObjectEstimator::BoxPoints(const Track& track) const {
  BoxPointSet set;
  for (const auto& [key, v] : track.model) {
    set.raw.push_back(v.Mean());
    set.noise.push_back({v.sigma, v.ray});
  }
  set.pulled = PullTowardsMedian(set.raw, set.noise, options_.box_noise_pull, PullFloor(track.cls));
  return set;
}

double ObjectEstimator::VoxelSize(io::ObjectClass cls) const {
  const std::optional<SizePrior> prior = ClassSizePrior(cls);
  if (!prior) return options_.voxel_size_m;
  // The three faces of the prior box (all that one view can see of it) within max_model_points voxels.
  const Vector3d& s = prior->size;
  const double faces = s.x() * s.y() + s.x() * s.z() + s.y() * s.z();
  return std::max(options_.voxel_size_m, std::sqrt(faces / options_.max_model_points));
}

double ObjectEstimator::PullFloor(io::ObjectClass cls) const {
  const auto prior = options_.complete_with_size_prior ? ClassSizePrior(cls) : std::nullopt;
  if (!prior) return options_.voxel_size_m;
  return std::max(options_.voxel_size_m, options_.seen_side_max_noise_ratio * prior->size.head<2>().minCoeff());
}

void ObjectEstimator::AddToModel(Track& track, const std::vector<Vector3d>& p_c, const SE3d& T_w_c) const {
  if (p_c.empty()) return;
  const SE3d T_b_c = track.T_w_b.inverse() * T_w_c;
  std::vector<double> sigmas(p_c.size());
  for (size_t i = 0; i < p_c.size(); ++i) sigmas[i] = std::max(options_.noise.DepthSigma(p_c[i].z()), 1e-6);
  if (static_cast<int>(track.model.size()) >= options_.max_model_points) {
    // A full model makes room for a sharper view: voxels seen only through more than twice this view's
    // (median) depth noise, and coarser than a voxel, go.
    const double limit = std::max(2.0 * Median(sigmas), track.voxel_m);
    std::erase_if(track.model, [&](const auto& kv) { return kv.second.sigma > limit; });
  }
  for (size_t i = 0; i < p_c.size(); ++i) {
    const Vector3d p_b = T_b_c * p_c[i];
    const std::array<int, 3> key{static_cast<int>(std::floor(p_b.x() / track.voxel_m)),
                                 static_cast<int>(std::floor(p_b.y() / track.voxel_m)),
                                 static_cast<int>(std::floor(p_b.z() / track.voxel_m))};
    auto it = track.model.find(key);
    if (it == track.model.end()) {
      if (static_cast<int>(track.model.size()) >= options_.max_model_points) continue;
      it = track.model.emplace(key, Voxel{}).first;
      it->second.sigma = std::numeric_limits<double>::infinity();
    }
    Voxel& v = it->second;
    const double w = 1.0 / (sigmas[i] * sigmas[i]);
    v.sum += w * p_b;
    v.weight += w;
    if (sigmas[i] < v.sigma) {
      v.sigma = sigmas[i];
      v.ray = T_b_c.so3() * p_c[i].normalized();
    }
  }
}

void ObjectEstimator::UpdateBox(Track& track, const SE3d& T_w_c, ImageCut cut) const {
  const BoxPointSet points_b = BoxPoints(track);

  std::optional<Vector3d> motion_heading;
  const Vector3d d = track.displacement_b - track.up_b * track.up_b.dot(track.displacement_b);
  // Only a clear motion gives a heading: a parked car's position noise adds up as well.
  if (track.seen_moving && d.norm() >= options_.min_heading_displacement_m) motion_heading = d.normalized();

  // The heading (when known) orients the box until the object is confirmed; afterwards the orientation is
  // fixed to the object, since turning the box frame would read as object rotation.
  std::optional<Vector3d> heading;
  const bool keep_orientation = track.orientation_fixed;
  if (keep_orientation) {
    heading = track.T_b_o.so3() * Vector3d::UnitX();
  } else if (motion_heading) {
    heading = motion_heading;
    track.heading_from_motion = true;
  }
  std::array<bool, 3> seen_whole = keep_orientation ? track.side_seen_whole : std::array<bool, 3>{};
  const auto fit =
      FitBox(points_b, track.up_b, heading, track.cls, track.T_w_b.inverse() * T_w_c, cut, seen_whole);
  if (!fit) return;
  if (keep_orientation) track.side_seen_whole = seen_whole;
  Cuboid box = *fit;
  if (keep_orientation) {
    box.T_x_o.so3() = track.T_b_o.so3();
    if (track.orientation_fixed) {
      // Box refinements move the centre slowly, so that they do not read as object motion.
      const Vector3d shift = box.T_x_o.translation() - track.T_b_o.translation();
      const double max_shift = std::max(options_.max_centre_shift_m, options_.centre_shift_fraction * shift.norm());
      if (shift.norm() > max_shift) {
        box.T_x_o.translation() = track.T_b_o.translation() + shift * (max_shift / shift.norm());
      }
    }
  }
  track.T_b_o = box.T_x_o;
  track.size = box.size;
  if (track.frames_measured >= options_.confirm_frames) track.orientation_fixed = true;
}

ObjectEstimator::Track ObjectEstimator::NewTrack(ObjectId id, io::ObjectClass cls, const std::vector<Vector3d>& p_c,
                                                 const SE3d& T_w_c, TimeNs t_ns, ImageCut cut) const {
  Track track;
  track.id = id;
  track.cls = cls;
  track.voxel_m = VoxelSize(cls);
  track.filter = ObjectMotionFilter(options_.filter);
  const Vector3d up_w = options_.up_w ? *options_.up_w : Vector3d(T_w_c.so3() * Vector3d(0, -1, 0));
  BoxPointSet set;
  set.raw.reserve(p_c.size());
  set.noise.reserve(p_c.size());
  for (const Vector3d& p : p_c) {
    set.raw.push_back(T_w_c * p);
    set.noise.push_back({options_.noise.DepthSigma(p.z()), T_w_c.so3() * p.normalized()});
  }
  set.pulled = PullTowardsMedian(set.raw, set.noise, options_.box_noise_pull, PullFloor(cls));
  // The body frame is the first box: ground-aligned, origin at its centre.
  std::array<bool, 3> seen_whole{};  // not kept: the box may still turn
  if (const auto box = FitBox(set, up_w, std::nullopt, cls, T_w_c, cut, seen_whole)) {
    track.T_w_b = box->T_x_o;
    track.size = box->size;
  } else {
    Vector3d centroid = Vector3d::Zero();
    for (const Vector3d& p : set.raw) centroid += p;
    track.T_w_b = SE3d(geometry::SO3d(GroundRotation(up_w)), centroid / static_cast<double>(set.raw.size()));
  }
  track.up_b = track.T_w_b.so3().inverse() * up_w;
  track.up_w = up_w;
  AddToModel(track, p_c, T_w_c);
  track.frames_measured = 1;
  track.filter.Initialize(track.T_w_b, t_ns);
  return track;
}

ObjectEstimate ObjectEstimator::MakeEstimate(const Track& track, const SE3d& T_w_b, TimeNs t_ns,
                                             ObjectObservation observation) const {
  ObjectEstimate e;
  e.observation = observation;
  e.confirmed = track.orientation_fixed;
  e.stationary = track.stationary;
  ObjectState& s = e.state;
  s.id = track.id;
  s.cls = track.cls;
  s.t_ns = t_ns;
  s.T_w_o = T_w_b * track.T_b_o;
  e.T_w_b = T_w_b;
  e.T_b_o = track.T_b_o;
  s.size = track.size;
  // The filter tracks the body origin; a rigid body's box centre moves with v_b + omega x (c - b).
  s.omega_w = track.filter.AngularVelocityWorld();
  s.v_w = track.filter.LinearVelocityWorld() + s.omega_w.cross(T_w_b.so3() * track.T_b_o.translation());
  const SE3d T_o_b = track.T_b_o.inverse();
  s.points_o = ModelPoints(track);
  for (Vector3d& p : s.points_o) p = T_o_b * p;
  e.cuboid.T_x_o = s.T_w_o;
  e.cuboid.size = s.size;
  return e;
}

ObjectEstimator::Measured ObjectEstimator::Measure(ObjectId id, const ObjectSamples& samples,
                                                  const std::vector<PointCorrespondence>& corr,
                                                  const ObjectFrameInput& frame, Track* existing,
                                                  uint64_t stream) const {
  Measured result;
  std::vector<Vector3d> p_c;
  p_c.reserve(samples.samples.size());
  for (const Sample& s : samples.samples) p_c.push_back(camera_.Unproject(s.uv, s.z));
  const auto cls_it = frame.classes.find(id);
  const io::ObjectClass cls = cls_it != frame.classes.end() ? cls_it->second : io::ObjectClass::kUnknown;

  ObjectObservation observation = ObjectObservation::kNew;
  std::optional<SE3d> H_w;
  int num_inliers = 0;
  double rmse = 0.0;
  if (existing) {
    Track& track = *existing;
    if (cls != io::ObjectClass::kUnknown) track.cls = cls;
    std::optional<SE3d> T_w_b_new;
    if (track.lost_frames == 0) {
      std::vector<int> inliers;
      std::vector<double> inlier_chi2;
      if (const auto T_cur_prev = EstimateMotion(corr, stream, &inliers, &inlier_chi2, &rmse)) {
        num_inliers = static_cast<int>(inliers.size());
        const SE3d T_static = frame.T_w_c.inverse() * prev_T_w_c_;
        if (HoldStationary(track, MotionLikelihoodRatio(corr, inliers, inlier_chi2, T_static))) {
          H_w = SE3d();
        } else {
          H_w = frame.T_w_c * *T_cur_prev * prev_T_w_c_.inverse();
          if (options_.planar_motion) {
            H_w = PlanarMotion(*H_w, track.up_w, corr, inliers, prev_T_w_c_, frame.T_w_c);
          }
        }
        T_w_b_new = *H_w * track.T_w_b;
        observation = ObjectObservation::kTracked;
      }
    }
    if (!T_w_b_new) {
      const bool keep_hold = options_.refound_keeps_hold && track.stationary;
      const SE3d T_w_b_pred = track.filter.PredictPose(frame.t_ns);
      if (const auto T_b_c = AlignToModel(track, p_c, T_w_b_pred.inverse() * frame.T_w_c, &num_inliers, &rmse)) {
        // A held object that its model fits stays held: ICP on the few or one-faced points of a parked car
        // slides along it by more than the depth noise, so its pose is no evidence of motion; tracked frames
        // are. Any other refound pose must keep an object on the ground upright.
        const SE3d T_w_b = keep_hold ? track.T_w_b : frame.T_w_c * T_b_c->inverse();
        const auto upright = [&] {
          const double tilt = std::acos(std::clamp((T_w_b.so3() * track.up_b).dot(track.up_w), -1.0, 1.0));
          return !options_.planar_motion || tilt <= options_.max_tilt_deg * std::numbers::pi / 180.0;
        };
        if (keep_hold || upright()) {
          T_w_b_new = T_w_b;
          observation = ObjectObservation::kRefound;
          if (track.lost_frames == 0) H_w = keep_hold ? SE3d() : T_w_b * track.T_w_b.inverse();
        }
      }
    }
    bool restart_filter = false;
    if (T_w_b_new) {
      const double dt = NsToSeconds(frame.t_ns - prev_t_ns_) * (1 + track.lost_frames);
      const double max_rate =
          io::IsVehicle(track.cls) ? options_.max_vehicle_turn_rate_rad_s : options_.max_turn_rate_rad_s;
      if ((track.T_w_b.so3().inverse() * T_w_b_new->so3()).Angle() > max_rate * dt) {
        T_w_b_new.reset();
      } else if (options_.motion_gate_chi2 > 0.0 && track.frames_measured >= options_.gate_after_frames &&
                 track.filter.InnovationChi2(*T_w_b_new, frame.t_ns) > options_.motion_gate_chi2) {
        if (++track.gate_rejections <= options_.gate_reset_frames) {
          T_w_b_new.reset();
        } else {
          restart_filter = true;
        }
      }
    }
    if (T_w_b_new && !restart_filter) track.gate_rejections = 0;
    if (T_w_b_new) {
      track.displacement_b += (track.T_w_b.inverse() * *T_w_b_new).translation();
      track.T_w_b = *T_w_b_new;
      AddToModel(track, p_c, frame.T_w_c);
      ++track.frames_measured;
      track.lost_frames = 0;
      if (restart_filter) {
        track.filter.Initialize(track.T_w_b, frame.t_ns);
        track.gate_rejections = 0;
      } else {
        // The pose is as good as the depth of its inliers: sigma_z / sqrt(n) in translation, over the
        // box's half length in rotation (RGB-D people at 3 m: a millimetre; SGBM cars at 30 m: 0.1 m).
        const double distance = (frame.T_w_c.inverse() * track.T_w_b * track.T_b_o).translation().norm();
        const double sigma_t = std::max(options_.noise.DepthSigma(distance), 1e-4) /
                               std::sqrt(static_cast<double>(std::max(num_inliers, 1)));
        const double sigma_r = sigma_t / std::max(0.5 * track.size.head<2>().maxCoeff(), 0.1);
        Vector6d sigma;
        sigma << sigma_t, sigma_t, sigma_t, sigma_r, sigma_r, sigma_r;
        track.filter.Update(track.T_w_b, frame.t_ns, Matrix6d(sigma.cwiseProduct(sigma).asDiagonal()));
      }
      UpdateBox(track, frame.T_w_c, samples.cut);
    } else if (track.lost_frames == 0 || !MovesRigidly(corr, stream)) {
      // Seen, but neither tracked nor aligned to its model: predicted like a lost object.
      return result;
    } else {
      // Lost and out of its model's reach, yet moving rigidly from the previous frame: the object is started
      // again from this frame, as it would be once dropped. A new object that moves fast has no velocity
      // to be predicted by, and a distant one too few points for ICP to hold it to its model.
      existing = nullptr;
      observation = ObjectObservation::kNew;
      H_w.reset();
      num_inliers = 0;
      rmse = 0.0;
    }
  }
  Track* track = existing;
  if (!track) {
    result.created = NewTrack(id, cls, p_c, frame.T_w_c, frame.t_ns, samples.cut);
    track = &*result.created;
  }
  const SE3d T_w_b_out = options_.smooth_pose ? track->filter.T_w_o() : track->T_w_b;
  ObjectEstimate e = MakeEstimate(*track, T_w_b_out, frame.t_ns, observation);
  if (!samples.cut.any()) e.image_box = samples.image_box;
  e.num_points = static_cast<int>(p_c.size());
  e.num_correspondences = static_cast<int>(corr.size());
  e.num_inliers = num_inliers;
  e.rmse_m = rmse;
  if (H_w && track->last_T_w_o) {
    e.H_w = H_w;
    e.motion_o = track->last_T_w_o->inverse() * *H_w * *track->last_T_w_o;
  }
  track->last_T_w_o = e.state.T_w_o;
  result.estimate = std::move(e);
  return result;
}

std::vector<ObjectEstimate> ObjectEstimator::Process(const ObjectFrameInput& frame) {
  const cv::Size size(camera_.width, camera_.height);
  DYNOFLOW_CHECK(frame.instance_mask.type() == CV_32SC1 && frame.instance_mask.size() == size)
      << "the instance mask must be CV_32S of the camera's size";
  DYNOFLOW_CHECK(frame.depth.type() == CV_32FC1 && frame.depth.size() == size)
      << "the depth must be CV_32F of the camera's size";
  DYNOFLOW_CHECK(frame.flow.empty() || (frame.flow.type() == CV_32FC2 && frame.flow.size() == size))
      << "the flow must be CV_32FC2 of the camera's size";
  DYNOFLOW_CHECK(!has_prev_ || frame.t_ns > prev_t_ns_) << "frame times must increase";

  const std::map<ObjectId, ObjectSamples> cur = SampleObjects(frame.instance_mask, frame.depth);
  std::map<ObjectId, std::vector<PointCorrespondence>> correspondences = Correspondences(frame, cur);

  // The instances are measured independently, in parallel. Each tracked one's RANSAC draws from its own
  // stream, numbered in id order as the instances were measured one after another.
  struct Work {
    ObjectId id;
    const ObjectSamples* samples = nullptr;
    const std::vector<PointCorrespondence>* correspondences = nullptr;
    Track* track = nullptr;  // nullptr: a new object
    uint64_t stream = 0;
    Measured result;
  };
  std::vector<Work> work;
  work.reserve(cur.size());
  for (const auto& [id, samples] : cur) {
    Work& w = work.emplace_back();
    w.id = id;
    w.samples = &samples;
    w.correspondences = &correspondences[id];
    if (const auto it = tracks_.find(id); it != tracks_.end()) {
      w.track = &it->second;
      if (w.track->lost_frames == 0 && static_cast<int>(w.correspondences->size()) >= options_.min_inliers) {
        w.stream = rng_state_++;
      }
    }
  }
  // Lost tracks followed from the previous frame draw after the others.
  for (Work& w : work) {
    if (w.track && w.track->lost_frames > 0 && static_cast<int>(w.correspondences->size()) >= options_.min_inliers) {
      w.stream = rng_state_++;
    }
  }
  tbb::parallel_for(size_t{0}, work.size(), [&](size_t i) {
    Work& w = work[i];
    w.result = Measure(w.id, *w.samples, *w.correspondences, frame, w.track, w.stream);
  });

  std::vector<ObjectEstimate> out;
  std::set<ObjectId> measured;
  for (Work& w : work) {
    if (!w.result.estimate) continue;
    if (w.result.created) tracks_.insert_or_assign(w.id, std::move(*w.result.created));
    measured.insert(w.id);
    out.push_back(std::move(*w.result.estimate));
  }

  // Objects not measured in this frame: predicted, and dropped after max_lost_frames.
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& track = it->second;
    if (measured.contains(it->first)) {
      ++it;
      continue;
    }
    if (++track.lost_frames > options_.max_lost_frames) {
      it = tracks_.erase(it);
      continue;
    }
    track.filter.Predict(frame.t_ns);
    ObjectEstimate e = MakeEstimate(track, track.filter.T_w_o(), frame.t_ns, ObjectObservation::kPredicted);
    track.last_T_w_o = e.state.T_w_o;
    out.push_back(std::move(e));
    ++it;
  }
  std::sort(out.begin(), out.end(),
            [](const ObjectEstimate& a, const ObjectEstimate& b) { return a.state.id < b.state.id; });

  has_prev_ = true;
  prev_t_ns_ = frame.t_ns;
  prev_mask_ = frame.instance_mask.clone();
  prev_depth_ = frame.depth.clone();
  prev_T_w_c_ = frame.T_w_c;
  prev_samples_ = cur;
  return out;
}

}  // namespace dynoflow::tracking
