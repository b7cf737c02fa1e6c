#include "dynoflow/io/dynoflow_sequence.h"

#include <fstream>
#include <iterator>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "dynoflow/io/dataset.h"
#include "dynoflow/io/format_test.h"
#include "dynoflow/io/image_io.h"
#include "tests/support/test_data.h"

namespace dynoflow::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::InputErrorMessage;
using test::PoseDifference;

constexpr int kWidth = 8;
constexpr int kHeight = 6;
constexpr int kFrames = 3;
constexpr TimeNs kT0 = 1'000'000'007;
constexpr TimeNs kDt = 100'000'000;

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Replaces the first occurrence of `from` in the file.
void ReplaceInFile(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = ReadAll(file);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << file;
  text.replace(at, from.size(), to);
  dynoflow::test::WriteFile(file, text);
}

void ExpectSameMat(const cv::Mat& a, const cv::Mat& b, const std::string& what) {
  ASSERT_EQ(a.type(), b.type()) << what;
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << what;
}

SequenceInfo MakeInfo() {
  SequenceInfo info;
  info.left.width = kWidth;
  info.left.height = kHeight;
  info.left.fx = 50;
  info.left.fy = 51;
  info.left.cx = 3.5;
  info.left.cy = 2.5;
  geometry::StereoRig rig;
  rig.left = rig.right = info.left;
  rig.T_l_r = geometry::SE3d(geometry::SO3d(), Eigen::Vector3d(0.5, 0, 0));
  info.stereo = rig;
  info.depth_scale = 256.0;  // a power of two: raw / depth_scale is exact in float
  info.has_imu = true;
  info.imu_noise = {1.6968e-4, 1.9393e-5, 2.0e-3, 3.0e-3, 200.0};
  info.T_b_c = geometry::SE3d(geometry::SO3d::Exp(Eigen::Vector3d(0.01, -0.02, 1.5)), Eigen::Vector3d(0.1, 0, -0.05));
  return info;
}

geometry::SE3d CameraPose(int k) {
  // A tilted camera: object poses in the world then have roll and pitch, in the camera only yaw.
  return geometry::SE3d(geometry::SO3d::Exp(Eigen::Vector3d(0.2, 0.1 * k, -0.05)), Eigen::Vector3d(k, 0.5, 2 * k));
}

ObjectGt MakeObject(int64_t id, ObjectClass cls, bool moving, int k) {
  ObjectGt o;
  o.id = ObjectId(id);
  o.cls = cls;
  o.moving = moving;
  const double ry = 0.3 * static_cast<double>(id) - 0.2 * k;
  o.T_c_o = geometry::SE3d(Eigen::Matrix3d(Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY())),
                           Eigen::Vector3d(1.5 * static_cast<double>(id), 0.25, 10.0 + k));
  o.T_w_o = CameraPose(k) * o.T_c_o;
  o.size = Eigen::Vector3d(4.0, 1.75, 1.5);
  o.box2d = cv::Rect2d(1 + k, 0.5 * static_cast<double>(id), 3, 2.25);
  return o;
}

std::vector<FrameInput> MakeFrames() {
  std::vector<FrameInput> frames(kFrames);
  for (int k = 0; k < kFrames; ++k) {
    FrameInput& f = frames[k];
    f.id = FrameId(k);
    f.t_ns = kT0 + k * kDt;
    f.left = cv::Mat(kHeight, kWidth, CV_8UC3);
    f.right = cv::Mat(kHeight, kWidth, CV_8UC3);
    f.depth = cv::Mat(kHeight, kWidth, CV_32F);
    f.instance_mask = cv::Mat(kHeight, kWidth, CV_32S);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        f.left.at<cv::Vec3b>(y, x) = cv::Vec3b(10 * k + x, 20 + y, 200 - x * y);
        f.right.at<cv::Vec3b>(y, x) = cv::Vec3b(x + y, 30 * k, 7);
        f.depth.at<float>(y, x) = (x == 0 && y == 0) ? 0.0f : static_cast<float>((256 * (k + 1) + 10 * x + y) / 256.0);
        f.instance_mask.at<int32_t>(y, x) = x < 3 ? 0 : (y < 3 ? 1 : 300 + k);
      }
    }
    if (k + 1 < kFrames) {
      f.flow_fw = cv::Mat(kHeight, kWidth, CV_32FC2, cv::Scalar(1.5f + k, -0.25f));
      f.flow_fw.at<cv::Vec2f>(1, 2) = cv::Vec2f(-7.125f, 3.0f);
    }
    if (k > 0) f.flow_bw = cv::Mat(kHeight, kWidth, CV_32FC2, cv::Scalar(-1.5f, 0.25f * k));
    const TimeNs t_prev = k == 0 ? kT0 - 2 * kDt : f.t_ns - kDt;
    for (const TimeNs t : {t_prev + kDt / 2, f.t_ns}) {
      ImuSample s;
      s.t_ns = t;
      s.gyro = Eigen::Vector3d(0.01 * k, -0.02, 1.0 / 3);
      s.accel = Eigen::Vector3d(0.1, 9.81, -0.1 * k);
      f.imu.push_back(s);
    }
    f.T_w_c_gt = CameraPose(k);
    f.objects_gt.push_back(MakeObject(1, ObjectClass::kCar, true, k));
    if (k > 0) f.objects_gt.push_back(MakeObject(2, ObjectClass::kPedestrian, false, k));
  }
  return frames;
}

void WriteSequence(const fs::path& dir, const SequenceInfo& info, const std::vector<FrameInput>& frames) {
  DynoflowSequenceWriter writer(dir, info);
  for (const auto& frame : frames) writer.WriteFrame(frame);
  writer.Finish();
}

class DynoflowSequenceTest : public ::testing::Test {
 protected:
  void SetUp() override { WriteSequence(dir_, MakeInfo(), frames_); }
  std::unique_ptr<Dataset> Open(const DatasetOptions& options = {}) const {
    return OpenDataset("dynoflow", dir_, options);
  }
  std::string OpenError() const {
    return InputErrorMessage([&] { Open(); });
  }
  fs::path File(const std::string& name) const { return dir_ / name; }

  dynoflow::test::TempDir temp_;
  fs::path dir_ = temp_.path() / "seq";
  std::vector<FrameInput> frames_ = MakeFrames();
};

TEST_F(DynoflowSequenceTest, WritesTheDocumentedLayout) {
  for (const char* name : {"calib.txt", "times.txt", "pose_gt.txt", "objects_gt.csv", "object_pose.txt", "imu.csv",
                           "imu.yaml", "image_0/000002.png", "image_1/000002.png", "depth/000002.png",
                           "semantic/000002.png", "flow/000001.flo", "flow_bw/000002.flo"}) {
    EXPECT_TRUE(fs::is_regular_file(File(name))) << name;
  }
  EXPECT_FALSE(fs::exists(File("flow/000002.flo")));
  EXPECT_FALSE(fs::exists(File("flow_bw/000000.flo")));
  const std::string calib = ReadAll(File("calib.txt"));
  EXPECT_THAT(calib, HasSubstr("P0: 50 0 3.5 0 0 51 2.5 0 0 0 1 0\n"));
  EXPECT_THAT(calib, HasSubstr("P1: 50 0 3.5 -25 0 51 2.5 0 0 0 1 0\n"));
  EXPECT_THAT(calib, HasSubstr("depth_scale: 256\n"));
  EXPECT_THAT(calib, HasSubstr("T_b_c: "));
  EXPECT_THAT(ReadAll(File("imu.yaml")), HasSubstr("gyro_noise_density: 0.00016968"));
  EXPECT_EQ(ReadAll(File("times.txt")), "1.000000007\n1.100000007\n1.200000007\n");
}

TEST_F(DynoflowSequenceTest, InfoDescribesTheSequence) {
  const auto dataset = Open();
  const SequenceInfo& info = dataset->Info();
  const SequenceInfo written = MakeInfo();
  EXPECT_EQ(info.dataset_type, "dynoflow");
  EXPECT_EQ(info.path, dir_);
  EXPECT_EQ(dataset->Size(), 3u);
  EXPECT_EQ(info.left.width, kWidth);
  EXPECT_EQ(info.left.height, kHeight);
  EXPECT_EQ(info.left.K(), written.left.K());
  ASSERT_TRUE(info.has_stereo());
  EXPECT_EQ(info.stereo->right.K(), written.left.K());
  EXPECT_EQ(info.stereo->Baseline(), 0.5);
  EXPECT_TRUE(info.stereo->IsRectified());
  ASSERT_TRUE(info.has_depth());
  EXPECT_EQ(*info.depth_scale, 256.0);
  EXPECT_TRUE(info.has_imu);
  EXPECT_EQ(info.imu_noise.rate_hz, 200.0);
  EXPECT_EQ(info.imu_noise.gyro_noise_density, 1.6968e-4);
  EXPECT_EQ(info.imu_noise.gyro_random_walk, 1.9393e-5);
  EXPECT_EQ(info.imu_noise.accel_noise_density, 2.0e-3);
  EXPECT_EQ(info.imu_noise.accel_random_walk, 3.0e-3);
  EXPECT_LT(PoseDifference(info.T_b_c, written.T_b_c), 1e-15);
  EXPECT_TRUE(info.has_gt_poses);
  EXPECT_TRUE(info.has_gt_objects);
  EXPECT_TRUE(info.has_masks);
  EXPECT_TRUE(info.has_flow);
  EXPECT_FALSE(info.has_detections);
  EXPECT_EQ(info.t_begin_ns, kT0);
  EXPECT_EQ(info.t_end_ns, kT0 + 2 * kDt);
}

TEST_F(DynoflowSequenceTest, FramesRoundTrip) {
  const auto dataset = Open();
  for (size_t k = 0; k < frames_.size(); ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    const FrameInput& in = frames_[k];
    const FrameInput out = dataset->Load(k);
    EXPECT_EQ(out.id, in.id);
    EXPECT_EQ(out.t_ns, in.t_ns);
    ExpectSameMat(out.left, in.left, "left");
    ExpectSameMat(out.right, in.right, "right");
    ExpectSameMat(out.depth, in.depth, "depth");
    ExpectSameMat(out.instance_mask, in.instance_mask, "mask");
    EXPECT_EQ(out.flow_fw.empty(), in.flow_fw.empty());
    if (!in.flow_fw.empty()) ExpectSameMat(out.flow_fw, in.flow_fw, "flow_fw");
    EXPECT_EQ(out.flow_bw.empty(), in.flow_bw.empty());
    if (!in.flow_bw.empty()) ExpectSameMat(out.flow_bw, in.flow_bw, "flow_bw");
    ASSERT_TRUE(out.T_w_c_gt.has_value());
    EXPECT_LT(PoseDifference(*out.T_w_c_gt, *in.T_w_c_gt), 1e-15);
    ASSERT_EQ(out.imu.size(), in.imu.size());
    for (size_t j = 0; j < in.imu.size(); ++j) {
      EXPECT_EQ(out.imu[j].t_ns, in.imu[j].t_ns);
      EXPECT_EQ(out.imu[j].gyro, in.imu[j].gyro);
      EXPECT_EQ(out.imu[j].accel, in.imu[j].accel);
    }
    ASSERT_EQ(out.objects_gt.size(), in.objects_gt.size());
    for (size_t j = 0; j < in.objects_gt.size(); ++j) {
      const ObjectGt& a = out.objects_gt[j];
      const ObjectGt& b = in.objects_gt[j];
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.cls, b.cls);
      EXPECT_EQ(a.moving, b.moving);
      ASSERT_TRUE(a.T_w_o.has_value());
      EXPECT_LT(PoseDifference(*a.T_w_o, *b.T_w_o), 1e-14);
      EXPECT_LT(PoseDifference(a.T_c_o, b.T_c_o), 1e-14);
      EXPECT_EQ(a.size, b.size);
      EXPECT_EQ(a.box2d, b.box2d);
    }
  }
}

TEST_F(DynoflowSequenceTest, SkipImagesKeepsGroundTruth) {
  DatasetOptions options;
  options.skip_images = true;
  const FrameInput frame = Open(options)->Load(1);
  EXPECT_TRUE(frame.left.empty());
  EXPECT_TRUE(frame.depth.empty());
  EXPECT_TRUE(frame.flow_fw.empty());
  EXPECT_TRUE(frame.T_w_c_gt.has_value());
  EXPECT_EQ(frame.objects_gt.size(), 2u);
  EXPECT_EQ(frame.imu.size(), 2u);
}

TEST_F(DynoflowSequenceTest, SkipFlowKeepsImagesAndMasks) {
  DatasetOptions options;
  options.skip_flow = true;
  const FrameInput frame = Open(options)->Load(1);
  EXPECT_FALSE(frame.left.empty());
  EXPECT_FALSE(frame.depth.empty());
  EXPECT_FALSE(frame.instance_mask.empty());
  EXPECT_TRUE(frame.flow_fw.empty());
  EXPECT_TRUE(frame.flow_bw.empty());
  EXPECT_FALSE(Open()->Load(1).flow_bw.empty());  // the same frame with its flows
}

TEST_F(DynoflowSequenceTest, TextMasksAreRead) {
  fs::remove(File("semantic/000001.png"));
  dynoflow::test::WriteFile(File("semantic/000001.txt"), "0 1 2 3 4 5 6 7\n1 1 1 1 1 1 1 1\n0 0 0 0 0 0 0 0\n"
                                                         "2 2 2 2 2 2 2 2\n0 0 0 0 0 0 0 9\n0 0 0 0 0 0 0 0\n");
  const cv::Mat mask = Open()->Load(1).instance_mask;
  ASSERT_EQ(mask.type(), CV_32S);
  EXPECT_EQ(mask.at<int32_t>(0, 7), 7);
  EXPECT_EQ(mask.at<int32_t>(4, 7), 9);
}

TEST(DynoflowSequenceMinimalTest, VdoSlamStyleMonocularFolder) {
  dynoflow::test::TempDir temp;
  const fs::path dir = temp.path();
  WriteImage(dir / "image_0" / "000000.png", cv::Mat(4, 5, CV_8UC1, cv::Scalar(9)));
  WriteImage(dir / "image_0" / "000001.png", cv::Mat(4, 5, CV_8UC1, cv::Scalar(10)));
  dynoflow::test::WriteFile(dir / "calib.txt", "P0: 7.18856e+02 0 6.071928e+02 0 0 7.18856e+02 1.852157e+02 0 0 0 1 0\n");
  dynoflow::test::WriteFile(dir / "times.txt", "0.0\n1.0e-01\n");
  dynoflow::test::WriteFile(dir / "object_pose.txt", "1 4 296.7 161.8 455.2 292.0 -4.5 1.6 14.6 -1.5\n");
  const auto dataset = OpenDataset("dynoflow", dir);
  const SequenceInfo& info = dataset->Info();
  EXPECT_EQ(info.left.width, 5);
  EXPECT_EQ(info.left.fx, 718.856);
  EXPECT_FALSE(info.has_stereo());
  EXPECT_FALSE(info.has_depth());
  EXPECT_FALSE(info.has_imu);
  EXPECT_FALSE(info.has_gt_poses);
  EXPECT_TRUE(info.has_gt_objects);
  EXPECT_FALSE(info.has_flow);
  EXPECT_FALSE(info.has_masks);
  EXPECT_TRUE(dataset->Load(0).objects_gt.empty());
  const FrameInput frame = dataset->Load(1);
  EXPECT_EQ(frame.t_ns, 100'000'000);
  EXPECT_EQ(frame.left.at<uint8_t>(0, 0), 10);
  EXPECT_FALSE(frame.T_w_c_gt.has_value());
  ASSERT_EQ(frame.objects_gt.size(), 1u);
  const ObjectGt& o = frame.objects_gt[0];
  EXPECT_EQ(o.id, ObjectId(4));
  EXPECT_EQ(o.cls, ObjectClass::kUnknown);
  EXPECT_FALSE(o.T_w_o.has_value());
  EXPECT_EQ(o.T_c_o.translation(), Eigen::Vector3d(-4.5, 1.6, 14.6));
  // ry = -1.5: the object's heading (x axis) in the camera is (cos ry, 0, -sin ry).
  EXPECT_LT((o.T_c_o.so3() * Eigen::Vector3d::UnitX() - Eigen::Vector3d(std::cos(-1.5), 0, -std::sin(-1.5))).norm(),
            1e-15);
  EXPECT_NEAR(o.box2d.br().y, 292.0, 1e-12);
}

TEST_F(DynoflowSequenceTest, MissingCalibration) {
  fs::remove(File("calib.txt"));
  EXPECT_THAT(OpenError(), HasSubstr(File("calib.txt").string() + ": file not found"));
}

TEST_F(DynoflowSequenceTest, P0WithElevenNumbers) {
  ReplaceInFile(File("calib.txt"), "P0: 50 0 3.5 0 0 51 2.5 0 0 0 1 0", "P0: 50 0 3.5 0 0 51 2.5 0 0 0 1");
  EXPECT_THAT(OpenError(), HasSubstr(File("calib.txt").string() + ":1: expected 12 numbers, got 11"));
}

TEST_F(DynoflowSequenceTest, CalibrationStructureAndKeys) {
  ReplaceInFile(File("calib.txt"), "P0: 50 0 3.5 0", "P0: 50 0.1 3.5 0");
  EXPECT_THAT(OpenError(), HasSubstr(File("calib.txt").string() + ": 'P0:' must be a rectified projection"));
  ReplaceInFile(File("calib.txt"), "P0: 50 0.1 3.5 0 0 51 2.5 0 0 0 1 0\n", "P0: 50 0 3.5 0 0 51 2.5 0 0 0 1 0\nTr: 1\n");
  EXPECT_THAT(OpenError(), HasSubstr(File("calib.txt").string() + ":2: unknown key 'Tr'"));
  ReplaceInFile(File("calib.txt"), "Tr: 1\n", "depth_scale: 5000\n");
  EXPECT_THAT(OpenError(), HasSubstr(File("calib.txt").string() + ":4: 'depth_scale' given twice"));
}

TEST_F(DynoflowSequenceTest, TimesCountMismatch) {
  dynoflow::test::WriteFile(File("times.txt"), "1.0\n1.1\n");
  EXPECT_THAT(OpenError(), HasSubstr(File("times.txt").string() + ": has 2 times but image_0/ has 3 images"));
}

TEST_F(DynoflowSequenceTest, NonIncreasingTimes) {
  dynoflow::test::WriteFile(File("times.txt"), "1.0\n1.1\n1.1\n");
  EXPECT_THAT(OpenError(), HasSubstr(File("times.txt").string() + ":3: timestamp 1.100000000 s is not after"));
}

TEST_F(DynoflowSequenceTest, CorruptPng) {
  dynoflow::test::WriteFile(File("image_0/000001.png"), "not a png");
  const auto dataset = Open();  // only the first image is decoded when opening
  EXPECT_THAT(InputErrorMessage([&] { dataset->Load(1); }),
              HasSubstr(File("image_0/000001.png").string() + ": cannot decode image"));
  dynoflow::test::WriteFile(File("image_0/000000.png"), "not a png either");
  EXPECT_THAT(OpenError(), HasSubstr(File("image_0/000000.png").string() + ": cannot decode image"));
}

TEST_F(DynoflowSequenceTest, ImageOfAnotherSize) {
  WriteImage(File("depth/000002.png"), cv::Mat(kHeight + 1, kWidth, CV_16U, cv::Scalar(256)));
  EXPECT_THAT(InputErrorMessage([&] { Open()->Load(2); }),
              HasSubstr(File("depth/000002.png").string() + ": size 8x7 differs from the first left image (8x6)"));
}

TEST_F(DynoflowSequenceTest, TruncatedFlo) {
  fs::resize_file(File("flow/000000.flo"), 40);
  EXPECT_THAT(InputErrorMessage([&] { Open()->Load(0); }),
              HasSubstr(File("flow/000000.flo").string() + ": truncated .flo"));
}

TEST_F(DynoflowSequenceTest, BadCsvColumnCount) {
  std::string csv = ReadAll(File("objects_gt.csv"));
  const size_t second_row_end = csv.find('\n', csv.find('\n', csv.find('\n') + 1) + 1);
  csv.erase(csv.rfind(',', second_row_end), second_row_end - csv.rfind(',', second_row_end));
  dynoflow::test::WriteFile(File("objects_gt.csv"), csv);
  EXPECT_THAT(OpenError(), HasSubstr(File("objects_gt.csv").string() + ":3: expected 19 columns, got 18"));
}

TEST_F(DynoflowSequenceTest, FrameCountsOfOptionalFolders) {
  fs::remove(File("image_1/000002.png"));
  EXPECT_THAT(OpenError(), HasSubstr(File("image_1").string() + ": has 2 files, expected one per frame (3)"));
  fs::copy_file(File("image_1/000001.png"), File("image_1/000003.png"));
  EXPECT_THAT(OpenError(), HasSubstr(File("image_1/000002.png").string() + ": file not found"));
}

TEST_F(DynoflowSequenceTest, FlowMustCoverEveryFramePair) {
  fs::remove(File("flow/000000.flo"));
  EXPECT_THAT(OpenError(), HasSubstr(File("flow/000000.flo").string() + ": file not found"));
  WriteFlo(File("flow/000000.flo"), frames_[0].flow_fw);
  fs::remove(File("flow_bw/000002.flo"));
  EXPECT_THAT(OpenError(), HasSubstr(File("flow_bw/000002.flo").string() + ": file not found"));
  WriteFlo(File("flow_bw/000002.flo"), frames_[2].flow_bw);
  WriteFlo(File("flow_bw/000005.flo"), frames_[2].flow_bw);
  EXPECT_THAT(OpenError(), HasSubstr(File("flow_bw/000005.flo").string() + ": frame index 5 out of range"));
}

TEST_F(DynoflowSequenceTest, DepthNeedsAScale) {
  ReplaceInFile(File("calib.txt"), "depth_scale: 256\n", "");
  EXPECT_THAT(OpenError(), HasSubstr(File("calib.txt").string() + ": depth/ exists but there is no 'depth_scale:'"));
}

TEST_F(DynoflowSequenceTest, PoseGtFrameIdOutOfRange) {
  const std::string poses = ReadAll(File("pose_gt.txt"));
  dynoflow::test::WriteFile(File("pose_gt.txt"), poses + "5" + poses.substr(1, poses.find('\n')));
  EXPECT_THAT(OpenError(), HasSubstr(File("pose_gt.txt").string() + ":4: frame id 5 out of range [0, 3)"));
}

TEST_F(DynoflowSequenceTest, ImuMustIncrease) {
  std::string imu = ReadAll(File("imu.csv"));
  imu += std::to_string(kT0) + ",0,0,0,0,0,0\n";
  dynoflow::test::WriteFile(File("imu.csv"), imu);
  EXPECT_THAT(OpenError(), HasSubstr(File("imu.csv").string() + ":8: t_ns 1000000007 is not after"));
}

TEST_F(DynoflowSequenceTest, ImuNeedsNoiseFileAndExtrinsics) {
  ReplaceInFile(File("imu.yaml"), "rate_hz", "rate");
  EXPECT_THAT(OpenError(), HasSubstr(File("imu.yaml").string()));
  fs::remove(File("imu.yaml"));
  EXPECT_THAT(OpenError(), HasSubstr(File("imu.yaml").string()));
  const std::string calib = ReadAll(File("calib.txt"));
  dynoflow::test::WriteFile(File("calib.txt"), calib.substr(0, calib.find("T_b_c")));
  EXPECT_THAT(OpenError(), HasSubstr(File("calib.txt").string() + ": imu.csv exists but there is no 'T_b_c:'"));
}

TEST_F(DynoflowSequenceTest, ObjectsWithoutAnyCameraFramePose) {
  fs::remove(File("object_pose.txt"));
  EXPECT_EQ(Open()->Load(2).objects_gt.size(), 2u);  // T_c_o from pose_gt.txt and T_w_o
  fs::remove(File("pose_gt.txt"));
  EXPECT_THAT(OpenError(), HasSubstr(File("objects_gt.csv").string() + ": frame 0 object 1: no camera pose"));
}

}  // namespace
}  // namespace dynoflow::io
