#include "dynoflow/io/dataset.h"

#include <algorithm>
#include <cctype>
#include <functional>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "dynoflow/common/error.h"
#include "dynoflow/io/readers.h"

namespace dynoflow::io {
namespace {

using Opener = std::function<std::unique_ptr<Dataset>(const std::filesystem::path&, const DatasetOptions&)>;

const std::map<std::string, Opener>& Openers() {
  static const std::map<std::string, Opener> kOpeners = {
      {"kitti_odometry", OpenKittiOdometry}, {"kitti_tracking", OpenKittiTracking}, {"tum", OpenTum},
      {"euroc", OpenEuroc},                  {"vkitti2", OpenVkitti2},              {"dynoflow", OpenDynoflowSequence},
  };
  return kOpeners;
}

}  // namespace

const std::vector<std::string>& DatasetTypes() {
  static const std::vector<std::string> kTypes = {"kitti_odometry", "kitti_tracking", "tum",
                                                  "euroc",          "vkitti2",        "dynoflow"};
  return kTypes;
}

std::string DetectDatasetType(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(path)) throw InputError(path, "dataset folder not found");
  const auto has = [&](const char* name) { return fs::exists(path / name); };
  if (has("mav0") || (has("cam0") && has("imu0"))) return "euroc";
  if (has("rgb.txt") && has("depth.txt")) return "tum";
  if (has("image_02") || has("training/image_02")) return "kitti_tracking";
  if (has("calib.txt") && has("times.txt")) {
    // A dynoflow folder carries ground truth and dense layers that a KITTI odometry sequence has not.
    const bool dynoflow = has("pose_gt.txt") || has("object_pose.txt") || has("depth") || has("flow") || has("semantic");
    return dynoflow ? "dynoflow" : "kitti_odometry";
  }
  if (has("frames") || has("clone")) return "vkitti2";
  throw InputError(path, fmt::format("cannot tell the dataset type from the folder's contents; pass --dataset "
                                     "(one of: {})", fmt::join(DatasetTypes(), ", ")));
}

std::unique_ptr<Dataset> OpenDataset(const std::string& type_or_auto, const std::filesystem::path& path,
                                     const DatasetOptions& options) {
  const std::string type = type_or_auto == "auto" ? DetectDatasetType(path) : type_or_auto;
  const auto it = Openers().find(type);
  if (it == Openers().end()) {
    throw InputError(fmt::format("unknown dataset type '{}' (expected one of: {})", type,
                                 fmt::join(DatasetTypes(), ", ")));
  }
  if (!std::filesystem::exists(path)) throw InputError(path, "dataset folder not found");
  return it->second(path, options);
}

std::string ToString(ObjectClass c) {
  switch (c) {
    case ObjectClass::kCar: return "car";
    case ObjectClass::kVan: return "van";
    case ObjectClass::kTruck: return "truck";
    case ObjectClass::kBus: return "bus";
    case ObjectClass::kPedestrian: return "pedestrian";
    case ObjectClass::kCyclist: return "cyclist";
    case ObjectClass::kMotorcycle: return "motorcycle";
    case ObjectClass::kTram: return "tram";
    case ObjectClass::kMisc: return "misc";
    case ObjectClass::kUnknown: return "unknown";
  }
  return "unknown";
}

bool IsVehicle(ObjectClass c) {
  return c == ObjectClass::kCar || c == ObjectClass::kVan || c == ObjectClass::kTruck || c == ObjectClass::kBus ||
         c == ObjectClass::kTram;
}

ObjectClass ObjectClassFromString(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char ch) { return std::tolower(ch); });
  static const std::map<std::string, ObjectClass> kNames = {
      {"car", ObjectClass::kCar},           {"van", ObjectClass::kVan},
      {"truck", ObjectClass::kTruck},       {"bus", ObjectClass::kBus},
      {"pedestrian", ObjectClass::kPedestrian}, {"person", ObjectClass::kPedestrian},
      {"person_sitting", ObjectClass::kPedestrian}, {"cyclist", ObjectClass::kCyclist},
      {"bicycle", ObjectClass::kCyclist},   {"motorcycle", ObjectClass::kMotorcycle},
      {"tram", ObjectClass::kTram},         {"misc", ObjectClass::kMisc},
  };
  const auto it = kNames.find(n);
  return it == kNames.end() ? ObjectClass::kUnknown : it->second;
}

}  // namespace dynoflow::io
