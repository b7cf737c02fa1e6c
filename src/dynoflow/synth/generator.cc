#include "dynoflow/synth/generator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dynoflow/common/check.h"
#include "dynoflow/common/error.h"
#include "dynoflow/synth/buffers.h"
#include "dynoflow/synth/random.h"

namespace dynoflow::synth {

using geometry::SE3d;

namespace {

constexpr double kImuRateHz = 200.0;
constexpr TimeNs kImuPeriodNs = 5'000'000;
// Random streams beyond the preset's (see presets.h).
constexpr uint64_t kImuStream = 10;
constexpr uint64_t kImageNoiseStream = 1000;

// Moving at a frame: faster than 5 cm/s or 0.01 rad/s, measured over +-10 ms.
constexpr double kMovingSpeed = 0.05, kMovingRate = 0.01, kMovingDt = 0.01;

std::pair<std::string, bool> SplitPreset(const std::string& name) {
  const std::string suffix = "_static";
  if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    return {name.substr(0, name.size() - suffix.size()), false};
  }
  return {name, true};
}

}  // namespace

Status SynthOptions::Validate() const {
  const auto& names = PresetNames();
  if (std::find(names.begin(), names.end(), preset) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    return Status::Error("unknown synth preset '" + preset + "' (expected one of " + list + ")");
  }
  if (frames < 1 || frames > kMaxFrames) {
    return Status::Error("synth frames must be in [1, " + std::to_string(kMaxFrames) + "], got " +
                         std::to_string(frames));
  }
  for (double v : {gyro_noise_density, gyro_random_walk, accel_noise_density, accel_random_walk}) {
    if (!std::isfinite(v) || v < 0.0) return Status::Error("synth IMU noise densities must be finite and >= 0");
  }
  if (!gyro_bias.allFinite() || !accel_bias.allFinite()) return Status::Error("synth IMU biases must be finite");
  if (!std::isfinite(image_noise_sigma) || image_noise_sigma < 0.0 || image_noise_sigma > 50.0) {
    return Status::Error("synth image_noise_sigma must be in [0, 50] grey levels");
  }
  return Status::Ok();
}

const std::vector<std::string>& PresetNames() {
  static const std::vector<std::string> kNames{"driving", "driving_static", "junction", "junction_static",
                                               "indoor",  "indoor_static",  "aerial",   "aerial_static"};
  return kNames;
}

SceneGenerator::SceneGenerator(const SynthOptions& options) : options_(options) {
  if (const Status status = options.Validate(); !status.ok()) throw InputError(status.message());
  const auto [base, with_movers] = SplitPreset(options.preset);
  preset_ = BuildPreset(base, with_movers, options.seed, options.frames);

  info_.dataset_type = "dynoflow";
  info_.num_frames = static_cast<size_t>(options.frames);
  info_.left = preset_.camera;
  if (preset_.baseline_m) {
    info_.stereo = geometry::StereoRig{preset_.camera, preset_.camera,
                                       SE3d(geometry::SO3d(), Eigen::Vector3d(*preset_.baseline_m, 0, 0))};
  }
  info_.depth_scale = preset_.depth_scale;
  info_.has_imu = true;
  info_.imu_noise = {options.gyro_noise_density, options.gyro_random_walk, options.accel_noise_density,
                     options.accel_random_walk, kImuRateHz};
  info_.T_b_c = preset_.rig.T_b_c;
  info_.has_gt_poses = info_.has_gt_objects = info_.has_masks = info_.has_flow = true;
  info_.t_begin_ns = FrameTime(0);
  info_.t_end_ns = FrameTime(options.frames - 1);

  // Discrete-time noise of the continuous densities: white noise sigma_d = density * sqrt(rate), bias
  // random walk per step = density * sqrt(dt).
  Rng rng(MixSeed(options.seed, kImuStream));
  const double sqrt_rate = std::sqrt(kImuRateHz), sqrt_dt = 1.0 / sqrt_rate;
  ImuBias bias{options.gyro_bias, options.accel_bias};
  auto normal3 = [&rng]() { return Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()); };
  for (TimeNs t = 0; t <= info_.t_end_ns; t += kImuPeriodNs) {
    const RigState s = Rig(t);
    const Eigen::Matrix3d R_b_w = s.T_w_b.rotationMatrix().transpose();
    io::ImuSample sample;
    sample.t_ns = t;
    sample.gyro = s.omega_b + bias.gyro + options.gyro_noise_density * sqrt_rate * normal3();
    sample.accel = R_b_w * (s.a_w - kGravityW) + bias.accel + options.accel_noise_density * sqrt_rate * normal3();
    imu_.push_back(sample);
    biases_.push_back(bias);
    bias.gyro += options.gyro_random_walk * sqrt_dt * normal3();
    bias.accel += options.accel_random_walk * sqrt_dt * normal3();
  }
}

TimeNs SceneGenerator::FrameTime(int k) const { return SecondsToNs(k / preset_.rate_hz); }

RigState SceneGenerator::Rig(TimeNs t) const { return preset_.rig.Eval(NsToSeconds(t)); }

std::vector<SceneGenerator::ObjectInfo> SceneGenerator::Objects() const {
  std::vector<ObjectInfo> out;
  for (const SceneObject& o : preset_.scene.objects) {
    if (o.id.value() > 0) out.push_back({o.id, o.cls, o.size, o.mover});
  }
  return out;
}

const SceneObject& SceneGenerator::Object(ObjectId id) const {
  DYNOFLOW_CHECK(id.value() > 0 && id.value() < static_cast<int64_t>(preset_.scene.objects.size()))
      << "no object " << id;
  return preset_.scene.objects[static_cast<size_t>(id.value())];
}

SE3d SceneGenerator::ObjectPose(ObjectId id, TimeNs t) const { return Object(id).pose(NsToSeconds(t)); }

ViewPose SceneGenerator::PoseAt(int k) const {
  const double t = NsToSeconds(FrameTime(k));
  ViewPose pose;
  pose.T_w_c = preset_.rig.Eval(t).T_w_c;
  for (const SceneObject& o : preset_.scene.objects) {
    pose.T_w_o.push_back(o.pose ? o.pose(t) : SE3d());
    pose.active.push_back(o.Active(t));
  }
  return pose;
}

io::FrameInput SceneGenerator::Render(int k) const {
  DYNOFLOW_CHECK(k >= 0 && k < options_.frames) << "frame " << k << " of " << options_.frames;
  const geometry::PinholeCamera& cam = preset_.camera;
  const Scene& scene = preset_.scene;
  io::FrameInput f;
  f.id = FrameId(k);
  f.t_ns = FrameTime(k);
  const ViewPose now = PoseAt(k);
  f.T_w_c_gt = now.T_w_c;
  // Scratch views per thread: Render is const and may run on several threads at once.
  thread_local ViewResult left, right;
  RenderView(scene, cam, now, {options_.image_noise_sigma, MixSeed(options_.seed, kImageNoiseStream + 2 * k)}, &left);
  f.left = left.image;
  if (info_.stereo) {
    ViewPose right_pose = now;
    right_pose.T_w_c = now.T_w_c * info_.stereo->T_l_r;
    RenderView(scene, cam, right_pose,
               {options_.image_noise_sigma, MixSeed(options_.seed, kImageNoiseStream + 2 * k + 1)}, &right);
    f.right = right.image;
  }

  f.depth = NewImage(cam.height, cam.width, CV_32F);
  const float max_depth = static_cast<float>(preset_.max_depth_m);
  f.instance_mask = NewImage(cam.height, cam.width, CV_32S);
  const size_t n_obj = scene.objects.size();
  std::vector<int> visible(n_obj, 0), x0(n_obj, cam.width), y0(n_obj, cam.height), x1(n_obj, -1), y1(n_obj, -1);
  for (int v = 0; v < cam.height; ++v) {
    const float* d = left.depth.ptr<float>(v);
    const int* o = left.object.ptr<int>(v);
    float* depth = f.depth.ptr<float>(v);
    int* mask = f.instance_mask.ptr<int>(v);
    for (int u = 0; u < cam.width; ++u) {
      depth[u] = d[u] <= max_depth ? d[u] : 0.0f;
      const int id = o[u] < 0 ? 0 : static_cast<int>(scene.objects[o[u]].id.value());
      mask[u] = id;
      if (id > 0) {
        ++visible[o[u]];
        x0[o[u]] = std::min(x0[o[u]], u), x1[o[u]] = std::max(x1[o[u]], u);
        y0[o[u]] = std::min(y0[o[u]], v), y1[o[u]] = std::max(y1[o[u]], v);
      }
    }
  }
  std::optional<std::vector<SE3d>> to_next, to_prev;
  if (k + 1 < options_.frames) to_next = PointMotions(now, PoseAt(k + 1));
  if (k > 0) to_prev = PointMotions(now, PoseAt(k - 1));
  Flows(cam, left, to_next ? &*to_next : nullptr, to_prev ? &*to_prev : nullptr, &f.flow_fw, &f.flow_bw);

  const auto up_to = [](const io::ImuSample& s, TimeNs t) { return s.t_ns <= t; };
  const auto first = k > 0 ? std::lower_bound(imu_.begin(), imu_.end(), FrameTime(k - 1), up_to) : imu_.begin();
  f.imu.assign(first, std::lower_bound(first, imu_.end(), f.t_ns, up_to));

  const SE3d T_c_w = now.T_w_c.inverse();
  const double t = NsToSeconds(f.t_ns);
  const cv::Rect2d image(-0.5, -0.5, cam.width, cam.height);
  for (size_t i = 1; i < n_obj; ++i) {
    const SceneObject& o = scene.objects[i];
    if (!now.active[i] || visible[i] < kMinVisiblePixels) continue;
    io::ObjectGt g;
    g.id = o.id;
    g.cls = o.cls;
    g.size = o.size;
    g.T_w_o = now.T_w_o[i];
    g.T_c_o = T_c_w * now.T_w_o[i];
    if (o.mover) {
      const SE3d before = o.pose(t - kMovingDt), after = o.pose(t + kMovingDt);
      const double speed = (after.translation() - before.translation()).norm() / (2 * kMovingDt);
      const double rate = (before.so3().inverse() * after.so3()).Angle() / (2 * kMovingDt);
      g.moving = speed > kMovingSpeed || rate > kMovingRate;
    }
    g.box2d = cv::Rect2d(x0[i], y0[i], x1[i] + 1 - x0[i], y1[i] + 1 - y0[i]);
    // Object frame axes: x length, y height, z width.
    const Eigen::Vector3d half(o.size.x() / 2, o.size.z() / 2, o.size.y() / 2);
    if (const auto projected = ProjectBox(cam, g.T_c_o, half); projected && projected->bounds.area() > 0) {
      g.truncation = std::clamp(1.0 - (projected->bounds & image).area() / projected->bounds.area(), 0.0, 1.0);
    }
    // KITTI occlusion levels from the hidden share of the object's in-image footprint.
    const double hidden = 1.0 - static_cast<double>(visible[i]) / std::max(1, left.footprint[i]);
    g.occlusion = hidden < 0.1 ? 0 : hidden < 0.5 ? 1 : 2;
    f.objects_gt.push_back(g);
  }
  return f;
}

}  // namespace dynoflow::synth
