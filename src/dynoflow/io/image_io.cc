#include "dynoflow/io/image_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "dynoflow/common/error.h"
#include "dynoflow/io/text_parse.h"

namespace dynoflow::io {
namespace {

constexpr float kFloTag = 202021.25f;
constexpr float kFloUnknown = 1e9f;

void CreateParentDirectories(const std::filesystem::path& file) {
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  if (ec) throw InputError(file, "cannot create the folder: " + ec.message());
}

cv::Mat ReadAnyDepth(const std::filesystem::path& file) {
  RequireFile(file);
  cv::Mat img = cv::imread(file.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw InputError(file, "cannot decode image (corrupt or unsupported format)");
  return img;
}

// The palette (BGR) of an indexed-colour PNG, nullopt for any other file. OpenCV expands palette images to
// colour, so masks stored as palette indices (e.g. Virtual KITTI 2 instancegt) are recovered from the
// palette, which PNG keeps uncompressed in its PLTE chunk.
std::optional<std::vector<cv::Vec3b>> ReadPngPalette(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::array<char, 8> signature{};
  if (!in.read(signature.data(), 8) || std::memcmp(signature.data(), "\x89PNG\r\n\x1a\n", 8) != 0) return std::nullopt;
  for (;;) {
    std::array<unsigned char, 8> header{};  // big-endian length, then the chunk type
    if (!in.read(reinterpret_cast<char*>(header.data()), 8)) return std::nullopt;
    const uint32_t length =
        (uint32_t{header[0]} << 24) | (uint32_t{header[1]} << 16) | (uint32_t{header[2]} << 8) | header[3];
    const std::string type(header.begin() + 4, header.end());
    if (type == "IDAT" || type == "IEND" || length > (1u << 20)) return std::nullopt;  // PLTE precedes IDAT
    std::vector<unsigned char> data(length);
    if (!in.read(reinterpret_cast<char*>(data.data()), length) || !in.ignore(4)) return std::nullopt;  // + CRC
    if (type == "IHDR" && (length < 13 || data[9] != 3)) return std::nullopt;  // colour type 3 = indexed
    if (type == "PLTE") {
      std::vector<cv::Vec3b> palette;
      for (size_t i = 0; i + 2 < data.size(); i += 3) palette.emplace_back(data[i + 2], data[i + 1], data[i]);
      return palette;
    }
  }
}

// Palette indices of an expanded (BGR or BGRA) palette image. Colours that repeat in the palette map to
// their first index (PIL pads palettes with black after the used entries).
cv::Mat PaletteIndices(const std::filesystem::path& file, const cv::Mat& expanded,
                       const std::vector<cv::Vec3b>& palette) {
  const auto key = [](const uint8_t* bgr) { return (uint32_t{bgr[0]} << 16) | (uint32_t{bgr[1]} << 8) | bgr[2]; };
  std::unordered_map<uint32_t, int32_t> index;
  for (size_t i = 0; i < palette.size(); ++i) index.emplace(key(palette[i].val), static_cast<int32_t>(i));
  if (expanded.depth() != CV_8U || expanded.channels() < 3) throw InputError(file, "unexpected palette PNG decoding");
  cv::Mat mask(expanded.size(), CV_32S);
  const int channels = expanded.channels();
  for (int y = 0; y < expanded.rows; ++y) {
    const uint8_t* in = expanded.ptr<uint8_t>(y);
    int32_t* out = mask.ptr<int32_t>(y);
    for (int x = 0; x < expanded.cols; ++x) {
      const auto it = index.find(key(in + channels * x));
      if (it == index.end()) throw InputError(file, "pixel colour not in the PNG palette");
      out[x] = it->second;
    }
  }
  return mask;
}

}  // namespace

cv::Mat ReadImage(const std::filesystem::path& file, bool grey) {
  RequireFile(file);
  cv::Mat img = cv::imread(file.string(), grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED);
  if (img.empty()) throw InputError(file, "cannot decode image (corrupt or unsupported format)");
  if (!grey) {
    if (img.depth() != CV_8U) {
      img = cv::imread(file.string(), cv::IMREAD_ANYCOLOR);  // 16-bit: reduce to 8-bit, keep grey grey
      if (img.empty()) throw InputError(file, "cannot decode image");
    }
    if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  }
  return img;
}

cv::Mat ReadDepthPng(const std::filesystem::path& file, double depth_scale) {
  cv::Mat raw = ReadAnyDepth(file);
  if (raw.depth() != CV_16U) throw InputError(file, "expected a 16-bit depth image");
  cv::Mat depth;
  raw.convertTo(depth, CV_32F, 1.0 / depth_scale);
  return depth;
}

void WriteDepthPng(const std::filesystem::path& file, const cv::Mat& depth_m, double depth_scale) {
  CV_Assert(depth_m.type() == CV_32F);
  cv::Mat raw(depth_m.size(), CV_16U);
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* in = depth_m.ptr<float>(y);
    uint16_t* out = raw.ptr<uint16_t>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      const double v = std::round(static_cast<double>(in[x]) * depth_scale);
      out[x] = (std::isfinite(v) && v > 0 && v <= 65535) ? static_cast<uint16_t>(v) : 0;
    }
  }
  WriteImage(file, raw);
}

cv::Mat ReadInstanceMask(const std::filesystem::path& file) {
  if (file.extension() == ".txt") {
    const auto lines = ReadTextLines(file);
    cv::Mat mask;
    for (const auto& line : lines) {
      const auto fields = SplitFields(line.text);
      if (mask.empty()) {
        mask = cv::Mat(static_cast<int>(lines.size()), static_cast<int>(fields.size()), CV_32S);
      }
      if (static_cast<int>(fields.size()) != mask.cols) {
        throw InputError(file, line.number, fmt::format("expected {} values, got {}", mask.cols, fields.size()));
      }
      const int row = static_cast<int>(&line - lines.data());
      for (int x = 0; x < mask.cols; ++x) {
        mask.at<int32_t>(row, x) = static_cast<int32_t>(ParseInt(fields[x], file, line.number));
      }
    }
    if (mask.empty()) throw InputError(file, "empty mask file");
    return mask;
  }
  RequireFile(file);
  const cv::Mat raw = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw InputError(file, "cannot decode image (corrupt or unsupported format)");
  if (const auto palette = ReadPngPalette(file)) return PaletteIndices(file, raw, *palette);
  if (raw.channels() != 1) {
    throw InputError(file, fmt::format("expected a single-channel mask, got {} channels", raw.channels()));
  }
  cv::Mat mask;
  raw.convertTo(mask, CV_32S);
  return mask;
}

void WriteInstanceMask(const std::filesystem::path& file, const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_32S);
  cv::Mat raw;
  mask.convertTo(raw, CV_16U);
  WriteImage(file, raw);
}

cv::Mat ReadFlo(const std::filesystem::path& file) {
  RequireFile(file);
  std::ifstream in(file, std::ios::binary);
  float tag = 0;
  int32_t w = 0, h = 0;
  in.read(reinterpret_cast<char*>(&tag), 4);
  in.read(reinterpret_cast<char*>(&w), 4);
  in.read(reinterpret_cast<char*>(&h), 4);
  if (!in || tag != kFloTag) throw InputError(file, "not a .flo file (bad header tag)");
  if (w <= 0 || h <= 0 || w > 100000 || h > 100000) throw InputError(file, fmt::format("bad .flo size {}x{}", w, h));
  const auto expected = static_cast<std::uintmax_t>(12 + 8ull * w * h);
  if (std::filesystem::file_size(file) < expected) {
    throw InputError(file, fmt::format("truncated .flo: {} bytes, expected {}", std::filesystem::file_size(file), expected));
  }
  cv::Mat flow(h, w, CV_32FC2);
  in.read(reinterpret_cast<char*>(flow.data), 8ll * w * h);
  if (!in) throw InputError(file, "truncated .flo data");
  cv::Vec2f* v = flow.ptr<cv::Vec2f>();  // continuous: a pointer walk, not a cv::MatIterator (5x slower here)
  for (const cv::Vec2f* end = v + flow.total(); v != end; ++v) {
    if (std::abs((*v)[0]) >= kFloUnknown || std::abs((*v)[1]) >= kFloUnknown) {
      *v = cv::Vec2f(std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN());
    }
  }
  return flow;
}

void WriteFlo(const std::filesystem::path& file, const cv::Mat& flow) {
  CV_Assert(flow.type() == CV_32FC2);
  CreateParentDirectories(file);
  std::ofstream out(file, std::ios::binary);
  if (!out) throw InputError(file, "cannot open for writing");
  const int32_t w = flow.cols, h = flow.rows;
  out.write(reinterpret_cast<const char*>(&kFloTag), 4);
  out.write(reinterpret_cast<const char*>(&w), 4);
  out.write(reinterpret_cast<const char*>(&h), 4);
  for (int y = 0; y < h; ++y) {
    const cv::Vec2f* row = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < w; ++x) {
      cv::Vec2f v = row[x];
      if (!std::isfinite(v[0]) || !std::isfinite(v[1])) v = cv::Vec2f(kFloUnknown, kFloUnknown);
      out.write(reinterpret_cast<const char*>(&v), 8);
    }
  }
  if (!out) throw InputError(file, "write error");
}

cv::Mat ReadKittiFlowPng(const std::filesystem::path& file) {
  RequireFile(file);
  cv::Mat raw = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw InputError(file, "cannot decode image (corrupt or unsupported format)");
  if (raw.type() != CV_16UC3) throw InputError(file, "expected a 16-bit 3-channel KITTI flow PNG");
  cv::Mat flow(raw.size(), CV_32FC2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < raw.rows; ++y) {
    const cv::Vec3w* in = raw.ptr<cv::Vec3w>(y);
    cv::Vec2f* out = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < raw.cols; ++x) {
      // OpenCV loads BGR: channel 2 = u, 1 = v, 0 = valid.
      if (in[x][0] == 0) {
        out[x] = cv::Vec2f(nan, nan);
      } else {
        out[x] = cv::Vec2f((in[x][2] - 32768.0f) / 64.0f, (in[x][1] - 32768.0f) / 64.0f);
      }
    }
  }
  return flow;
}

void WriteKittiFlowPng(const std::filesystem::path& file, const cv::Mat& flow) {
  CV_Assert(flow.type() == CV_32FC2);
  cv::Mat raw(flow.size(), CV_16UC3);
  for (int y = 0; y < flow.rows; ++y) {
    const cv::Vec2f* in = flow.ptr<cv::Vec2f>(y);
    cv::Vec3w* out = raw.ptr<cv::Vec3w>(y);
    for (int x = 0; x < flow.cols; ++x) {
      const bool valid = std::isfinite(in[x][0]) && std::isfinite(in[x][1]);
      auto enc = [](float f) {
        return static_cast<uint16_t>(std::clamp(std::lround(f * 64.0f + 32768.0f), 0l, 65535l));
      };
      out[x] = valid ? cv::Vec3w(1, enc(in[x][1]), enc(in[x][0])) : cv::Vec3w(0, 0, 0);
    }
  }
  WriteImage(file, raw);
}

cv::Mat ReadFlow(const std::filesystem::path& file) {
  const auto ext = file.extension().string();
  if (ext == ".flo") return ReadFlo(file);
  if (ext == ".png") return ReadKittiFlowPng(file);
  throw InputError(file, "unknown flow format (expected .flo or KITTI .png)");
}

void WriteFlow(const std::filesystem::path& file, const cv::Mat& flow) {
  const auto ext = file.extension().string();
  if (ext == ".flo") return WriteFlo(file, flow);
  if (ext == ".png") return WriteKittiFlowPng(file, flow);
  throw InputError(file, "unknown flow format (expected .flo or KITTI .png)");
}

void WriteImage(const std::filesystem::path& file, const cv::Mat& image) {
  CreateParentDirectories(file);
  bool ok = false;
  try {
    ok = cv::imwrite(file.string(), image);
  } catch (const cv::Exception& e) {
    throw InputError(file, std::string("cannot write image: ") + e.what());
  }
  if (!ok) throw InputError(file, "cannot write image");
}

}  // namespace dynoflow::io
