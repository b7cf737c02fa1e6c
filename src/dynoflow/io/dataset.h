#pragma once
// Dataset readers behind one interface. Opening a dataset parses its index files and calibration and
// validates them (counts, numbers, files present); Load(i) reads frame i's images. All bad input raises
// dynoflow::InputError naming the file (and line).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dynoflow/io/frame_input.h"

namespace dynoflow::io {

class Dataset {
 public:
  virtual ~Dataset() = default;
  virtual const SequenceInfo& Info() const = 0;
  size_t Size() const { return Info().num_frames; }
  // Frame i in [0, Size()). Throws InputError when a file of that frame is missing or unreadable.
  virtual FrameInput Load(size_t i) const = 0;
};

// Reader options that apply to some dataset types only.
struct DatasetOptions {
  // KITTI odometry/tracking: use the colour cameras (image_2/3) instead of grey (image_0/1) when both exist.
  bool kitti_color = false;
  // KITTI tracking: sequence id, e.g. "0001"; empty = the only sequence present, else an error.
  std::string sequence;
  // TUM: maximum |t_rgb - t_depth| for association, seconds.
  double tum_max_dt_s = 0.02;
  // TUM: "fr1", "fr2", "fr3" to force the standard calibration; empty = calib.txt or the folder name.
  std::string tum_camera;
  // VKITTI2: variation folder ("clone", "fog", ...) when the path is a scene folder; Camera_0 is the left.
  std::string vkitti2_variation = "clone";
  // Skip loading images (index and ground truth only); used by `info` and evaluation.
  bool skip_images = false;
  // dynoflow: skip the precomputed dense flows (flow/, flow_bw/), which only odometry.use_dataset_flow reads.
  bool skip_flow = false;
};

// Names accepted by OpenDataset: kitti_odometry, kitti_tracking, tum, euroc, vkitti2, dynoflow.
const std::vector<std::string>& DatasetTypes();

// The dataset type of the folder at `path`, told from the files each layout must have (EuRoC mav0/,
// TUM rgb.txt + depth.txt, KITTI tracking image_02/, dynoflow calib.txt + times.txt + ground-truth or
// dense layers, KITTI odometry calib.txt + times.txt, VKITTI2 frames/ or clone/). InputError when the
// folder is missing or matches no layout.
std::string DetectDatasetType(const std::filesystem::path& path);

// Opens the dataset of `type` ("auto": DetectDatasetType) at `path`. Throws InputError for an unknown type
// or unreadable input.
std::unique_ptr<Dataset> OpenDataset(const std::string& type, const std::filesystem::path& path,
                                     const DatasetOptions& options = {});

}  // namespace dynoflow::io
