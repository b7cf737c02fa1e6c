#include "dynoflow/odometry/odometry_options.h"

#include <gtest/gtest.h>

#include "dynoflow/common/error.h"
#include "tests/support/test_data.h"

namespace dynoflow::odometry {
namespace {

TEST(OdometryOptionsTest, DefaultsAreValid) { EXPECT_TRUE(OdometryOptions().Validate().ok()); }

TEST(OdometryOptionsTest, ValidateNamesTheBadField) {
  OdometryOptions options;
  options.window_size = 1;
  EXPECT_NE(options.Validate().message().find("window_size"), std::string::npos);
  options = OdometryOptions();
  options.motion_ba.outlier_threshold_px = -1.0;
  EXPECT_NE(options.Validate().message().find("motion_ba"), std::string::npos);
  options = OdometryOptions();
  options.pnp.ransac_confidence = 1.0;
  EXPECT_FALSE(options.Validate().ok());
}

TEST(OdometryOptionsTest, ModeResolvesFromTheSequence) {
  io::SequenceInfo info;
  EXPECT_EQ(*ResolveMode(OdometryMode::kAuto, info), OdometryMode::kMono);
  EXPECT_FALSE(ResolveMode(OdometryMode::kStereo, info).ok());
  EXPECT_FALSE(ResolveMode(OdometryMode::kRgbd, info).ok());
  info.depth_scale = 5000.0;
  EXPECT_EQ(*ResolveMode(OdometryMode::kAuto, info), OdometryMode::kRgbd);
  info.stereo = geometry::StereoRig();
  EXPECT_EQ(*ResolveMode(OdometryMode::kAuto, info), OdometryMode::kStereo);
  EXPECT_EQ(*ResolveMode(OdometryMode::kMono, info), OdometryMode::kMono);
  for (OdometryMode m : {OdometryMode::kAuto, OdometryMode::kStereo, OdometryMode::kRgbd, OdometryMode::kMono}) {
    EXPECT_EQ(*ParseOdometryMode(ToString(m)), m);
  }
  EXPECT_FALSE(ParseOdometryMode("lidar").ok());
}

TEST(OdometryOptionsTest, YamlOverridesOnlyTheKeysGiven) {
  test::TempDir dir;
  const auto file = dir.path() / "odometry.yaml";
  test::WriteFile(file,
                  "pipeline:\n  frontend: vo\n"  // another module's section: not the odometry's business
                  "odometry:\n"
                  "  mode: stereo\n"
                  "  flow:\n    dis:\n      preset: ultrafast\n      patch_size: 10\n"
                  "  tracker:\n    mode: klt\n    cell_size: 40\n"
                  "  pnp:\n    ransac_threshold_px: 1.5\n"
                  "  motion_ba:\n    loss: cauchy\n    loss_scale_px: 2.0\n"
                  "  keyframe:\n    max_interval: 4\n"
                  "  window_size: 5\n"
                  "  frame_graph:\n    largest_flow_link: true\n    min_shared_landmarks: 30\n"
                  "  landmarks:\n    max_depth_m: 50\n");
  const OdometryOptions options = LoadOdometryOptions(file);
  const OdometryOptions defaults;
  EXPECT_EQ(options.mode, OdometryMode::kStereo);
  const flow::DisOptions ultrafast = flow::DisOptions::FromPreset(flow::DisPreset::kUltrafast);
  EXPECT_EQ(options.flow.dis.patch_size, 10);
  EXPECT_EQ(options.flow.dis.gradient_descent_iterations, ultrafast.gradient_descent_iterations);
  EXPECT_EQ(options.tracker.mode, flow::TemporalMode::kKlt);
  EXPECT_EQ(options.tracker.cell_size, 40);
  EXPECT_EQ(options.tracker.border, defaults.tracker.border);
  EXPECT_DOUBLE_EQ(options.pnp.ransac_threshold_px, 1.5);
  EXPECT_EQ(options.motion_ba.loss.type, optimization::LossType::kCauchy);
  EXPECT_DOUBLE_EQ(options.motion_ba.loss.scale_px, 2.0);
  EXPECT_EQ(options.motion_ba.max_iterations, defaults.motion_ba.max_iterations);
  EXPECT_EQ(options.keyframe.max_interval, 4);
  EXPECT_EQ(options.window_size, 5);
  EXPECT_TRUE(options.frame_graph.largest_flow_link);
  EXPECT_EQ(options.frame_graph.min_shared_landmarks, 30);
  EXPECT_EQ(options.frame_graph.candidate_keyframes, defaults.frame_graph.candidate_keyframes);
  EXPECT_DOUBLE_EQ(options.landmarks.max_depth_m, 50.0);
}

TEST(OdometryOptionsTest, YamlErrorsNameTheKey) {
  test::TempDir dir;
  const auto file = dir.path() / "odometry.yaml";
  test::WriteFile(file, "odometry:\n  tracker:\n    cel_size: 40\n");
  try {
    LoadOdometryOptions(file);
    FAIL() << "unknown key accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("odometry.tracker.cel_size"), std::string::npos) << e.what();
  }
  test::WriteFile(file, "odometry:\n  mode: sideways\n");
  EXPECT_THROW(LoadOdometryOptions(file), InputError);
  test::WriteFile(file, "odometry:\n  window_size: 1\n");
  EXPECT_THROW(LoadOdometryOptions(file), InputError);
}

// Writing the options and reading them back gives the same options, every field included.
TEST(OdometryOptionsTest, WrittenOptionsReadBackEqual) {
  OdometryOptions options;
  options.mode = OdometryMode::kMono;
  options.flow.dis.patch_size = 12;
  options.tracker.mode = flow::TemporalMode::kFlowWarp;
  options.tracker.lookup = flow::FlowLookup::kNearest;
  options.pnp.ransac_seed = 42;
  options.window_ba.loss.type = optimization::LossType::kHuber;
  options.landmarks.max_depth_m = 33.5;
  options.mono_min_parallax_deg = 2.5;
  YamlOptionsWriter root;
  YamlOptionsWriter section = root.Section("odometry");
  WriteOdometryOptions(section, options);
  test::TempDir dir;
  const auto file = dir.path() / "written.yaml";
  root.Save(file);
  const OdometryOptions back = LoadOdometryOptions(file);
  YamlOptionsWriter again;
  WriteOdometryOptions(again, back);
  EXPECT_EQ(YAML::Dump(again.node()), YAML::Dump(section.node()));
  EXPECT_EQ(back.mode, OdometryMode::kMono);
  EXPECT_EQ(back.flow.dis.patch_size, 12);
  EXPECT_EQ(back.tracker.lookup, flow::FlowLookup::kNearest);
  EXPECT_EQ(back.pnp.ransac_seed, 42u);
  EXPECT_EQ(back.window_ba.loss.type, optimization::LossType::kHuber);
  EXPECT_DOUBLE_EQ(back.landmarks.max_depth_m, 33.5);
}

// Every config/<dataset>/dynoflow.yaml in the source tree is valid.
TEST(OdometryOptionsTest, ShippedConfigsLoad) {
  const std::filesystem::path config_dir = std::filesystem::path(DYNOFLOW_SOURCE_DIR) / "config";
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(config_dir)) {
    const std::filesystem::path file = entry.path() / "dynoflow.yaml";
    if (!std::filesystem::exists(file)) continue;
    EXPECT_NO_THROW(LoadOdometryOptions(file)) << file;
    ++loaded;
  }
  EXPECT_GE(loaded, 3);
}

}  // namespace
}  // namespace dynoflow::odometry
