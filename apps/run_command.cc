// dynoflow run --dataset TYPE --path DIR --out DIR [--config FILE] [--set KEY=VALUE]... [--mode M]
//              [--frontend NAME] [--masks dataset|detector|ignore|none] [--detector NAME] [--frames N]

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apps/commands.h"
#include "dynoflow/common/error.h"
#include "dynoflow/perception/detector.h"
#include "dynoflow/pipeline/pipeline.h"

namespace dynoflow::apps {
namespace {

// Progress on stderr: a rewritten line on a terminal, a line every 10 % otherwise.
void PrintProgress(size_t done, size_t total) {
  static const bool tty = isatty(fileno(stderr));
  if (tty) {
    std::fprintf(stderr, "\rframe %zu/%zu", done, total);
    if (done == total) std::fprintf(stderr, "\n");
  } else if (total > 0 && (done * 10 / total != (done - 1) * 10 / total || done == total)) {
    std::fprintf(stderr, "frame %zu/%zu\n", done, total);
  }
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Run the pipeline on a dataset and write trajectories and a summary");
  struct Args {
    DatasetArgs dataset;
    std::string out;
    int frames = -1;
    std::string config;
    std::vector<std::string> overrides;
    std::string mode;
    std::string frontend;
    std::string masks;
    std::string detector;
  };
  auto args = std::make_shared<Args>();
  AddDatasetOptions(*cmd, args->dataset);
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--frames", args->frames, "process at most this many frames (default: all)");
  cmd->add_option("--config", args->config,
                  "options file with `pipeline` and `odometry` sections, e.g. config/kitti_odometry/dynoflow.yaml "
                  "(default: built-in defaults)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", args->overrides,
                  "override one option, as if the config had it, e.g. --set odometry.tracker.mode=klt (repeatable)");
  cmd->add_option("--mode", args->mode, "camera mode, overrides the config (default: auto = stereo, else rgbd, else mono)")
      ->check(CLI::IsMember({"auto", "stereo", "rgbd", "mono"}));
  cmd->add_option("--frontend", args->frontend,
                  fmt::format("camera tracker, overrides the config ({}; default vo)",
                              fmt::join(pipeline::FrontendNames(), ", ")));
  cmd->add_option("--masks", args->masks,
                  fmt::format("where moving things are, overrides the config ({}; default dataset: its instance "
                              "masks when it has them; ignore: class-agnostic motion segmentation)",
                              fmt::join(pipeline::MaskSourceNames(), ", ")));
  cmd->add_option("--detector", args->detector,
                  fmt::format("find moving things with this 2D detector and ByteTrack ({}); implies --masks detector",
                              fmt::join(perception::DetectorNames(), ", ")));
  cmd->callback([args] {
    pipeline::PipelineOptions options = pipeline::LoadPipelineOptions(args->config, args->overrides);
    if (!args->frontend.empty()) options.frontend = args->frontend;
    if (!args->detector.empty()) {
      if (!args->masks.empty() && args->masks != "detector") {
        throw InputError(fmt::format("--detector {} contradicts --masks {}", args->detector, args->masks));
      }
      options.detector = args->detector;
      options.masks = "detector";
    }
    if (!args->masks.empty()) options.masks = args->masks;
    if (const Status status = options.Validate(); !status.ok()) throw InputError("command line", status.message());
    if (!args->mode.empty()) options.odometry.mode = *odometry::ParseOdometryMode(args->mode);
    io::DatasetOptions dataset_options = ToDatasetOptions(args->dataset);
    dataset_options.skip_flow = !options.odometry.use_dataset_flow;  // ~10 ms a frame of .flo reading otherwise
    const auto dataset = io::OpenDataset(args->dataset.type, args->dataset.path, dataset_options);
    pipeline::RunOptions run;
    run.out_dir = args->out;
    run.max_frames = args->frames;
    run.progress = PrintProgress;
    pipeline::RunSummary s;
    try {
      s = pipeline::RunSequence(*dataset, options, run);
    } catch (const pipeline::RunStopped& e) {
      fmt::print(stderr, "the outputs of the {} frame(s) before the error are in {} (summary.json: \"error\")\n",
                 e.frames_written(), args->out);
      throw;
    }
    fmt::print("processed {} frames in {:.2f} s ({} with a pose); wrote {} to {}\n", s.frames, s.wall_s,
               s.valid_poses, fmt::join(s.written, ", "), args->out);
    fmt::print("frontend: {}\n", s.frontend);
    fmt::print("{:<14} {:>10} {:>10} {:>10}\n", "stage", "mean ms", "median ms", "max ms");
    for (const auto& stage : s.timings.Stages()) {
      const StageTiming t = s.timings.Get(stage);
      fmt::print("{:<14} {:>10.2f} {:>10.2f} {:>10.2f}\n", stage, t.mean_ms, t.median_ms, t.max_ms);
    }
    for (const auto& w : s.warnings) fmt::print("warning: {}\n", w);
  });
}

}  // namespace dynoflow::apps
