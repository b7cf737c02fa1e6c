#include "dynoflow/flow/point_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "dynoflow/flow/tracker_images_test.h"
#include "tests/support/test_data.h"

namespace dynoflow::flow {
namespace {

constexpr float kDeg = std::numbers::pi_v<float> / 180.0f;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

geometry::PinholeCamera Camera(int width, int height) {
  geometry::PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = 300.0;
  cam.cx = width / 2.0;
  cam.cy = height / 2.0;
  return cam;
}

std::pair<int, int> CellOf(const Eigen::Vector2f& p, int cell) {
  return {static_cast<int>(std::lround(p.x())) / cell, static_cast<int>(std::lround(p.y())) / cell};
}

// Positions of the tracks by id.
std::map<int64_t, Eigen::Vector2f> ById(const FrameTracks& tracks) {
  std::map<int64_t, Eigen::Vector2f> out;
  for (size_t i = 0; i < tracks.size(); ++i) out[tracks.ids[i]] = tracks.uv[i];
  return out;
}

struct Errors {
  double mean = 0, p90 = 0, max = 0;
  int count = 0;
};

// Errors of the tracks that existed in `before` against the true motion p -> A p + t.
Errors MotionErrors(const std::map<int64_t, Eigen::Vector2f>& before, const FrameTracks& after,
                    const Eigen::Matrix2f& A, const Eigen::Vector2f& t) {
  std::vector<double> errors;
  for (size_t i = 0; i < after.size(); ++i) {
    const auto it = before.find(after.ids[i]);
    if (it != before.end()) errors.push_back((after.uv[i] - (A * it->second + t)).norm());
  }
  Errors e;
  e.count = static_cast<int>(errors.size());
  if (errors.empty()) return e;
  std::sort(errors.begin(), errors.end());
  e.mean = std::accumulate(errors.begin(), errors.end(), 0.0) / e.count;
  e.p90 = errors[errors.size() * 9 / 10];
  e.max = errors.back();
  return e;
}

// Grey images of a random texture and of the same shifted by t, with a flat (untextured) box over `box`.
std::pair<cv::Mat, cv::Mat> ShiftedBehindAFlatBox(const cv::Size& size, int seed, const Eigen::Vector2f& t,
                                                  const cv::Rect& box) {
  const cv::Mat texture = test::RandomTexture(size.width, size.height, seed);
  cv::Mat moved = test::Shift(texture, t);
  moved(box).setTo(128);
  return {test::ToGrey8(texture), test::ToGrey8(moved)};
}

bool InBox(const Eigen::Vector2f& p, const cv::Rect& box, float margin = 0) {
  return p.x() >= box.x - margin && p.y() >= box.y - margin && p.x() < box.x + box.width + margin &&
         p.y() < box.y + box.height + margin;
}

TEST(PointTrackerOptionsTest, ValidateNamesTheBadField) {
  EXPECT_TRUE(PointTrackerOptions().Validate().ok());
  const auto message = [](auto mutate) {
    PointTrackerOptions o;
    mutate(o);
    return o.Validate().message();
  };
  EXPECT_NE(message([](auto& o) { o.cell_size = 0; }).find("cell_size"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.fast_threshold = 0; }).find("fast_threshold"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.border = -1; }).find("border"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.fb_threshold_px = 0; }).find("fb_threshold_px"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.klt_levels = 0; }).find("klt_levels"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.klt_window = 1; }).find("klt_window"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.klt_iterations = 0; }).find("klt_iterations"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.patch_radius = 0; }).find("patch_radius"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.refine_iterations = 0; }).find("refine_iterations"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.refine_max_residual = -1; }).find("refine_max_residual"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.epipolar_threshold_px = 0; }).find("epipolar_threshold_px"),
            std::string::npos);
}

TEST(PointTrackerTest, SeedsOnePointPerCellAndReseedsOnlyEmptyCells) {
  const cv::Mat texture = test::RandomTexture(300, 240, 1);
  const cv::Mat f0 = test::ToGrey8(texture);
  const Eigen::Vector2f t(45.0f, 0.0f);
  const cv::Mat f1 = test::ToGrey8(test::Shift(texture, t));
  PointTrackerOptions options;
  options.mode = TemporalMode::kFlowWarp;
  PointTracker tracker(options, Camera(300, 240));

  const FrameTracks first = tracker.Track(f0);
  ASSERT_EQ(first.size(), 80u);  // 10 x 8 cells of 30 px
  EXPECT_EQ(tracker.LastStats().new_points, 80);
  std::set<std::pair<int, int>> cells;
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first.ids[i], static_cast<int64_t>(i));
    EXPECT_EQ(first.ages[i], 1);
    EXPECT_FALSE(first.uv_right[i].has_value());
    EXPECT_TRUE(cells.insert(CellOf(first.uv[i], 30)).second);
  }

  const FrameTracks& second = tracker.Track(f1, cv::Mat(), test::ConstantFlow(f0.size(), t),
                                            test::ConstantFlow(f0.size(), -t));
  const TrackerStats& stats = tracker.LastStats();
  int expected_survivors = 0;
  for (const Eigen::Vector2f& p : first.uv) expected_survivors += p.x() + t.x() <= 300 - 1 - options.border;
  EXPECT_EQ(stats.tracked, expected_survivors);
  EXPECT_EQ(stats.lost, 80 - expected_survivors);
  EXPECT_EQ(stats.rejected_fb, 0);

  const std::map<int64_t, Eigen::Vector2f> before = ById(first);
  std::set<std::pair<int, int>> survivor_cells;
  for (size_t i = 0; i < second.size(); ++i) {
    if (second.ids[i] < 80) {
      EXPECT_EQ(second.ages[i], 2);
      EXPECT_LT((second.uv[i] - (before.at(second.ids[i]) + t)).norm(), 1e-4f);
      survivor_cells.insert(CellOf(second.uv[i], 30));
    }
  }
  std::set<std::pair<int, int>> new_cells;
  int64_t next_id = 80;
  for (size_t i = 0; i < second.size(); ++i) {
    if (second.ids[i] < 80) continue;
    EXPECT_EQ(second.ids[i], next_id++);
    EXPECT_EQ(second.ages[i], 1);
    EXPECT_FALSE(survivor_cells.count(CellOf(second.uv[i], 30))) << "new point in a cell with a live track";
    EXPECT_TRUE(new_cells.insert(CellOf(second.uv[i], 30)).second);
  }
  // Every cell without a survivor is textured, so it gets exactly one new point.
  EXPECT_EQ(stats.new_points, static_cast<int>(80 - survivor_cells.size()));
  EXPECT_EQ(survivor_cells.size() + new_cells.size(), 80u);
}

TEST(PointTrackerTest, KltTracksASubPixelTranslation) {
  const cv::Mat texture = test::RandomTexture(320, 240, 2);
  const Eigen::Vector2f t(2.3125f, -1.59375f);
  PointTrackerOptions options;
  options.mode = TemporalMode::kKlt;
  PointTracker tracker(options, Camera(320, 240));
  const auto before = ById(tracker.Track(test::ToGrey8(texture)));
  const FrameTracks& after = tracker.Track(test::ToGrey8(test::Shift(texture, t)));
  const Errors e = MotionErrors(before, after, Eigen::Matrix2f::Identity(), t);
  EXPECT_GE(e.count, static_cast<int>(0.9 * before.size()));
  EXPECT_LT(e.mean, 0.03);
  EXPECT_LT(e.max, 0.1);
}

TEST(PointTrackerTest, FlowWarpIsExactWithBilinearLookupAndNearestIsNot) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 3);
  const Eigen::Vector2f t(2.3125f, -1.59375f);
  // Frame 2: frame 1 rotated by 2 deg about the image centre (an affine flow, which bilinear lookups
  // reproduce exactly at the sub-pixel positions reached in frame 1).
  const Eigen::Matrix2f R = Eigen::Rotation2Df(2 * kDeg).toRotationMatrix();
  const Eigen::Vector2f c(160.0f, 120.0f);
  const Eigen::Vector2f b = c - R * c;
  const cv::Mat f0 = test::ToGrey8(texture);
  const cv::Mat f1 = test::ToGrey8(test::Shift(texture, t));
  const cv::Mat f2 = test::ToGrey8(test::Warp(texture, R, R * t + b));
  const cv::Mat fw1 = test::ConstantFlow(size, t), bw1 = test::ConstantFlow(size, -t);
  const cv::Mat fw2 = test::AffineFlow(size, R, b);
  const cv::Mat bw2 = test::AffineFlow(size, R.transpose(), -R.transpose() * b);

  Errors errors[2];
  for (const FlowLookup lookup : {FlowLookup::kBilinear, FlowLookup::kNearest}) {
    PointTrackerOptions options;
    options.mode = TemporalMode::kFlowWarp;
    options.lookup = lookup;
    PointTracker tracker(options, Camera(size.width, size.height));
    tracker.Track(f0);
    const auto before = ById(tracker.Track(f1, cv::Mat(), fw1, bw1));
    const FrameTracks& after = tracker.Track(f2, cv::Mat(), fw2, bw2);
    EXPECT_EQ(tracker.LastStats().rejected_fb, 0);
    errors[lookup == FlowLookup::kNearest] = MotionErrors(before, after, R, b);
  }
  EXPECT_GT(errors[0].count, 60);
  EXPECT_EQ(errors[0].count, errors[1].count);
  EXPECT_LT(errors[0].max, 1e-3);
  // Nearest lookups at sub-pixel points pick the flow of a neighbouring pixel: (R - I) * (<= 0.7 px).
  EXPECT_GT(errors[1].mean, 0.005);
  EXPECT_GT(errors[1].mean, 10 * errors[0].mean);
}

TEST(PointTrackerTest, RefinementCorrectsASlightlyWrongFlow) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 4);
  const Eigen::Vector2f t(2.3125f, -1.59375f);
  const Eigen::Matrix2f R = Eigen::Rotation2Df(3 * kDeg).toRotationMatrix();
  const Eigen::Vector2f c(160.0f, 120.0f);
  const Eigen::Vector2f b = c - R * c;
  const cv::Mat frames[3] = {test::ToGrey8(texture), test::ToGrey8(test::Shift(texture, t)),
                             test::ToGrey8(test::Warp(texture, R, R * t + b))};
  // The flows are off by 0.71 px; the backward flows are exact.
  const Eigen::Vector2f flow_error(0.5f, -0.5f);
  const cv::Mat fw[2] = {test::ConstantFlow(size, t + flow_error),
                         test::AffineFlow(size, R, b + flow_error)};
  const cv::Mat bw[2] = {test::ConstantFlow(size, -t), test::AffineFlow(size, R.transpose(), -R.transpose() * b)};
  const Eigen::Matrix2f A[2] = {Eigen::Matrix2f::Identity(), R};
  const Eigen::Vector2f offset[2] = {t, b};

  for (const TemporalMode mode : {TemporalMode::kFlowWarpRefine, TemporalMode::kFlowWarp}) {
    PointTrackerOptions options;
    options.mode = mode;
    options.lookup = mode == TemporalMode::kFlowWarp ? FlowLookup::kNearest : FlowLookup::kBilinear;
    PointTracker tracker(options, Camera(size.width, size.height));
    auto before = ById(tracker.Track(frames[0]));
    for (int k = 0; k < 2; ++k) {
      const FrameTracks& after = tracker.Track(frames[k + 1], cv::Mat(), fw[k], bw[k]);
      // The errors of frame 2 are against the positions tracked in frame 1.
      const Errors e = MotionErrors(before, after, A[k], offset[k]);
      EXPECT_GE(e.count, static_cast<int>(0.85 * before.size())) << "frame " << k + 1;
      if (mode == TemporalMode::kFlowWarpRefine) {
        // A 7 x 7 patch is accurate to a few hundredths of a pixel, with a tail on weak texture.
        EXPECT_LT(e.mean, 0.1) << "frame " << k + 1;
        EXPECT_LT(e.p90, 0.1) << "frame " << k + 1;
        EXPECT_LT(e.max, 0.3) << "frame " << k + 1;
      } else {
        EXPECT_GT(e.mean, 0.6) << "frame " << k + 1;
      }
      before = ById(after);
    }
  }
}

// FollowFlow alone (the object stage follows instance pixels with it): a slightly wrong flow is refined,
// a backward flow that leads 6 px away (beyond the reach of the backward patch) is rejected, and a point pushed to the border is lost.
TEST(FollowFlowTest, RefinesRejectsInconsistentAndLosesAtTheBorder) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 7);
  const Eigen::Vector2f t(1.8125f, 0.65625f);
  const cv::Mat prev = test::ToGrey8(texture), cur = test::ToGrey8(test::Shift(texture, t));
  const cv::Mat fw = test::ConstantFlow(size, t + Eigen::Vector2f(0.6f, -0.4f));
  const cv::Mat bw = test::ConstantFlow(size, -t);
  PointTrackerOptions options;
  const Eigen::Vector2f p(150.0f, 110.0f);

  const FollowResult tracked = FollowFlow(prev, cur, p, fw, bw, options);
  EXPECT_EQ(tracked.outcome, FollowOutcome::kTracked);
  EXPECT_LT((tracked.uv - (p + t)).norm(), 0.1f);

  const FollowResult inconsistent = FollowFlow(prev, cur, p, fw, test::ConstantFlow(size, -t + Eigen::Vector2f(6.0f, 0.0f)), options);
  EXPECT_EQ(inconsistent.outcome, FollowOutcome::kRejectedFb);

  const FollowResult lost = FollowFlow(prev, cur, Eigen::Vector2f(static_cast<float>(size.width - options.border - 2), 110.0f), fw, bw, options);
  EXPECT_EQ(lost.outcome, FollowOutcome::kLost);
}

// A shift of 27 px, guessed to within 4 px: KLT from the guesses tracks the points (two far apart, so that
// the part of the images used is not just around one of them), drops the one whose patch a flat box covers
// now, and loses the one whose guess is at the border.
TEST(FollowFromGuessesTest, TracksFromTheGuessesRejectsOccludedAndLosesAtTheBorder) {
  const cv::Size size(320, 240);
  const Eigen::Vector2f t(27.3125f, 1.5625f);
  const auto [prev, cur] = ShiftedBehindAFlatBox(size, 8, t, cv::Rect(200, 150, 60, 50));
  PointTrackerOptions options;
  const std::vector<Eigen::Vector2f> points = {{40.0f, 40.0f}, {150.0f, 110.0f}, {202.0f, 172.0f}, {120.0f, 60.0f}};
  const Eigen::Vector2f guess_error(3.0f, -2.0f);
  std::vector<Eigen::Vector2f> guesses;
  for (const Eigen::Vector2f& p : points) guesses.push_back(p + t + guess_error);
  guesses[3] = Eigen::Vector2f(static_cast<float>(size.width - options.border) + 1.0f, 60.0f);
  const std::vector<FollowResult> r = FollowFromGuesses(prev, cur, points, guesses, options);
  ASSERT_EQ(r.size(), points.size());
  for (int i : {0, 1}) {
    EXPECT_EQ(r[i].outcome, FollowOutcome::kTracked) << i;
    EXPECT_LT((r[i].uv - (points[i] + t)).norm(), 0.1f) << i;
  }
  EXPECT_NE(r[2].outcome, FollowOutcome::kTracked);
  EXPECT_EQ(r[3].outcome, FollowOutcome::kLost);
  EXPECT_TRUE(FollowFromGuesses(prev, cur, {}, {}, options).empty());
}

TEST(PointTrackerTest, ForwardBackwardCheckRejectsCorruptedFlow) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 5);
  // Whole pixels, so that flow lookups at the tracked points read single pixels of the corrupted boxes.
  const Eigen::Vector2f t(2.0f, 1.0f);
  const cv::Mat f0 = test::ToGrey8(texture), f1 = test::ToGrey8(test::Shift(texture, t));
  const cv::Rect fw_box(40, 60, 90, 90), bw_box(190, 60, 90, 90);
  cv::Mat fw = test::ConstantFlow(size, t), bw = test::ConstantFlow(size, -t);
  fw(fw_box).setTo(cv::Scalar(t.x() + 6.0f, t.y() - 5.0f));
  bw(bw_box).setTo(cv::Scalar(-t.x() + 5.0f, -t.y() + 4.0f));

  for (const TemporalMode mode : {TemporalMode::kFlowWarp, TemporalMode::kFlowWarpRefine}) {
    PointTrackerOptions options;
    options.mode = mode;
    PointTracker tracker(options, Camera(size.width, size.height));
    const auto before = ById(tracker.Track(f0));
    int in_fw_box = 0, in_bw_box = 0;
    for (const auto& [id, p] : before) {
      in_fw_box += InBox(p, fw_box);
      in_bw_box += InBox(p + t, bw_box);
    }
    ASSERT_GT(in_fw_box, 5);
    ASSERT_GT(in_bw_box, 5);
    const FrameTracks& after = tracker.Track(f1, cv::Mat(), fw, bw);
    const TrackerStats& stats = tracker.LastStats();
    for (size_t i = 0; i < after.size(); ++i) {
      if (!before.count(after.ids[i])) continue;
      const Eigen::Vector2f p = before.at(after.ids[i]);
      EXPECT_FALSE(InBox(p, fw_box)) << "survived a corrupted forward flow at " << p.transpose();
      EXPECT_FALSE(InBox(p + t, bw_box)) << "survived a corrupted backward flow at " << p.transpose();
      EXPECT_LT((after.uv[i] - (p + t)).norm(), 0.1f);
    }
    EXPECT_EQ(stats.tracked + stats.lost + stats.rejected_fb + stats.rejected_refine, static_cast<int>(before.size()));
    if (mode == TemporalMode::kFlowWarp) {
      // Round trip off by the corruption (7.8 px resp. 6.4 px): every point of both boxes fails.
      EXPECT_EQ(stats.rejected_fb, in_fw_box + in_bw_box);
      EXPECT_EQ(stats.rejected_refine, 0);
    } else {
      // A forward guess 7.8 px off is beyond the refinement's reach (patch_radius px); a backward guess
      // 6.4 px off cannot be refined back either.
      EXPECT_GE(stats.rejected_refine, in_fw_box / 2);
      EXPECT_GE(stats.rejected_fb, in_bw_box);
      EXPECT_EQ(stats.rejected_refine + stats.rejected_fb, in_fw_box + in_bw_box);
    }
  }
}

// Counts, for tracks moved by `t` in front of an occluding `box` (grown by `margin` px on the outside, shrunk
// on the inside), the points before and after that were inside it and outside it (in the 12 px image
// interior), and checks the outside ones landed within 0.1 px of their true position.
struct OcclusionCounts {
  int inside = 0, outside = 0, survived_inside = 0, tracked_outside = 0;
};
OcclusionCounts CountOcclusion(const std::map<int64_t, Eigen::Vector2f>& before, const FrameTracks& after,
                               const Eigen::Vector2f& t, const cv::Rect& box, float margin, const cv::Size& size) {
  const cv::Rect interior(12, 12, size.width - 24, size.height - 24);
  const auto is_inside = [&](const Eigen::Vector2f& p) { return InBox(p + t, box, -margin); };
  const auto is_outside = [&](const Eigen::Vector2f& p) { return !InBox(p + t, box, margin) && InBox(p + t, interior); };
  OcclusionCounts c;
  for (const auto& [id, p] : before) {
    c.inside += is_inside(p);
    c.outside += is_outside(p);
  }
  for (size_t i = 0; i < after.size(); ++i) {
    if (!before.count(after.ids[i])) continue;
    const Eigen::Vector2f p = before.at(after.ids[i]);
    if (is_inside(p)) ++c.survived_inside;
    if (is_outside(p)) {
      ++c.tracked_outside;
      EXPECT_LT((after.uv[i] - (p + t)).norm(), 0.1f);
    }
  }
  return c;
}

// Without the backward flow, the forward-backward check aligns each refined patch back into the previous
// frame: exact tracks pass at full accuracy, and points that land on an occluder with another texture end.
TEST(PointTrackerTest, PatchBackwardCheckNeedsNoBackwardFlow) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 7);
  const Eigen::Vector2f t(2.0f, -1.0f);  // whole pixels: the shifted image is exact
  cv::Mat moved = test::Shift(texture, t);
  const cv::Rect box(120, 80, 100, 80);
  test::RandomTexture(size.width, size.height, 8)(box).copyTo(moved(box));
  PointTrackerOptions options;
  options.backward_flow = false;
  ASSERT_TRUE(options.Validate().ok());
  PointTracker tracker(options, Camera(size.width, size.height));
  const auto before = ById(tracker.Track(test::ToGrey8(texture)));
  const FrameTracks& after = tracker.Track(test::ToGrey8(moved), cv::Mat(), test::ConstantFlow(size, t), cv::Mat());
  const OcclusionCounts c = CountOcclusion(before, after, t, box, 6.0f, size);
  ASSERT_GT(c.inside, 5);
  EXPECT_EQ(c.survived_inside, 0);
  EXPECT_EQ(c.tracked_outside, c.outside);

  PointTrackerOptions bad = options;
  bad.mode = TemporalMode::kFlowWarp;
  EXPECT_FALSE(bad.Validate().ok());
  bad = options;
  bad.fb_consistent_keypoints = true;
  EXPECT_FALSE(bad.Validate().ok());
}

TEST(PointTrackerTest, KltForwardBackwardRejectsOccludedPoints) {
  // A flat box (an untextured occluder) covers part of frame 1: KLT cannot track back out of it, so the
  // points under it end; everywhere else they are tracked.
  const cv::Size size(320, 240);
  const Eigen::Vector2f t(1.1875f, 0.6875f);
  const cv::Rect box(100, 70, 120, 100);
  const auto [prev, cur] = ShiftedBehindAFlatBox(size, 6, t, box);
  PointTrackerOptions options;
  options.mode = TemporalMode::kKlt;
  PointTracker tracker(options, Camera(size.width, size.height));
  const auto before = ById(tracker.Track(prev));
  const FrameTracks& after = tracker.Track(cur);
  const OcclusionCounts c = CountOcclusion(before, after, t, box, 12.0f, size);
  ASSERT_GT(c.inside, 5);
  EXPECT_EQ(c.survived_inside, 0);
  EXPECT_EQ(c.tracked_outside, c.outside);
  EXPECT_GE(tracker.LastStats().rejected_fb + tracker.LastStats().lost, c.inside);
}

TEST(PointTrackerTest, StereoMatchesAKnownDisparityAndRejectsRowShiftedPoints) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 7);
  const float disparity = 12.40625f;
  cv::Mat right_f = test::Shift(texture, Eigen::Vector2f(-disparity, 0.0f));
  // A box of the right image is 3 px lower than the rectified geometry says: epipolar outliers.
  const cv::Rect box(150, 80, 100, 90);
  test::Shift(texture, Eigen::Vector2f(-disparity, 3.0f))(box).copyTo(right_f(box));
  const cv::Mat left = test::ToGrey8(texture), right = test::ToGrey8(right_f);

  geometry::StereoRig rig;
  rig.left = rig.right = Camera(size.width, size.height);
  rig.T_l_r = geometry::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5, 0, 0));
  ASSERT_TRUE(rig.IsRectified());
  PointTrackerOptions options;
  options.mode = TemporalMode::kKlt;
  options.stereo = true;
  PointTracker tracker(options, rig.left, rig);

  for (int call = 0; call < 2; ++call) {  // the second call starts KLT from the previous disparities
    const FrameTracks& tracks = tracker.Track(left, right);
    const TrackerStats& stats = tracker.LastStats();
    int inside = 0, outside = 0, matched = 0;
    for (size_t i = 0; i < tracks.size(); ++i) {
      const Eigen::Vector2f expected = tracks.uv[i] - Eigen::Vector2f(disparity, 0.0f);
      matched += tracks.uv_right[i].has_value();
      if (InBox(expected, box, -12.0f)) {
        ++inside;
        EXPECT_FALSE(tracks.uv_right[i].has_value()) << "row-shifted match kept at " << tracks.uv[i].transpose();
      } else if (!InBox(expected, box, 12.0f) && InBox(expected, cv::Rect(12, 12, 296, 216))) {
        ++outside;
        ASSERT_TRUE(tracks.uv_right[i].has_value()) << "no match at " << tracks.uv[i].transpose();
        EXPECT_LT((*tracks.uv_right[i] - expected).norm(), 0.05f);
      }
      if (tracks.uv_right[i]) {
        EXPECT_LE(std::abs(tracks.uv_right[i]->y() - tracks.uv[i].y()), 1.0f);
      }
    }
    EXPECT_GT(inside, 5);
    EXPECT_GT(outside, 40);
    EXPECT_GE(stats.rejected_epipolar, inside);
    EXPECT_EQ(stats.stereo_matched, matched);
  }
}

TEST(PointTrackerTest, StereoStartsNewPointsFromTheirNeighboursDisparity) {
  // The disparity grows by 4 px a frame, within the reach of a one-level KLT (no pyramid) for tracks that
  // start from their last disparity. In frame 3 the right half of the image gets texture and new points:
  // 16 px is out of reach from zero, so those next to matched tracks must start from their disparity.
  const cv::Size size(300, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 13, 3.0);
  cv::Mat half = texture.clone();
  half(cv::Rect(150, 0, 150, 240)).setTo(128);
  geometry::StereoRig rig;
  rig.left = rig.right = Camera(size.width, size.height);
  rig.T_l_r = geometry::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5, 0, 0));
  PointTrackerOptions options;
  options.mode = TemporalMode::kKlt;
  options.stereo = true;
  options.klt_levels = 1;
  PointTracker tracker(options, rig.left, rig);
  for (int k = 0; k < 4; ++k) {
    const cv::Mat& left = k < 3 ? half : texture;
    const float disparity = 4.0f * (k + 1);
    const FrameTracks& tracks =
        tracker.Track(test::ToGrey8(left), test::ToGrey8(test::Shift(left, Eigen::Vector2f(-disparity, 0.0f))));
    if (k < 3) {
      ASSERT_GT(tracker.LastStats().stereo_matched, 20) << "frame " << k;
      continue;
    }
    int checked = 0;
    for (size_t i = 0; i < tracks.size(); ++i) {
      if (tracks.ages[i] != 1) continue;
      bool has_matched_neighbour = false;
      for (size_t j = 0; j < tracks.size(); ++j) {
        const auto [ci, ri] = CellOf(tracks.uv[i], 30);
        const auto [cj, rj] = CellOf(tracks.uv[j], 30);
        has_matched_neighbour |=
            tracks.ages[j] > 1 && tracks.uv_right[j] && std::abs(ci - cj) <= 1 && std::abs(ri - rj) <= 1;
      }
      if (!has_matched_neighbour) continue;
      ++checked;
      ASSERT_TRUE(tracks.uv_right[i].has_value()) << "new point at " << tracks.uv[i].transpose();
      EXPECT_LT((*tracks.uv_right[i] - (tracks.uv[i] - Eigen::Vector2f(disparity, 0.0f))).norm(), 0.1f);
    }
    EXPECT_GE(checked, 4);
  }
}

TEST(PointTrackerTest, StereoRejectsNegativeDisparity) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 8);
  geometry::StereoRig rig;
  rig.left = rig.right = Camera(size.width, size.height);
  rig.T_l_r = geometry::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5, 0, 0));
  PointTrackerOptions options;
  options.mode = TemporalMode::kKlt;
  options.stereo = true;
  PointTracker tracker(options, rig.left, rig);
  // The right image shifted the wrong way: content appears further right than in the left image.
  const FrameTracks& tracks =
      tracker.Track(test::ToGrey8(texture), test::ToGrey8(test::Shift(texture, Eigen::Vector2f(5.0f, 0.0f))));
  EXPECT_EQ(tracker.LastStats().stereo_matched, 0);
  EXPECT_GE(tracker.LastStats().rejected_epipolar, static_cast<int>(0.8 * tracks.size()));
}

TEST(PointTrackerTest, StereoGeneralRigChecksTheEssentialMatrix) {
  // A textured plane at 4 m seen by a rotated and translated right camera: the right image is the left one
  // mapped by the plane's homography.
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 9);
  geometry::StereoRig rig;
  rig.left = rig.right = Camera(size.width, size.height);
  // The right image moves by 5 to 10 px, within reach of KLT started at the left position.
  const Eigen::Matrix3d R_l_r = Eigen::AngleAxisd(-1.0 * std::numbers::pi / 180, Eigen::Vector3d::UnitY()).matrix();
  rig.T_l_r = geometry::SE3d(R_l_r, Eigen::Vector3d(0.2, 0.02, 0.01));
  ASSERT_FALSE(rig.IsRectified());
  const geometry::SE3d T_r_l = rig.T_l_r.inverse();
  const double depth = 4.0;
  const Eigen::Matrix3d K = rig.left.K();
  const Eigen::Matrix3d H = K * (T_r_l.rotationMatrix() + T_r_l.translation() * Eigen::RowVector3d(0, 0, 1) / depth) *
                            K.inverse();
  cv::Matx33d H_cv;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) H_cv(r, c) = H(r, c);
  }
  cv::Mat right_f, lowered_f;
  cv::warpPerspective(texture, right_f, H_cv, size, cv::INTER_CUBIC, cv::BORDER_REFLECT);
  // A box of the right image 3 px lower than the geometry allows (the epipolar lines are near horizontal).
  const Eigen::Vector3d centre = H * Eigen::Vector3d(160, 120, 1);
  ASSERT_LT((centre.head<2>() / centre.z() - Eigen::Vector2d(160, 120)).norm(), 12.0);
  const cv::Rect box(130, 70, 110, 100);
  lowered_f = right_f.clone();
  test::Shift(right_f, Eigen::Vector2f(0.0f, 3.0f))(box).copyTo(lowered_f(box));

  PointTrackerOptions options;
  options.mode = TemporalMode::kKlt;
  options.stereo = true;
  PointTracker tracker(options, rig.left, rig);
  const FrameTracks& tracks = tracker.Track(test::ToGrey8(texture), test::ToGrey8(lowered_f));
  int inside = 0, outside = 0;
  for (size_t i = 0; i < tracks.size(); ++i) {
    const Eigen::Vector3d h = H * Eigen::Vector3d(tracks.uv[i].x(), tracks.uv[i].y(), 1.0);
    const Eigen::Vector2f expected = (h.head<2>() / h.z()).cast<float>();
    if (InBox(expected, box, -12.0f)) {
      ++inside;
      EXPECT_FALSE(tracks.uv_right[i].has_value()) << "off-epipolar match kept at " << tracks.uv[i].transpose();
    } else if (!InBox(expected, box, 12.0f) && InBox(expected, cv::Rect(12, 12, 296, 216))) {
      ++outside;
      ASSERT_TRUE(tracks.uv_right[i].has_value()) << "no match at " << tracks.uv[i].transpose();
      EXPECT_LT((*tracks.uv_right[i] - expected).norm(), 0.1f);
    }
  }
  EXPECT_GT(inside, 5);
  EXPECT_GT(outside, 30);
  EXPECT_GE(tracker.LastStats().rejected_epipolar, inside);
}

TEST(PointTrackerTest, MeanTrackLengthOnAHandCheckedSequence) {
  // 90 x 60 px: 3 x 2 cells, one track each. The image never changes; flows decide what survives.
  const cv::Mat image = test::ToGrey8(test::RandomTexture(90, 60, 10));
  const cv::Mat zero = test::ConstantFlow(image.size(), Eigen::Vector2f::Zero());
  cv::Mat left_column_lost = zero.clone();
  left_column_lost(cv::Rect(0, 0, 30, 60)).setTo(cv::Scalar(kNaN, kNaN));
  const cv::Mat all_lost = test::ConstantFlow(image.size(), Eigen::Vector2f(kNaN, kNaN));
  PointTrackerOptions options;
  options.mode = TemporalMode::kFlowWarp;
  PointTracker tracker(options, Camera(90, 60));
  EXPECT_EQ(tracker.MeanTrackLength(), 0.0);

  ASSERT_EQ(tracker.Track(image).size(), 6u);
  EXPECT_DOUBLE_EQ(tracker.MeanTrackLength(), 1.0);  // 6 tracks seen once

  tracker.Track(image, cv::Mat(), left_column_lost, zero);
  EXPECT_EQ(tracker.LastStats().lost, 2);
  EXPECT_EQ(tracker.LastStats().tracked, 4);
  EXPECT_EQ(tracker.LastStats().new_points, 2);
  EXPECT_DOUBLE_EQ(tracker.MeanTrackLength(), 12.0 / 8.0);  // ended 1 + 1, alive 2 + 2 + 2 + 2 + 1 + 1

  tracker.Track(image, cv::Mat(), zero, zero);
  EXPECT_EQ(tracker.LastStats().tracked, 6);
  EXPECT_EQ(tracker.LastStats().new_points, 0);
  EXPECT_DOUBLE_EQ(tracker.MeanTrackLength(), 18.0 / 8.0);  // ended 1 + 1, alive 3 * 4 + 2 * 2

  const FrameTracks& last = tracker.Track(image, cv::Mat(), all_lost, zero);
  EXPECT_EQ(tracker.LastStats().lost, 6);
  EXPECT_EQ(tracker.LastStats().new_points, 6);
  EXPECT_EQ(last.ids.front(), 8);
  EXPECT_DOUBLE_EQ(tracker.MeanTrackLength(), 24.0 / 14.0);  // ended 1 + 1 + 3 * 4 + 2 * 2, alive 6 * 1
}

TEST(PointTrackerTest, ForwardBackwardConsistentSeedingSkipsInconsistentCells) {
  // Frame 0 is flat (no corners, no tracks), so frame 1 seeds every cell; its round trip 1 -> 0 -> 1 is
  // 4 px off in the left half, where the backward flow is wrong.
  const cv::Mat texture = test::RandomTexture(300, 240, 11);
  const Eigen::Vector2f t(1.0f, 1.0f);
  const cv::Mat flat(240, 300, CV_8U, cv::Scalar(128));
  const cv::Mat fw = test::ConstantFlow(flat.size(), t);
  cv::Mat bw = test::ConstantFlow(flat.size(), -t);
  bw(cv::Rect(0, 0, 150, 240)).setTo(cv::Scalar(-t.x() + 4.0f, -t.y()));
  for (const bool consistent : {false, true}) {
    PointTrackerOptions options;
    options.mode = TemporalMode::kFlowWarp;
    options.fb_consistent_keypoints = consistent;
    PointTracker tracker(options, Camera(300, 240));
    ASSERT_EQ(tracker.Track(flat).size(), 0u);
    const FrameTracks& tracks = tracker.Track(test::ToGrey8(texture), cv::Mat(), fw, bw);
    int left_half = 0;
    for (const Eigen::Vector2f& p : tracks.uv) left_half += p.x() < 150;
    EXPECT_EQ(left_half, consistent ? 0 : 40);
    EXPECT_EQ(tracker.LastStats().new_points, consistent ? 40 : 80);
  }
}

TEST(PointTrackerTest, DeterministicAcrossRuns) {
  const cv::Size size(320, 240);
  const cv::Mat texture = test::RandomTexture(size.width, size.height, 12);
  std::vector<cv::Mat> frames, right;
  const Eigen::Vector2f step(1.6875f, -0.59375f);
  for (int k = 0; k < 4; ++k) {
    frames.push_back(test::ToGrey8(test::Shift(texture, k * step)));
    right.push_back(test::ToGrey8(test::Shift(texture, k * step - Eigen::Vector2f(8.3125f, 0.0f))));
  }
  geometry::StereoRig rig;
  rig.left = rig.right = Camera(size.width, size.height);
  rig.T_l_r = geometry::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5, 0, 0));
  for (const TemporalMode mode : {TemporalMode::kKlt, TemporalMode::kFlowWarpRefine}) {
    PointTrackerOptions options;
    options.mode = mode;
    options.stereo = true;
    std::vector<FrameTracks> runs[2];
    for (auto& run : runs) {
      PointTracker tracker(options, rig.left, rig);
      for (int k = 0; k < 4; ++k) {
        const cv::Mat fw = k ? test::ConstantFlow(size, step + Eigen::Vector2f(0.3f, 0.2f)) : cv::Mat();
        const cv::Mat bw = k ? test::ConstantFlow(size, -step) : cv::Mat();
        run.push_back(tracker.Track(frames[k], right[k], fw, bw));
      }
    }
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(runs[0][k].ids, runs[1][k].ids);
      EXPECT_EQ(runs[0][k].ages, runs[1][k].ages);
      EXPECT_EQ(runs[0][k].uv, runs[1][k].uv);
      EXPECT_EQ(runs[0][k].uv_right, runs[1][k].uv_right);
    }
    EXPECT_GT(runs[0][3].size(), 50u);
  }
}

// KITTI odometry calibration: P0 and P1 of calib.txt give a rectified rig.
geometry::StereoRig ReadKittiRig(const std::filesystem::path& calib, const cv::Size& size) {
  std::ifstream in(calib);
  std::map<std::string, std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    double v;
    while (ss >> v) rows[key].push_back(v);
  }
  EXPECT_EQ(rows["P0:"].size(), 12u);
  EXPECT_EQ(rows["P1:"].size(), 12u);
  geometry::StereoRig rig;
  for (geometry::PinholeCamera* cam : {&rig.left, &rig.right}) {
    const std::vector<double>& P = rows[cam == &rig.left ? "P0:" : "P1:"];
    cam->width = size.width;
    cam->height = size.height;
    cam->fx = P[0];
    cam->fy = P[5];
    cam->cx = P[2];
    cam->cy = P[6];
  }
  // P1 = K [I | -b e_x]: the right camera sits b metres along the left camera's x axis.
  const double baseline = -rows["P1:"][3] / rows["P1:"][0];
  rig.T_l_r = geometry::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(baseline, 0, 0));
  return rig;
}

TEST(PointTrackerKittiTest, KltKeepsHealthyTracksAndStereoMatchesMostOfThem) {
  const auto clip = DYNOFLOW_REQUIRE_SHARED_DATA("kitti_odometry/01_0000-0050");
  const auto image = [&](const char* cam, int k) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", k);
    return cv::imread((clip / cam / name).string(), cv::IMREAD_GRAYSCALE);
  };
  const cv::Mat first = image("image_0", 0);
  ASSERT_FALSE(first.empty());
  const geometry::StereoRig rig = ReadKittiRig(clip / "calib.txt", first.size());
  ASSERT_TRUE(rig.IsRectified());
  PointTrackerOptions options;
  options.mode = TemporalMode::kKlt;
  options.stereo = true;
  PointTracker tracker(options, rig.left, rig);
  int min_tracks = std::numeric_limits<int>::max(), min_tracked = std::numeric_limits<int>::max();
  double min_stereo_fraction = 1.0;
  for (int k = 0; k < 10; ++k) {
    const cv::Mat left = image("image_0", k), right = image("image_1", k);
    ASSERT_FALSE(left.empty() || right.empty()) << "frame " << k;
    const FrameTracks& tracks = tracker.Track(left, right);
    const TrackerStats& stats = tracker.LastStats();
    min_tracks = std::min(min_tracks, static_cast<int>(tracks.size()));
    if (k > 0) min_tracked = std::min(min_tracked, stats.tracked);
    min_stereo_fraction = std::min(min_stereo_fraction, stats.stereo_matched / static_cast<double>(tracks.size()));
  }
  // Measured (OpenCV 4.6): every frame holds >= 503 tracks, >= 111 of them tracked from the previous frame
  // (KITTI 01 is a fast highway drive over grass and trees), >= 54.9 % matched in the right image (frame 0,
  // which has no previous disparities), and a mean track length of 1.31 after 10 frames.
  EXPECT_GE(min_tracks, 450);
  EXPECT_GE(min_tracked, 90);
  EXPECT_GE(min_stereo_fraction, 0.5);
  EXPECT_GT(tracker.MeanTrackLength(), 1.2);
}

}  // namespace
}  // namespace dynoflow::flow
