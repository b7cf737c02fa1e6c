#include "dynoflow/io/dynoflow_sequence.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "dynoflow/common/check.h"
#include "dynoflow/common/error.h"
#include "dynoflow/common/yaml_options.h"
#include "dynoflow/io/image_io.h"
#include "dynoflow/io/readers.h"
#include "dynoflow/io/text_format.h"
#include "dynoflow/io/text_parse.h"
#include "dynoflow/io/trajectory.h"

namespace dynoflow::io {
namespace {

namespace fs = std::filesystem;
using Matrix34 = Eigen::Matrix<double, 3, 4>;

constexpr char kImuHeader[] = "#t_ns,gx,gy,gz,ax,ay,az";

std::string FrameName(size_t frame, const char* extension) { return fmt::format("{:06d}{}", frame, extension); }

// K [I | (tx, 0, 0)]: the KITTI projection matrix of a rectified camera displaced by -tx along x.
Matrix34 ProjectionMatrix(const geometry::PinholeCamera& camera, double tx) {
  Matrix34 P = Matrix34::Zero();
  P.leftCols<3>() = camera.K();
  P(0, 3) = camera.fx * tx;
  return P;
}

void AppendCalibRow(std::string& out, const char* key, const Matrix34& P) {
  out += key;
  out += ':';
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) fmt::format_to(std::back_inserter(out), " {}", P(r, c));
  }
  out += '\n';
}

// KITTI's rotation_y: the heading (object x axis) seen from above the camera's x-z plane, 0 along camera x.
double YawAboutCameraY(const Eigen::Matrix3d& R_c_o) { return std::atan2(-R_c_o(2, 0), R_c_o(0, 0)); }

geometry::SE3d PoseFromYaw(double ry, const Eigen::Vector3d& t_c_o) {
  return geometry::SE3d(Eigen::Matrix3d(Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY())), t_c_o);
}

// ---- reading

struct Calibration {
  Matrix34 P0;
  std::optional<Matrix34> P1;
  std::optional<double> depth_scale;
  std::optional<geometry::SE3d> T_b_c;
};

Calibration ReadCalibration(const fs::path& file) {
  Calibration calib;
  std::optional<Matrix34> P0;
  std::set<std::string> seen;
  for (const auto& line : ReadTextLines(file)) {
    const size_t colon = line.text.find(':');
    if (colon == std::string::npos) throw InputError(file, line.number, "expected 'KEY: numbers'");
    const auto key_fields = SplitFields(std::string_view(line.text).substr(0, colon));
    const std::string key = key_fields.size() == 1 ? key_fields.front() : line.text.substr(0, colon);
    if (key != "P0" && key != "P1" && key != "depth_scale" && key != "T_b_c") {
      throw InputError(file, line.number, fmt::format("unknown key '{}' (expected P0, P1, depth_scale or T_b_c)", key));
    }
    if (!seen.insert(key).second) throw InputError(file, line.number, fmt::format("'{}' given twice", key));
    const TextLine values{line.number, line.text.substr(colon + 1)};
    if (key == "depth_scale") {
      calib.depth_scale = ParseDoubles(values, file, 1)[0];
      if (!(*calib.depth_scale > 0)) throw InputError(file, line.number, "depth_scale must be > 0");
    } else if (key == "T_b_c") {
      calib.T_b_c = ParsePose3x4(ParseDoubles(values, file, 12), 0, file, line.number);
    } else if (key == "P0") {
      P0 = ToMatrix3x4(ParseDoubles(values, file, 12));
    } else {
      calib.P1 = ToMatrix3x4(ParseDoubles(values, file, 12));
    }
  }
  if (!P0) throw InputError(file, "missing 'P0:' (12 numbers, 3x4 row-major)");
  calib.P0 = *P0;
  return calib;
}

// The intrinsics of P = K [I | (tx, 0, 0)] with zero skew; anything else is an error naming `key`.
geometry::PinholeCamera CameraFromProjection(const Matrix34& P, const fs::path& file, const char* key) {
  constexpr double kTol = 1e-9;
  const bool structure_ok = P(0, 0) > 0 && P(1, 1) > 0 && std::abs(P(0, 1)) < kTol && std::abs(P(1, 0)) < kTol &&
                            std::abs(P(2, 0)) < kTol && std::abs(P(2, 1)) < kTol && std::abs(P(2, 2) - 1) < kTol &&
                            std::abs(P(1, 3)) < kTol && std::abs(P(2, 3)) < kTol;
  if (!structure_ok) {
    throw InputError(file, fmt::format("'{}:' must be a rectified projection K [I | (tx, 0, 0)]: 'fx 0 cx tx 0 fy cy 0 "
                                       "0 0 1 0' with fx, fy > 0",
                                       key));
  }
  geometry::PinholeCamera camera;
  camera.fx = P(0, 0);
  camera.fy = P(1, 1);
  camera.cx = P(0, 2);
  camera.cy = P(1, 2);
  return camera;
}

// Files named <digits><extension> in `dir` by frame index; where one index has several extensions, the
// earliest in `extensions` wins.
std::map<size_t, fs::path> ListFrameFiles(const fs::path& dir, const std::vector<std::string>& extensions) {
  std::map<size_t, std::pair<size_t, fs::path>> found;  // index -> (extension rank, file)
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const fs::path& file = it->path();
    const auto ext = std::find(extensions.begin(), extensions.end(), file.extension().string());
    const std::string stem = file.stem().string();
    size_t index = 0;
    const auto [ptr, parse_ec] = std::from_chars(stem.data(), stem.data() + stem.size(), index);
    if (ext == extensions.end() || stem.empty() || parse_ec != std::errc() || ptr != stem.data() + stem.size()) {
      continue;
    }
    const size_t rank = static_cast<size_t>(ext - extensions.begin());
    const auto [entry, inserted] = found.try_emplace(index, rank, file);
    if (inserted) continue;
    if (entry->second.first == rank) {
      throw InputError(file, fmt::format("same frame index as {}", entry->second.second.filename().string()));
    }
    if (rank < entry->second.first) entry->second = {rank, file};
  }
  if (ec) throw InputError(dir, "cannot list folder: " + ec.message());
  std::map<size_t, fs::path> files;
  for (auto& [index, ranked] : found) files.emplace(index, std::move(ranked.second));
  return files;
}

// Every frame in [first, last) must have a file and no file may lie outside [0, num_frames).
void RequireFrames(const std::map<size_t, fs::path>& files, const fs::path& dir, const char* extension, size_t first,
                   size_t last, size_t num_frames) {
  for (size_t k = first; k < last; ++k) {
    if (files.count(k) == 0) {
      throw InputError(dir / FrameName(k, extension),
                       fmt::format("file not found (expected one file per frame {}..{})", first, last - 1));
    }
  }
  for (const auto& [k, file] : files) {
    if (k >= num_frames) {
      throw InputError(file, fmt::format("frame index {} out of range: times.txt has {} frames", k, num_frames));
    }
  }
}

// One file per frame: as many as frames, numbered from 0.
std::map<size_t, fs::path> ListAllFrames(const fs::path& dir, const std::vector<std::string>& extensions,
                                         size_t num_frames) {
  auto files = ListFrameFiles(dir, extensions);
  if (files.size() != num_frames) {
    throw InputError(dir, fmt::format("has {} files, expected one per frame ({})", files.size(), num_frames));
  }
  RequireFrames(files, dir, extensions.front().c_str(), 0, num_frames, num_frames);
  return files;
}

std::vector<ImuSample> ReadImuCsv(const fs::path& file) {
  std::vector<ImuSample> samples;
  for (const auto& line : ReadTextLines(file)) {
    const auto fields = SplitFields(line.text, ',');
    if (fields.size() != 7) {
      throw InputError(file, line.number,
                       fmt::format("expected 7 columns (t_ns,gx,gy,gz,ax,ay,az), got {}", fields.size()));
    }
    ImuSample s;
    s.t_ns = ParseInt(fields[0], file, line.number);
    for (int k = 0; k < 3; ++k) {
      s.gyro[k] = ParseDouble(fields[1 + k], file, line.number);
      s.accel[k] = ParseDouble(fields[4 + k], file, line.number);
    }
    if (!samples.empty() && s.t_ns <= samples.back().t_ns) {
      throw InputError(file, line.number,
                       fmt::format("t_ns {} is not after the previous sample ({}): times must increase strictly",
                                   s.t_ns, samples.back().t_ns));
    }
    samples.push_back(s);
  }
  return samples;
}

ImuNoise ReadImuYaml(const fs::path& file) {
  YamlOptionsReader yaml(file);
  ImuNoise noise;
  noise.rate_hz = yaml.Require<double>("rate_hz");
  noise.gyro_noise_density = yaml.Require<double>("gyro_noise_density");
  noise.gyro_random_walk = yaml.Require<double>("gyro_random_walk");
  noise.accel_noise_density = yaml.Require<double>("accel_noise_density");
  noise.accel_random_walk = yaml.Require<double>("accel_random_walk");
  yaml.CheckAllKeysUsed();
  if (!(noise.rate_hz > 0)) throw InputError(file, "rate_hz must be > 0");
  if (!(noise.gyro_noise_density >= 0 && noise.gyro_random_walk >= 0 && noise.accel_noise_density >= 0 &&
        noise.accel_random_walk >= 0)) {
    throw InputError(file, "noise densities and random walks must be >= 0");
  }
  return noise;
}

class DynoflowSequence : public Dataset {
 public:
  DynoflowSequence(const fs::path& path, const DatasetOptions& options);
  const SequenceInfo& Info() const override { return info_; }
  FrameInput Load(size_t i) const override;

 private:
  // Empty paths: that frame has no such file.
  struct FrameFiles {
    fs::path left, right, depth, mask, flow_fw, flow_bw;
  };

  void ReadObjects();
  void CheckSize(const cv::Mat& image, const fs::path& file) const;

  SequenceInfo info_;
  bool skip_images_ = false;
  bool skip_flow_ = false;
  std::vector<TimeNs> times_;
  std::vector<FrameFiles> files_;
  std::vector<std::optional<geometry::SE3d>> T_w_c_;
  std::vector<std::vector<ObjectGt>> objects_;
  std::vector<ImuSample> imu_;
};

DynoflowSequence::DynoflowSequence(const fs::path& path, const DatasetOptions& options)
    : skip_images_(options.skip_images), skip_flow_(options.skip_flow) {
  RequireDirectory(path);
  const fs::path calib_file = path / "calib.txt";
  const Calibration calib = ReadCalibration(calib_file);

  const fs::path times_file = path / "times.txt";
  times_ = ReadTimes(times_file);
  const size_t n = times_.size();
  if (n == 0) throw InputError(times_file, "no times: the sequence has no frames");

  const fs::path image_0 = path / "image_0";
  RequireDirectory(image_0);
  const auto left_files = ListFrameFiles(image_0, {".png"});
  if (left_files.size() != n) {
    throw InputError(times_file, fmt::format("has {} times but image_0/ has {} images", n, left_files.size()));
  }
  RequireFrames(left_files, image_0, ".png", 0, n, n);
  files_.resize(n);
  for (size_t k = 0; k < n; ++k) files_[k].left = left_files.at(k);

  info_.dataset_type = "dynoflow";
  info_.path = path;
  info_.num_frames = n;
  info_.t_begin_ns = times_.front();
  info_.t_end_ns = times_.back();
  info_.left = CameraFromProjection(calib.P0, calib_file, "P0");
  if (std::abs(calib.P0(0, 3)) > 1e-9) throw InputError(calib_file, "'P0:' must be K [I | 0] (last column zero)");
  const cv::Mat first = ReadImage(files_[0].left);
  info_.left.width = first.cols;
  info_.left.height = first.rows;

  if (fs::is_directory(path / "image_1")) {
    if (!calib.P1) throw InputError(calib_file, "image_1/ exists but there is no 'P1:' line");
    const auto right_files = ListAllFrames(path / "image_1", {".png"}, n);
    for (size_t k = 0; k < n; ++k) files_[k].right = right_files.at(k);
    geometry::StereoRig rig;
    rig.left = info_.left;
    rig.right = CameraFromProjection(*calib.P1, calib_file, "P1");
    rig.right.width = info_.left.width;
    rig.right.height = info_.left.height;
    const double baseline = -(*calib.P1)(0, 3) / rig.right.fx;
    if (!(baseline > 0)) throw InputError(calib_file, "'P1:' must have P1(0,3) = -fx * baseline < 0");
    rig.T_l_r = geometry::SE3d(geometry::SO3d(), Eigen::Vector3d(baseline, 0, 0));
    if (!rig.IsRectified(1e-9)) {
      throw InputError(calib_file, "'P0:' and 'P1:' must share fx, fy and cy (a rectified pair)");
    }
    info_.stereo = rig;
  }

  if (fs::is_directory(path / "depth")) {
    if (!calib.depth_scale) {
      throw InputError(calib_file,
                       "depth/ exists but there is no 'depth_scale:' line (raw / depth_scale = metres, e.g. 1000 for "
                       "millimetres, 256 for KITTI-style depth)");
    }
    info_.depth_scale = calib.depth_scale;
    const auto depth_files = ListAllFrames(path / "depth", {".png"}, n);
    for (size_t k = 0; k < n; ++k) files_[k].depth = depth_files.at(k);
  }

  if (fs::is_directory(path / "semantic")) {
    const auto mask_files = ListAllFrames(path / "semantic", {".png", ".txt"}, n);
    for (size_t k = 0; k < n; ++k) files_[k].mask = mask_files.at(k);
    info_.has_masks = true;
  }

  // Forward flow exists for frames 0..n-2 (and may for the last); backward flow for 1..n-1 (and may for 0).
  if (fs::is_directory(path / "flow")) {
    const auto flow_files = ListFrameFiles(path / "flow", {".flo"});
    RequireFrames(flow_files, path / "flow", ".flo", 0, n - 1, n);
    for (const auto& [k, file] : flow_files) files_[k].flow_fw = file;
    info_.has_flow = true;
  }
  if (fs::is_directory(path / "flow_bw")) {
    const auto flow_files = ListFrameFiles(path / "flow_bw", {".flo"});
    RequireFrames(flow_files, path / "flow_bw", ".flo", 1, n, n);
    for (const auto& [k, file] : flow_files) files_[k].flow_bw = file;
    info_.has_flow = true;
  }

  T_w_c_.resize(n);
  if (fs::exists(path / "pose_gt.txt")) {
    for (const auto& [frame, T_w_c] : ReadPoseGt(path / "pose_gt.txt", static_cast<int64_t>(n))) {
      T_w_c_[frame] = T_w_c;
      info_.has_gt_poses = true;
    }
  }
  ReadObjects();

  if (calib.T_b_c) info_.T_b_c = *calib.T_b_c;
  if (fs::exists(path / "imu.csv")) {
    if (!calib.T_b_c) throw InputError(calib_file, "imu.csv exists but there is no 'T_b_c:' line");
    imu_ = ReadImuCsv(path / "imu.csv");
    info_.imu_noise = ReadImuYaml(path / "imu.yaml");
    info_.has_imu = true;
  }
}

void DynoflowSequence::ReadObjects() {
  const fs::path csv_file = info_.path / "objects_gt.csv";
  const fs::path pose_file = info_.path / "object_pose.txt";
  const auto n = static_cast<int64_t>(info_.num_frames);
  std::map<std::pair<int64_t, int64_t>, ObjectPoseRow> poses;
  if (fs::exists(pose_file)) {
    for (const auto& row : ReadObjectPoses(pose_file, n)) poses.emplace(std::pair(row.frame, row.object_id), row);
    info_.has_gt_objects = true;
  }
  std::vector<std::map<int64_t, ObjectGt>> objects(info_.num_frames);
  if (fs::exists(csv_file)) {
    for (const auto& row : ReadObjectsGt(csv_file, n)) {
      ObjectGt& o = objects[row.frame][row.object_id];
      o.id = ObjectId(row.object_id);
      o.cls = row.cls;
      o.moving = row.moving;
      o.T_w_o = row.T_w_o;
      o.size = row.size;
      // The full T_w_c^-1 T_w_o wins over object_pose.txt, which keeps only the yaw of the rotation.
      const auto pose = poses.find({row.frame, row.object_id});
      if (pose != poses.end()) o.box2d = pose->second.box;
      if (T_w_c_[row.frame]) {
        o.T_c_o = T_w_c_[row.frame]->inverse() * row.T_w_o;
      } else if (pose != poses.end()) {
        o.T_c_o = PoseFromYaw(pose->second.ry, pose->second.t_c_o);
      } else {
        throw InputError(csv_file, fmt::format("frame {} object {}: no camera pose in pose_gt.txt and no row in "
                                               "object_pose.txt, so its pose in the camera is unknown",
                                               row.frame, row.object_id));
      }
    }
    info_.has_gt_objects = true;
  }
  // Objects with a box and camera-frame pose only (VDO-SLAM folders without objects_gt.csv).
  for (const auto& [key, row] : poses) {
    auto [it, inserted] = objects[row.frame].try_emplace(row.object_id);
    if (!inserted) continue;
    ObjectGt& o = it->second;
    o.id = ObjectId(row.object_id);
    o.T_c_o = PoseFromYaw(row.ry, row.t_c_o);
    o.box2d = row.box;
    if (T_w_c_[row.frame]) o.T_w_o = *T_w_c_[row.frame] * o.T_c_o;
  }
  objects_.resize(info_.num_frames);
  for (size_t k = 0; k < objects.size(); ++k) {
    for (auto& [id, o] : objects[k]) objects_[k].push_back(std::move(o));
  }
}

void DynoflowSequence::CheckSize(const cv::Mat& image, const fs::path& file) const {
  if (image.cols != info_.left.width || image.rows != info_.left.height) {
    throw InputError(file, fmt::format("size {}x{} differs from the first left image ({}x{})", image.cols, image.rows,
                                       info_.left.width, info_.left.height));
  }
}

FrameInput DynoflowSequence::Load(size_t i) const {
  DYNOFLOW_CHECK_LT(i, info_.num_frames);
  const FrameFiles& files = files_[i];
  FrameInput frame;
  frame.id = FrameId(static_cast<int64_t>(i));
  frame.t_ns = times_[i];
  if (!skip_images_) {
    const auto load = [&](const fs::path& file, auto read) {
      if (file.empty()) return cv::Mat();
      cv::Mat image = read(file);
      CheckSize(image, file);
      return image;
    };
    frame.left = load(files.left, [](const fs::path& f) { return ReadImage(f); });
    frame.right = load(files.right, [](const fs::path& f) { return ReadImage(f); });
    frame.depth = load(files.depth, [&](const fs::path& f) { return ReadDepthPng(f, *info_.depth_scale); });
    frame.instance_mask = load(files.mask, ReadInstanceMask);
    if (!skip_flow_) {
      frame.flow_fw = load(files.flow_fw, ReadFlo);
      frame.flow_bw = load(files.flow_bw, ReadFlo);
    }
  }
  frame.T_w_c_gt = T_w_c_[i];
  frame.objects_gt = objects_[i];
  // Samples in (t_prev, t]; frame 0 takes every sample up to its time.
  const auto after = [](TimeNs t, const ImuSample& s) { return t < s.t_ns; };
  const auto begin = i == 0 ? imu_.begin() : std::upper_bound(imu_.begin(), imu_.end(), times_[i - 1], after);
  const auto end = std::upper_bound(imu_.begin(), imu_.end(), times_[i], after);
  if (begin < end) frame.imu.assign(begin, end);
  return frame;
}

}  // namespace

// ---- writing

DynoflowSequenceWriter::DynoflowSequenceWriter(std::filesystem::path dir, const SequenceInfo& info)
    : dir_(std::move(dir)), info_(info) {
  DYNOFLOW_CHECK(info_.left.fx > 0 && info_.left.fy > 0) << "the left camera needs intrinsics";
  DYNOFLOW_CHECK(info_.left.distortion.IsZero()) << "the dynoflow folder holds undistorted images only";
  std::string calib;
  AppendCalibRow(calib, "P0", ProjectionMatrix(info_.left, 0.0));
  if (info_.stereo) {
    DYNOFLOW_CHECK(info_.stereo->IsRectified()) << "the dynoflow folder holds rectified stereo only";
    AppendCalibRow(calib, "P1", ProjectionMatrix(info_.stereo->right, -info_.stereo->T_l_r.translation().x()));
  }
  if (info_.depth_scale) {
    DYNOFLOW_CHECK_GT(*info_.depth_scale, 0.0);
    calib += fmt::format("depth_scale: {}\n", *info_.depth_scale);
  }
  if (info_.has_imu) {
    calib += "T_b_c:";
    AppendPose3x4(calib, info_.T_b_c, ' ');
    calib += '\n';
    // Numbers go in as shortest round-trip text: yaml-cpp would print 17 digits (0.00016967999999999999).
    const auto number = [](double v) { return fmt::format("{}", v); };
    YAML::Emitter yaml;
    yaml << YAML::BeginMap;
    yaml << YAML::Key << "rate_hz" << YAML::Value << number(info_.imu_noise.rate_hz);
    yaml << YAML::Key << "gyro_noise_density" << YAML::Value << number(info_.imu_noise.gyro_noise_density);
    yaml << YAML::Key << "gyro_random_walk" << YAML::Value << number(info_.imu_noise.gyro_random_walk);
    yaml << YAML::Key << "accel_noise_density" << YAML::Value << number(info_.imu_noise.accel_noise_density);
    yaml << YAML::Key << "accel_random_walk" << YAML::Value << number(info_.imu_noise.accel_random_walk);
    yaml << YAML::EndMap;
    WriteTextFile(dir_ / "imu.yaml", std::string(yaml.c_str()) + '\n');
  }
  WriteTextFile(dir_ / "calib.txt", calib);
}

void DynoflowSequenceWriter::WriteFrame(const FrameInput& frame) {
  DYNOFLOW_CHECK(!finished_) << "WriteFrame after Finish";
  const auto k = static_cast<size_t>(frame.id.value());
  DYNOFLOW_CHECK_EQ(k, times_.size()) << "frames must come in order with ids 0, 1, 2, ...";
  DYNOFLOW_CHECK(times_.empty() || frame.t_ns > times_.back()) << "frame times must increase strictly";
  DYNOFLOW_CHECK(!frame.left.empty()) << "frame " << k << " has no left image";
  DYNOFLOW_CHECK(frame.right.empty() != info_.has_stereo()) << "a right image exactly when the sequence is stereo";
  DYNOFLOW_CHECK(frame.depth.empty() || info_.has_depth()) << "depth without SequenceInfo::depth_scale";
  DYNOFLOW_CHECK(frame.imu.empty() || info_.has_imu) << "IMU samples without SequenceInfo::has_imu";

  WriteImage(dir_ / "image_0" / FrameName(k, ".png"), frame.left);
  if (!frame.right.empty()) WriteImage(dir_ / "image_1" / FrameName(k, ".png"), frame.right);
  if (!frame.depth.empty()) WriteDepthPng(dir_ / "depth" / FrameName(k, ".png"), frame.depth, *info_.depth_scale);
  if (!frame.instance_mask.empty()) WriteInstanceMask(dir_ / "semantic" / FrameName(k, ".png"), frame.instance_mask);
  if (!frame.flow_fw.empty()) WriteFlo(dir_ / "flow" / FrameName(k, ".flo"), frame.flow_fw);
  if (!frame.flow_bw.empty()) WriteFlo(dir_ / "flow_bw" / FrameName(k, ".flo"), frame.flow_bw);

  const auto frame_id = static_cast<int64_t>(k);
  times_.push_back(frame.t_ns);
  if (frame.T_w_c_gt) poses_.emplace_back(frame_id, *frame.T_w_c_gt);
  for (const ObjectGt& o : frame.objects_gt) {
    std::optional<geometry::SE3d> T_w_o = o.T_w_o;
    if (!T_w_o && frame.T_w_c_gt) T_w_o = *frame.T_w_c_gt * o.T_c_o;
    if (T_w_o) objects_.push_back({frame_id, o.id.value(), o.cls, o.moving, *T_w_o, o.size});
    object_poses_.push_back(
        {frame_id, o.id.value(), o.box2d, o.T_c_o.translation(), YawAboutCameraY(o.T_c_o.rotationMatrix())});
  }
  for (const ImuSample& s : frame.imu) {
    DYNOFLOW_CHECK(imu_.empty() || s.t_ns > imu_.back().t_ns) << "IMU times must increase strictly";
    imu_.push_back(s);
  }
}

void DynoflowSequenceWriter::Finish() {
  DYNOFLOW_CHECK(!finished_) << "Finish called twice";
  finished_ = true;
  WriteTimes(dir_ / "times.txt", times_);
  if (!poses_.empty()) WritePoseGt(dir_ / "pose_gt.txt", poses_);
  if (!objects_.empty()) WriteObjectsGt(dir_ / "objects_gt.csv", objects_);
  if (!object_poses_.empty()) WriteObjectPoses(dir_ / "object_pose.txt", object_poses_);
  if (info_.has_imu) {
    std::string out = std::string(kImuHeader) + '\n';
    for (const ImuSample& s : imu_) {
      fmt::format_to(std::back_inserter(out), "{},{},{},{},{},{},{}\n", s.t_ns, s.gyro.x(), s.gyro.y(), s.gyro.z(),
                     s.accel.x(), s.accel.y(), s.accel.z());
    }
    WriteTextFile(dir_ / "imu.csv", out);
  }
}

std::unique_ptr<Dataset> OpenDynoflowSequence(const std::filesystem::path& path, const DatasetOptions& options) {
  return std::make_unique<DynoflowSequence>(path, options);
}

}  // namespace dynoflow::io
