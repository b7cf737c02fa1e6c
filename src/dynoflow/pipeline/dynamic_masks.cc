#include "dynoflow/pipeline/dynamic_masks.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "dynoflow/common/error.h"
#include "dynoflow/flow/dense_flow.h"
#include "dynoflow/flow/flow_consistency.h"
#include "dynoflow/perception/box_mask.h"
#include "dynoflow/perception/motion_segmentation.h"
#include "dynoflow/pipeline/depth_source.h"
#include "dynoflow/tracking/byte_tracker.h"

namespace dynoflow::pipeline {
namespace {

// ByteTrack tuned for the sequence's frame rate and image (byte_tracker.h, notes d and e).
tracking::ByteTrackerOptions TrackerOptionsFor(const io::SequenceInfo& info) {
  tracking::ByteTrackerOptions o;
  const double duration_s = info.duration_s();
  if (info.num_frames > 1 && duration_s > 0.0) {
    const double rate_hz = static_cast<double>(info.num_frames - 1) / duration_s;
    o.frame_rate_hz = rate_hz;
    if (rate_hz <= 15.0) o.kalman.std_weight_velocity = 1.0 / 80.0;
  }
  o.image_size = cv::Size(info.left.width, info.left.height);
  return o;
}

// The tracks matched in the latest Update by detection index (tentative ones included), and whether each is
// confirmed.
struct MatchedTrack {
  int64_t id = 0;
  bool confirmed = false;
};
std::unordered_map<int, MatchedTrack> MatchedByDetection(const tracking::ByteTracker& tracker) {
  std::unordered_map<int, MatchedTrack> out;
  for (const tracking::TrackedBox& t : tracker.Tracks()) {
    if (t.detection_index < 0 || t.last_frame != tracker.num_frames() - 1) continue;
    out[t.detection_index] = {t.id.value(), t.state == tracking::TrackState::kTracked};
  }
  return out;
}

// The dense residual test of the flow k-1 -> k under the measured camera motion, at the working resolution
// of ClassAgnosticOptions (scene-flow residuals with dense depth, epipolar without), on forward-backward
// consistent, textured pixels. Shared by the class-agnostic regions and the static-instance test.
class DenseMotionTest {
 public:
  struct Result {
    cv::Mat flow;        // CV_32FC2 k-1 -> k at the working resolution
    cv::Mat ratio;       // CV_32F chi2 / quantile in frame k-1 (> 1 = outlier), NaN where untested
    cv::Mat depth_prev;  // CV_32F depth of frame k-1 (empty without depth)
  };

  // `shared`: the depth at options.scale, when another stage matches it too; else the test's own.
  DenseMotionTest(const ClassAgnosticOptions& options, const io::SequenceInfo& info, odometry::OdometryMode mode,
                  std::shared_ptr<SharedFrameDepth> shared = nullptr)
      : options_(options),
        depth_(shared ? std::move(shared) : std::make_shared<SharedFrameDepth>(DepthSource(info, mode, options.scale))) {
    DYNOFLOW_CHECK(depth_->source().scale() == options.scale) << "shared depth at another resolution";
    const double s = options.scale;
    const double flow_sigma = options.flow_sigma_px * s;
    if (!uses_depth()) {
      noise_ = perception::NoiseModel::Monocular(flow_sigma);
    } else if (mode == odometry::OdometryMode::kStereo) {
      noise_ = perception::NoiseModel::Stereo(flow_sigma, options.disparity_sigma_px * s, camera().fx,
                                              info.stereo->Baseline());
    } else {
      noise_ = perception::NoiseModel::Rgbd(flow_sigma, options.rgbd_k_per_m);
    }
    noise_.flow_sigma_rel = options.flow_sigma_rel;
  }

  bool uses_depth() const { return depth_->source().available(); }
  const geometry::PinholeCamera& camera() const { return depth_->source().camera(); }
  cv::Size size() const { return cv::Size(camera().width, camera().height); }

  // Once per frame, after its camera pose: the residuals of the flow from the previous frame; nullopt for
  // the first frame, after a frame without a pose, and without flow.
  std::optional<Result> Update(const io::FrameInput& frame, const MaskObservation& observation, TimingStats& timings) {
    cv::Mat depth;
    if (uses_depth()) {
      ScopedTimer timer(timings, "segmentation_depth");
      depth = depth_->Get(frame);
    }
    std::optional<Result> result;
    if (has_prev_ && prev_valid_ && observation.pose_valid && !observation.flow_fw.empty()) {
      result = Test(observation, depth);
    }
    prev_textured_ = Textured(frame.left);
    has_prev_ = true;
    prev_valid_ = observation.pose_valid;
    prev_T_w_c_ = observation.T_w_c;
    prev_depth_ = depth;
    return result;
  }

 private:
  Result Test(const MaskObservation& observation, const cv::Mat& depth_cur) const {
    Result r;
    cv::resize(observation.flow_fw, r.flow, size(), 0, 0, cv::INTER_NEAREST);
    r.flow *= options_.scale;
    cv::Mat valid = flow::FlowValidMask(r.flow) & prev_textured_;
    if (!observation.flow_bw.empty()) {
      cv::Mat flow_bw;
      cv::resize(observation.flow_bw, flow_bw, size(), 0, 0, cv::INTER_NEAREST);
      flow_bw *= options_.scale;
      valid &= flow::CheckForwardBackward(r.flow, flow_bw, static_cast<float>(options_.max_fb_error_px * options_.scale))
                   .consistent;
    }
    const geometry::SE3d T_cur_prev = observation.T_w_c.inverse() * prev_T_w_c_;
    r.ratio = perception::ComputeDenseResiduals(r.flow, prev_depth_, depth_cur, camera(), T_cur_prev, noise_,
                                                perception::OutlierTest(options_.outlier_probability), valid)
                  .ratio;
    r.depth_prev = prev_depth_;
    return r;
  }

  // 255 where the image at the working resolution has texture (ClassAgnosticOptions::min_gradient).
  cv::Mat Textured(const cv::Mat& image) const {
    cv::Mat grey;
    cv::resize(flow::ToGrey(image), grey, size(), 0, 0, cv::INTER_AREA);
    cv::Mat gx, gy;
    cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);  // grey levels per px of the working resolution
    cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
    cv::Mat magnitude = cv::abs(gx) + cv::abs(gy);
    cv::blur(magnitude, magnitude, cv::Size(5, 5));
    return magnitude >= options_.min_gradient / options_.scale;
  }

  ClassAgnosticOptions options_;
  std::shared_ptr<SharedFrameDepth> depth_;
  perception::NoiseModel noise_;
  bool has_prev_ = false;
  bool prev_valid_ = false;
  geometry::SE3d prev_T_w_c_;
  cv::Mat prev_depth_;
  cv::Mat prev_textured_;
};

// Which instances of the dataset's or a detector's masks are static (parked cars, people standing): their
// pixels' residuals under the camera motion (DenseMotionTest, on the previous frame's instance mask)
// decide per frame, as perception::DecideInstanceMotion does for points; an instance is static after
// StaticInstanceOptions::static_frames such decisions in a row and moving again after moving_frames moving
// ones in a row.
// Unknown and moving instances stay out of the camera pose.
class StaticInstanceFilter {
 public:
  StaticInstanceFilter(const StaticInstanceOptions& options, const ClassAgnosticOptions& test,
                       const io::SequenceInfo& info, odometry::OdometryMode mode,
                       std::shared_ptr<SharedFrameDepth> depth)
      : options_(options),
        test_(test, info, mode, std::move(depth)),
        min_pixels_(std::max(1, static_cast<int>(std::lround(options.min_pixels * test.scale * test.scale)))) {}

  // `mask` (CV_32S) without the pixels of instances known to be static.
  cv::Mat Filter(const cv::Mat& mask) const {
    if (mask.empty() || static_ids_.empty()) return mask;
    cv::Mat out = mask.clone();
    out.forEach<int>([&](int& id, const int*) {
      if (id > 0 && static_ids_.count(id)) id = 0;
    });
    return out;
  }

  // After the camera pose of the frame whose instances are `mask` (CV_32S, empty = none).
  void Update(const io::FrameInput& frame, const cv::Mat& mask, const MaskObservation& observation,
              TimingStats& timings) {
    ScopedTimer timer(timings, "static_instances");
    const std::optional<DenseMotionTest::Result> r = test_.Update(frame, observation, timings);
    if (r && !prev_mask_.empty()) Decide(r->ratio);
    prev_mask_ = cv::Mat();
    if (!mask.empty()) cv::resize(mask, prev_mask_, test_.size(), 0, 0, cv::INTER_NEAREST);
  }

  size_t NumStatic() const { return static_ids_.size(); }
  int64_t StaticDecisions() const { return static_decisions_; }

 private:
  void Decide(const cv::Mat& ratio) {
    std::unordered_map<int, std::pair<int, int>> counts;  // id -> (tested pixels, outliers)
    for (int v = 0; v < ratio.rows; ++v) {
      const float* q = ratio.ptr<float>(v);
      const int* id = prev_mask_.ptr<int>(v);
      for (int u = 0; u < ratio.cols; ++u) {
        if (id[u] <= 0 || !std::isfinite(q[u])) continue;
        auto& c = counts[id[u]];
        ++c.first;
        c.second += q[u] > 1.0f ? 1 : 0;
      }
    }
    for (const auto& [id, c] : counts) {
      if (c.first < min_pixels_) continue;  // too little seen: no decision
      if (static_cast<double>(c.second) > options_.moving_fraction * c.first) {
        streak_[id] = 0;
        if (++moving_streak_[id] >= options_.moving_frames) static_ids_.erase(id);
      } else {
        moving_streak_[id] = 0;
        if (++streak_[id] >= options_.static_frames) {
          static_ids_.insert(id);
          ++static_decisions_;
        }
      }
    }
  }
  StaticInstanceOptions options_;
  DenseMotionTest test_;
  int min_pixels_;  // at the working resolution
  cv::Mat prev_mask_;  // the previous frame's instances at the working resolution
  std::unordered_map<int, int> streak_;         // consecutive static decisions per id
  std::unordered_map<int, int> moving_streak_;  // consecutive moving decisions per id
  std::set<int> static_ids_;
  int64_t static_decisions_ = 0;
};

class DatasetMasks final : public MaskSource {
 public:
  std::string Name() const override { return "dataset"; }
  cv::Mat TrackerMask(const io::FrameInput& frame, TimingStats&) override {
    mask_ = frame.instance_mask;
    return mask_;
  }
  InstanceMasks Instances(const io::FrameInput& frame, const MaskObservation&, TimingStats&) override {
    InstanceMasks out{frame.instance_mask, {}};
    for (const io::ObjectGt& object : frame.objects_gt) out.classes[object.id.value()] = object.cls;
    return out;
  }
  cv::Mat InstanceHint() const override { return mask_; }

 private:
  cv::Mat mask_;  // this frame's
};

class DetectorMasks final : public MaskSource {
 public:
  DetectorMasks(const perception::DetectorOptions& options, const io::SequenceInfo& info,
                odometry::OdometryMode mode)
      : detector_(perception::CreateDetector(options)), tracker_(TrackerOptionsFor(info)), info_(info) {
    DepthSource depth(info, mode, kScale);
    if (depth.available()) depth_ = std::make_shared<SharedFrameDepth>(std::move(depth));
    box_options_.refine_with_crf = false;  // the CRF's boundary gain is not worth its time per frame here
  }

  std::string Name() const override { return "detector (" + detector_->Name() + ")"; }
  // The depth of the box masks (nullptr without dense depth), for another stage at its resolution.
  const std::shared_ptr<SharedFrameDepth>& depth() const { return depth_; }

  cv::Mat TrackerMask(const io::FrameInput& frame, TimingStats& timings) override {
    std::vector<io::Detection> detections;
    {
      ScopedTimer timer(timings, "detection");
      detections = detector_->Detect(frame);
    }
    ScopedTimer timer(timings, "detection_masks");
    tracker_.Update(detections);
    const std::unordered_map<int, MatchedTrack> matched = MatchedByDetection(tracker_);
    // Every detection is left out of the camera pose; unmatched ones (below the new-track score) get
    // ids after the tracks' so that they stay apart.
    std::vector<std::pair<int, cv::Rect2d>> boxes;
    int next_free = static_cast<int>(tracker_.num_ids()) + 1;
    classes_.clear();
    for (size_t i = 0; i < detections.size(); ++i) {
      const auto it = matched.find(static_cast<int>(i));
      const int id = it != matched.end() ? static_cast<int>(it->second.id) : next_free++;
      if (it != matched.end() && it->second.confirmed) classes_[id] = detections[i].cls;
      boxes.emplace_back(id, detections[i].box);
    }
    detections_sum_ += static_cast<double>(detections.size());
    ++frames_;
    mask_ = BoxesToMask(frame, boxes);
    // Only confirmed tracks are objects.
    instances_ = cv::Mat::zeros(mask_.size(), CV_32S);
    for (int y = 0; y < mask_.rows; ++y) {
      const int* in = mask_.ptr<int>(y);
      int* o = instances_.ptr<int>(y);
      for (int x = 0; x < mask_.cols; ++x) o[x] = in[x] > 0 && classes_.count(in[x]) ? in[x] : 0;
    }
    return mask_;
  }

  InstanceMasks Instances(const io::FrameInput&, const MaskObservation&, TimingStats&) override {
    return {instances_, classes_};
  }
  cv::Mat InstanceHint() const override { return instances_; }

  nlohmann::json Stats() const override {
    return {{"source", Name()},
            {"mean_detections_per_frame", detections_sum_ / std::max<int64_t>(1, frames_)},
            {"track_ids", tracker_.num_ids()},
            {"box_masks", depth_ ? "depth (box_mask.h, half resolution)" : "boxes"}};
  }

 private:
  static constexpr double kScale = 0.5;

  cv::Mat BoxesToMask(const io::FrameInput& frame, const std::vector<std::pair<int, cv::Rect2d>>& boxes) const {
    const cv::Size size(info_.left.width, info_.left.height);
    cv::Mat mask = cv::Mat::zeros(size, CV_32S);
    if (boxes.empty()) return mask;
    if (!depth_) {
      // Nearer boxes (lower bottom edge on a ground plane) are drawn last, over farther ones.
      std::vector<std::pair<int, cv::Rect2d>> sorted = boxes;
      std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
        return a.second.br().y < b.second.br().y;
      });
      for (const auto& [id, box] : sorted) {
        const cv::Rect r = cv::Rect(cv::Point(static_cast<int>(std::floor(box.x)), static_cast<int>(std::floor(box.y))),
                                    cv::Point(static_cast<int>(std::ceil(box.br().x)), static_cast<int>(std::ceil(box.br().y)))) &
                           cv::Rect(cv::Point(0, 0), size);
        mask(r).setTo(id);
      }
      return mask;
    }
    const cv::Mat depth = depth_->Get(frame);
    cv::Mat image;
    cv::resize(frame.left, image, depth.size(), 0, 0, cv::INTER_AREA);
    std::vector<std::pair<int, cv::Rect2d>> scaled;
    for (const auto& [id, box] : boxes) {
      scaled.emplace_back(id, cv::Rect2d(box.x * kScale, box.y * kScale, box.width * kScale, box.height * kScale));
    }
    const cv::Mat small = perception::InstanceMaskFromBoxes(scaled, image, depth, cv::Mat(), box_options_);
    cv::resize(small, mask, size, 0, 0, cv::INTER_NEAREST);
    return mask;
  }

  std::unique_ptr<perception::Detector> detector_;
  tracking::ByteTracker tracker_;
  io::SequenceInfo info_;
  std::shared_ptr<SharedFrameDepth> depth_;
  perception::BoxMaskOptions box_options_;
  cv::Mat mask_;  // this frame's, by id (confirmed, tentative and unmatched detections)
  cv::Mat instances_;  // mask_ with the confirmed ids only
  std::unordered_map<int64_t, io::ObjectClass> classes_;  // confirmed ids of this frame
  double detections_sum_ = 0.0;
  int64_t frames_ = 0;
};

// Wraps the dataset or detector source: instances found static are given back to the camera tracker.
class StaticFilteredMasks final : public MaskSource {
 public:
  // `depth`: the inner source's depth when at test.scale (matched once a frame), else nullptr.
  StaticFilteredMasks(std::unique_ptr<MaskSource> inner, const StaticInstanceOptions& options,
                      const ClassAgnosticOptions& test, const io::SequenceInfo& info, odometry::OdometryMode mode,
                      std::shared_ptr<SharedFrameDepth> depth)
      : inner_(std::move(inner)), filter_(options, test, info, mode, std::move(depth)) {}

  std::string Name() const override { return inner_->Name() + " without static instances"; }

  cv::Mat TrackerMask(const io::FrameInput& frame, TimingStats& timings) override {
    mask_ = inner_->TrackerMask(frame, timings);
    if (!mask_.empty() && mask_.type() != CV_32S) mask_.convertTo(mask_, CV_32S);
    return filter_.Filter(mask_);
  }

  InstanceMasks Instances(const io::FrameInput& frame, const MaskObservation& observation,
                          TimingStats& timings) override {
    InstanceMasks out = inner_->Instances(frame, observation, timings);
    filter_.Update(frame, mask_, observation, timings);
    return out;
  }
  // The instances are the inner source's, static ones included.
  cv::Mat InstanceHint() const override { return inner_->InstanceHint(); }

  nlohmann::json Stats() const override {
    nlohmann::json j = inner_->Stats();
    j["source"] = Name();
    j["static_instances_now"] = filter_.NumStatic();
    j["static_decisions"] = filter_.StaticDecisions();
    return j;
  }

 private:
  std::unique_ptr<MaskSource> inner_;
  StaticInstanceFilter filter_;
  cv::Mat mask_;  // the inner source's tracker mask of this frame
};

class ClassAgnosticMasks final : public MaskSource {
 public:
  ClassAgnosticMasks(const ClassAgnosticOptions& options, const io::SequenceInfo& info, odometry::OdometryMode mode)
      : options_(options), info_(info), test_(options, info, mode), tracker_(TrackerOptionsFor(info)) {
    const double s = options.scale;
    regions_.min_ratio = options.min_ratio;
    regions_.open_radius_px = options.open_radius_px;
    regions_.min_area_px = std::max(1, static_cast<int>(std::lround(options.min_area_px * s * s)));
  }

  std::string Name() const override {
    return fmt::format("ignore (class-agnostic motion segmentation, {} residuals)",
                       test_.uses_depth() ? "scene-flow" : "epipolar");
  }

  cv::Mat TrackerMask(const io::FrameInput&, TimingStats&) override { return predicted_; }

  InstanceMasks Instances(const io::FrameInput& frame, const MaskObservation& observation,
                          TimingStats& timings) override {
    ScopedTimer timer(timings, "motion_segmentation");
    predicted_ = cv::Mat();
    InstanceMasks out;
    if (const std::optional<DenseMotionTest::Result> r = test_.Update(frame, observation, timings)) out = Segment(*r);
    ++frames_;
    return out;
  }

  nlohmann::json Stats() const override {
    const double n = std::max<double>(1.0, static_cast<double>(frames_));
    return {{"source", Name()},
            {"mean_regions_per_frame", regions_sum_ / n},
            {"mean_moving_share_of_image", moving_share_sum_ / n},
            {"track_ids", tracker_.num_ids()}};
  }

 private:
  InstanceMasks Segment(const DenseMotionTest::Result& residuals) {
    const cv::Size small = test_.size();
    const cv::Mat& flow = residuals.flow;
    const perception::MovingRegions regions =
        perception::SegmentMovingRegions(residuals.ratio, residuals.depth_prev, regions_);

    // Each region's pixels moved along their flow into this frame (16-bit labels for the morphology).
    const int n = static_cast<int>(regions.regions.size());
    cv::Mat warped = cv::Mat::zeros(small, CV_16U);
    std::vector<cv::Vec2d> flow_sum(n + 1, cv::Vec2d(0, 0));
    std::vector<int> count(n + 1, 0);
    for (int v = 0; v < small.height; ++v) {
      const int* label = regions.labels.ptr<int>(v);
      const cv::Vec2f* f = flow.ptr<cv::Vec2f>(v);
      for (int u = 0; u < small.width; ++u) {
        const int k = label[u];
        if (k <= 0 || k > n || k > 65535) continue;
        const int x = static_cast<int>(std::lround(u + f[u][0])), y = static_cast<int>(std::lround(v + f[u][1]));
        if (x < 0 || y < 0 || x >= small.width || y >= small.height) continue;
        warped.at<uint16_t>(y, x) = static_cast<uint16_t>(k);
        flow_sum[k] += cv::Vec2d(f[u][0], f[u][1]);
        ++count[k];
      }
    }
    // Close the holes the forward splatting leaves where objects come nearer.
    cv::dilate(warped, warped, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));

    // Boxes in full-resolution pixels, as detections for the identities.
    std::vector<cv::Rect> small_boxes(n + 1);
    for (int v = 0; v < small.height; ++v) {
      const uint16_t* w = warped.ptr<uint16_t>(v);
      for (int u = 0; u < small.width; ++u) {
        if (w[u] > 0) small_boxes[w[u]] |= cv::Rect(u, v, 1, 1);
      }
    }
    std::vector<io::Detection> detections;
    std::vector<int> detection_region;
    const double inv = 1.0 / options_.scale;
    for (int k = 1; k <= n; ++k) {
      if (count[k] == 0 || small_boxes[k].area() == 0) continue;
      const cv::Rect& b = small_boxes[k];
      detections.push_back({io::ObjectClass::kUnknown, 0.9f,
                            cv::Rect2d(b.x * inv, b.y * inv, b.width * inv, b.height * inv), -1});
      detection_region.push_back(k);
    }
    tracker_.Update(detections);
    const std::unordered_map<int, MatchedTrack> matched = MatchedByDetection(tracker_);

    // Region -> object id (confirmed tracks only) for the object stage; every region for the tracker mask.
    std::vector<int> object_id(n + 1, 0);
    InstanceMasks out;
    for (size_t i = 0; i < detections.size(); ++i) {
      const auto it = matched.find(static_cast<int>(i));
      if (it == matched.end() || !it->second.confirmed) continue;
      object_id[detection_region[i]] = static_cast<int>(it->second.id);
      out.classes[it->second.id] = io::ObjectClass::kUnknown;
    }
    const cv::Size full(info_.left.width, info_.left.height);
    cv::Mat objects_small(small, CV_32S);
    for (int v = 0; v < small.height; ++v) {
      const uint16_t* w = warped.ptr<uint16_t>(v);
      int* o = objects_small.ptr<int>(v);
      for (int u = 0; u < small.width; ++u) o[u] = object_id[w[u]];
    }
    if (!out.classes.empty()) cv::resize(objects_small, out.mask, full, 0, 0, cv::INTER_NEAREST);

    // The tracker's mask for the next frame: each region moved on by its mean flow, grown by the margin.
    cv::Mat next = cv::Mat::zeros(small, CV_8U);
    int moving_pixels = 0;
    for (int k = 1; k <= n; ++k) {
      if (count[k] == 0) continue;
      const cv::Vec2d shift = flow_sum[k] / count[k];
      const cv::Mat region = warped == k;
      moving_pixels += cv::countNonZero(region);
      const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, shift[0], 0, 1, shift[1]);
      cv::Mat moved;
      cv::warpAffine(region, moved, M, small, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
      next |= moved | region;  // the union also covers a region that stops
    }
    const int margin = std::max(1, static_cast<int>(std::lround(options_.margin_px * options_.scale)));
    cv::dilate(next, next, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * margin + 1, 2 * margin + 1)));
    if (cv::countNonZero(next) > 0) cv::resize(next, predicted_, full, 0, 0, cv::INTER_NEAREST);

    regions_sum_ += static_cast<double>(detections.size());
    moving_share_sum_ += static_cast<double>(moving_pixels) / static_cast<double>(small.area());
    return out;
  }

  ClassAgnosticOptions options_;
  io::SequenceInfo info_;
  DenseMotionTest test_;
  perception::MovingRegionOptions regions_;
  tracking::ByteTracker tracker_;
  cv::Mat predicted_;  // CV_8U tracker mask for the next frame
  int64_t frames_ = 0;
  double regions_sum_ = 0.0;
  double moving_share_sum_ = 0.0;
};

}  // namespace

nlohmann::json MaskSource::Stats() const { return {{"source", Name()}}; }

Status ClassAgnosticOptions::Validate() const {
  if (!(scale > 0.0 && scale <= 1.0)) return Status::Error(fmt::format("scale must be in (0, 1], got {}", scale));
  if (!(flow_sigma_px > 0.0) || !(disparity_sigma_px > 0.0) || !(rgbd_k_per_m > 0.0)) {
    return Status::Error("flow_sigma_px, disparity_sigma_px and rgbd_k_per_m must be > 0");
  }
  if (!(outlier_probability > 0.0 && outlier_probability < 1.0)) {
    return Status::Error(fmt::format("outlier_probability must be in (0, 1), got {}", outlier_probability));
  }
  if (!(flow_sigma_rel >= 0.0)) return Status::Error(fmt::format("flow_sigma_rel must be >= 0, got {}", flow_sigma_rel));
  if (!(min_ratio > 0.0)) return Status::Error(fmt::format("min_ratio must be > 0, got {}", min_ratio));
  if (min_area_px < 1 || margin_px < 0 || open_radius_px < 0) {
    return Status::Error("min_area_px must be >= 1, margin_px and open_radius_px >= 0");
  }
  if (!(max_fb_error_px > 0.0)) return Status::Error(fmt::format("max_fb_error_px must be > 0, got {}", max_fb_error_px));
  if (!(min_gradient >= 0.0)) return Status::Error(fmt::format("min_gradient must be >= 0, got {}", min_gradient));
  return Status::Ok();
}

Status StaticInstanceOptions::Validate() const {
  if (min_pixels < 1 || static_frames < 1 || moving_frames < 1) {
    return Status::Error("min_pixels, static_frames and moving_frames must be >= 1");
  }
  if (!(moving_fraction > 0.0 && moving_fraction < 1.0)) {
    return Status::Error(fmt::format("moving_fraction must be in (0, 1), got {}", moving_fraction));
  }
  return Status::Ok();
}

const std::vector<std::string>& MaskSourceNames() {
  static const std::vector<std::string> names = {"dataset", "detector", "ignore", "none"};
  return names;
}

std::unique_ptr<MaskSource> CreateMaskSource(const std::string& name, const perception::DetectorOptions& detector,
                                             const ClassAgnosticOptions& class_agnostic,
                                             const StaticInstanceOptions& static_instances,
                                             const io::SequenceInfo& info, odometry::OdometryMode mode) {
  if (name == "none") return nullptr;
  if (const Status s = class_agnostic.Validate(); !s.ok()) throw InputError("class_agnostic: " + s.message());
  if (const Status s = static_instances.Validate(); !s.ok()) throw InputError("static_instances: " + s.message());
  if (name == "ignore") return std::make_unique<ClassAgnosticMasks>(class_agnostic, info, mode);
  std::unique_ptr<MaskSource> source;
  std::shared_ptr<SharedFrameDepth> depth;  // the detector's box-mask depth
  if (name == "dataset") source = std::make_unique<DatasetMasks>();
  if (name == "detector") {
    auto masks = std::make_unique<DetectorMasks>(detector, info, mode);
    depth = masks->depth();
    source = std::move(masks);
  }
  if (!source) {
    throw InputError(fmt::format("unknown masks '{}' (available: {})", name, fmt::join(MaskSourceNames(), ", ")));
  }
  if (!static_instances.enabled) return source;
  // At the same resolution the static test reads the detector's depth: SGBM once a frame, not twice.
  if (depth && depth->source().scale() != class_agnostic.scale) depth.reset();
  return std::make_unique<StaticFilteredMasks>(std::move(source), static_instances, class_agnostic, info, mode,
                                               std::move(depth));
}

}  // namespace dynoflow::pipeline
