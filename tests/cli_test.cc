// End-to-end tests of the dynoflow executable: the synth -> run -> eval chain and the one-line error
// contract for bad input (message naming the file, exit code 1, no crash).

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_data.h"

namespace dynoflow {
namespace {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

CommandResult RunDynoflow(const std::string& args) {
  const std::string cmd = std::string(DYNOFLOW_BINARY) + " " + args + " 2>&1";
  CommandResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), pipe) != nullptr) r.output += buf.data();
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

using ::testing::HasSubstr;
using ::testing::Not;

TEST(CliTest, SynthRunEvalChain) {
  test::TempDir dir;
  const std::string seq = (dir.path() / "seq").string();
  const std::string out = (dir.path() / "run").string();
  auto r = RunDynoflow("synth --preset driving --frames 8 --seed 3 --out " + seq);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunDynoflow("info --dataset dynoflow --path " + seq + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json info = nlohmann::json::parse(r.output);
  EXPECT_EQ(info["frames"].get<int>(), 8);
  EXPECT_EQ(info["width"].get<int>(), 1242);
  EXPECT_EQ(info["height"].get<int>(), 375);
  EXPECT_TRUE(info["stereo"].get<bool>());
  EXPECT_TRUE(info["gt_poses"].get<bool>());
  EXPECT_TRUE(info["gt_objects"].get<bool>());
  EXPECT_TRUE(info["imu"].get<bool>());
  r = RunDynoflow("run --dataset dynoflow --path " + seq + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string json = (dir.path() / "eval.json").string();
  r = RunDynoflow("eval traj --gt " + out + "/gt_camera_trajectory.tum --est " + out +
                  "/camera_trajectory.tum --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json ev = nlohmann::json::parse(std::ifstream(json));
  EXPECT_EQ(ev["pairs"].get<int>(), 8);
  // The visual odometry on 8 frames of the dynamic driving scene: measured 0.008 m.
  EXPECT_LT(ev["ate_rmse_m"].get<double>(), 0.05);
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary["frontend_stats"]["mode"].get<std::string>(), "stereo");
  EXPECT_GT(summary["frontend_stats"]["mean_track_length_frames"].get<double>(), 1.0);
}

TEST(CliTest, RunTakesConfigOverridesAndModeAndWritesTheEffectiveConfig) {
  test::TempDir dir;
  const std::string seq = (dir.path() / "seq").string();
  ASSERT_EQ(RunDynoflow("synth --preset indoor_static --frames 4 --seed 1 --out " + seq).exit_code, 0);
  test::WriteFile(dir.path() / "cfg.yaml", "odometry:\n  window_size: 5\n");
  const std::string out = (dir.path() / "run").string();
  auto r = RunDynoflow("run --path " + seq + " --config " + (dir.path() / "cfg.yaml").string() +
                       " --set odometry.tracker.cell_size=50 --mode mono --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("vo (mono)"));
  const std::string config = test::ReadFile(out + "/config.yaml");
  EXPECT_THAT(config, HasSubstr("window_size: 5"));
  EXPECT_THAT(config, HasSubstr("cell_size: 50"));
  EXPECT_THAT(config, HasSubstr("mode: mono"));
  r = RunDynoflow("run --path " + seq + " --set odometry.tracker.cel_size=50 --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("odometry.tracker.cel_size"));
}

TEST(CliTest, RunWritesObjectsThatEvalObjectsScoresInTheGroundTruthWorld) {
  test::TempDir dir;
  const std::string seq = (dir.path() / "seq").string();
  ASSERT_EQ(RunDynoflow("synth --preset indoor --frames 30 --seed 3 --out " + seq).exit_code, 0);
  const std::string out = (dir.path() / "run").string();
  auto r = RunDynoflow("run --path " + seq + " --set pipeline.objects=true --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("object_trajectories.csv"));
  EXPECT_THAT(r.output, HasSubstr("static_map.ply"));
  const std::string json = (dir.path() / "objects.json").string();
  r = RunDynoflow("eval objects --gt " + seq + " --est " + out + " --criterion centre --min-frames 10 --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
  // In the ground-truth world through the camera alignment, the people are found within a metre.
  ASSERT_TRUE(j["median"]["centre_ate_m"].is_number()) << j.dump(2);
  EXPECT_LT(j["median"]["centre_ate_m"].get<double>(), 1.0);
  r = RunDynoflow("eval objects --gt " + seq + " --est " + out + " --camera-align sideways");
  EXPECT_EQ(r.exit_code, 1);
  // Boxes shorter than the image is tall are all don't care: nothing is left to score.
  r = RunDynoflow("eval objects --gt " + seq + " --est " + out + " --min-height-px 10000 --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("left out as don't care"));
  const nlohmann::json none = nlohmann::json::parse(std::ifstream(json));
  EXPECT_EQ(none["mot"]["num_gt"].get<int>(), 0);
  EXPECT_EQ(none["mot"]["num_ignored_gt"].get<int>(), j["mot"]["num_gt"].get<int>());
  r = RunDynoflow("eval objects --gt " + seq + " --est " + out + " --min-height-px -1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--min-height-px"));
  // The boxes come from the sequence's object_pose.txt; without it the error names the file.
  std::filesystem::remove(dir.path() / "seq" / "object_pose.txt");
  r = RunDynoflow("eval objects --gt " + seq + " --est " + out + " --min-height-px 25");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("object_pose.txt"));
}

// The mask sources from the command line: class-agnostic and the ground-truth detector run and say so in
// summary.json; contradicting or incomplete choices are one-line errors.
TEST(CliTest, RunTakesTheMaskSourceAndDetector) {
  test::TempDir dir;
  const std::string seq = (dir.path() / "seq").string();
  ASSERT_EQ(RunDynoflow("synth --preset indoor --frames 6 --seed 3 --out " + seq).exit_code, 0);
  const std::string out = (dir.path() / "run").string();
  auto r = RunDynoflow("run --path " + seq + " --masks ignore --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("motion_segmentation"));
  nlohmann::json j = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_THAT(j["dynamic_masks"]["source"].get<std::string>(), HasSubstr("class-agnostic"));
  r = RunDynoflow("run --path " + seq + " --detector gt --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  j = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_THAT(j["dynamic_masks"]["source"].get<std::string>(), HasSubstr("detector (gt)"));
  EXPECT_GT(j["dynamic_masks"]["mean_detections_per_frame"].get<double>(), 0.0);

  r = RunDynoflow("run --path " + seq + " --detector gt --masks ignore --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("contradicts"));
  r = RunDynoflow("run --path " + seq + " --detector file --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("pipeline.detections"));
  r = RunDynoflow("run --path " + seq + " --masks ignore --set odometry.tracker.mode=klt --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("klt"));
}

TEST(CliTest, BenchReportsTheRatioToDis) {
  test::TempDir dir;
  const std::string seq = (dir.path() / "seq").string();
  ASSERT_EQ(RunDynoflow("synth --preset indoor_static --frames 4 --seed 1 --out " + seq).exit_code, 0);
  const std::string json = (dir.path() / "bench.json").string();
  const auto r = RunDynoflow("bench --path " + seq + " --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ratio frontend / DIS"));
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
  EXPECT_GT(j["frontend_ms_per_frame"].get<double>(), 0.0);
  EXPECT_GT(j["dis_ms_per_frame"].get<double>(), 0.0);
  EXPECT_NEAR(j["ratio"].get<double>(),
              j["frontend_ms_per_frame"].get<double>() / j["dis_ms_per_frame"].get<double>(), 1e-9);
  EXPECT_EQ(j["frames"].get<int>(), 3);
}

TEST(CliTest, MissingDatasetIsOneLineErrorWithExitCode1) {
  const auto r = RunDynoflow("info --dataset kitti_odometry --path /nonexistent/seq");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/seq"));
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(CliTest, UnknownDatasetTypeIsAnError) {
  test::TempDir dir;
  const auto r = RunDynoflow("info --dataset nope --path " + dir.path().string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("unknown dataset type 'nope'"));
}

TEST(CliTest, MalformedCalibrationNamesFileAndLine) {
  test::TempDir dir;
  test::WriteFile(dir.path() / "calib.txt", "P0: 1 0 0 0 0 1 0 0 0 0 1\n");  // 11 numbers
  test::WriteFile(dir.path() / "times.txt", "0.0\n");
  const auto r = RunDynoflow("info --dataset dynoflow --path " + dir.path().string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("calib.txt:1"));
}

TEST(CliTest, CorruptImageIsReportedOnRun) {
  test::TempDir dir;
  const std::string seq = (dir.path() / "seq").string();
  ASSERT_EQ(RunDynoflow("synth --preset indoor --frames 3 --seed 1 --out " + seq).exit_code, 0);
  test::WriteFile(dir.path() / "seq/image_0/000001.png", "not a png");
  const auto r = RunDynoflow("run --dataset dynoflow --path " + seq + " --out " + (dir.path() / "run").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("000001.png"));
  EXPECT_THAT(r.output, HasSubstr("the outputs of the 1 frame(s) before the error are in"));
}

// Options that do not fit the sequence fail before the first frame: nothing written, nothing claimed.
TEST(CliTest, ModeTheSequenceCannotRunIsAnErrorBeforeAnyOutput) {
  test::TempDir dir;
  const std::string seq = (dir.path() / "seq").string();
  ASSERT_EQ(RunDynoflow("synth --preset indoor --frames 3 --seed 1 --out " + seq).exit_code, 0);
  const auto out = dir.path() / "run";
  const auto r = RunDynoflow("run --path " + seq + " --mode stereo --out " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("stereo odometry needs a stereo sequence"));
  EXPECT_THAT(r.output, Not(HasSubstr("outputs")));
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliTest, EvalTrajRejectsMalformedFile) {
  test::TempDir dir;
  test::WriteFile(dir.path() / "gt.tum", "0.0 0 0 0 0 0 0 1\n0.1 0 0 1 0 0 0 1\n0.2 0 0 2 0 0 0 1\n");
  test::WriteFile(dir.path() / "est.tum", "0.0 0 0 0 0 0 0 1\n0.1 0 0 x 0 0 0 1\n");
  const auto r = RunDynoflow("eval traj --gt " + (dir.path() / "gt.tum").string() + " --est " +
                             (dir.path() / "est.tum").string() + " --format tum");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("est.tum:2"));
}

TEST(CliTest, BadOptionValueIsAnError) {
  const auto r = RunDynoflow("synth --preset moon --frames 2 --out /tmp/unused_dynoflow_synth");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("moon"));
}

}  // namespace
}  // namespace dynoflow
