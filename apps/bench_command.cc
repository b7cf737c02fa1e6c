// dynoflow bench --path DIR [--dataset TYPE] [--config FILE] [--set KEY=VALUE]... [--frames N] [--threads T]
//                [--repetitions R] [--json FILE]

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "dynoflow/io/json_io.h"
#include "dynoflow/pipeline/benchmark.h"
#include "dynoflow/pipeline/pipeline.h"

namespace dynoflow::apps {

void AddBenchCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "bench", "Time the visual-odometry front end per stage next to plain OpenCV DIS on the same frames");
  struct Args {
    DatasetArgs dataset;
    std::string config;
    std::vector<std::string> overrides;
    pipeline::BenchmarkOptions bench;
    std::string json;
  };
  auto args = std::make_shared<Args>();
  AddDatasetOptions(*cmd, args->dataset);
  cmd->add_option("--config", args->config, "options file (as for run), e.g. config/kitti_odometry/dynoflow.yaml")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", args->overrides, "override one option, e.g. --set odometry.tracker.mode=klt");
  cmd->add_option("--frames", args->bench.max_frames, "frames to load and time (-1: all)")->capture_default_str();
  cmd->add_option("--threads", args->bench.threads, "OpenCV threads while timing")->capture_default_str();
  cmd->add_option("--repetitions", args->bench.repetitions, "runs over the frames")->capture_default_str();
  cmd->add_option("--json", args->json, "also write the result as JSON");
  cmd->callback([args] {
    const pipeline::PipelineOptions options = pipeline::LoadPipelineOptions(args->config, args->overrides);
    io::DatasetOptions dataset_options = ToDatasetOptions(args->dataset);
    dataset_options.skip_flow = !options.odometry.use_dataset_flow;
    const auto dataset = io::OpenDataset(args->dataset.type, args->dataset.path, dataset_options);
    const pipeline::BenchmarkResult r = pipeline::RunBenchmark(*dataset, options.odometry, args->bench);
    fmt::print("{} frames timed ({} keyframes) x {} runs, {} thread(s), {}x{}\n", r.frames, r.keyframes,
               args->bench.repetitions, r.threads, dataset->Info().left.width, dataset->Info().left.height);
    fmt::print("{:<16} {:>12}\n", "stage", "ms / frame");
    for (const auto& [stage, ms] : r.stage_ms_per_frame) fmt::print("{:<16} {:>12.2f}\n", stage, ms);
    fmt::print("window_ba per keyframe: {:.2f} ms\n", r.window_ba_ms_per_keyframe);
    fmt::print("frontend (flow + tracking + measurements + pnp + motion_ba): {:.2f} ms/frame\n",
               r.frontend_ms_per_frame);
    fmt::print("plain OpenCV DIS (default preset, forward):                 {:.2f} ms/frame\n", r.dis_ms_per_frame);
    fmt::print("ratio frontend / DIS: {:.2f}\n", r.ratio);
    if (!args->json.empty()) io::WriteJsonFile(args->json, r.ToJson());
  });
}

}  // namespace dynoflow::apps
