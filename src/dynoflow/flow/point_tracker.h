#pragma once
// Sparse point tracking for the front end (seed 001, Basalt-style): FAST keypoints on a grid, tracked
// frame to frame by pyramidal KLT, by dense-flow warping, or by dense-flow warping refined with patch
// alignment; forward-backward and stereo epipolar outlier rejection; ids, ages and mean track length.
//
// Pixel convention: (0, 0) is the centre of the top-left pixel. Flow fields are CV_32FC2 (u, v) px with
// p_next = p + flow(p); NaN = invalid.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "dynoflow/common/status.h"
#include "dynoflow/geometry/camera.h"

namespace dynoflow::flow {

enum class TemporalMode {
  kKlt,             // pyramidal Lucas-Kanade on the images (no dense flow needed)
  kFlowWarp,        // p_next = p + flow(p), flow looked up at sub-pixel p
  kFlowWarpRefine,  // flow warp as the initial guess, refined by LSSD patch alignment (inverse compositional SE(2))
};
enum class FlowLookup { kBilinear, kNearest };

struct PointTrackerOptions {
  TemporalMode mode = TemporalMode::kFlowWarpRefine;
  FlowLookup lookup = FlowLookup::kBilinear;
  int cell_size = 30;            // px; one keypoint per cell (strongest FAST response), empty cells re-seeded
  int fast_threshold = 20;       // FAST intensity threshold; lowered automatically in cells without corners
  int border = 8;                // px kept free at the image border (new keypoints and tracks)
  // Only seed keypoints where forward and backward flow agree (seed 001 section 6.5): in each cell the
  // strongest corner whose round trip this frame -> previous -> this frame (flow_bw, then flow_fw) closes
  // within fb_threshold_px. Needs both flows; frames without them are seeded unchecked.
  bool fb_consistent_keypoints = false;
  double fb_threshold_px = 1.0;  // forward-backward round-trip error above which a track is dropped
  // How the forward-backward check runs in the flow modes: with the dense backward flow (seed 001; flow_bw
  // seeds the backward patch alignment), or, when false (flow_warp_refine only), by aligning each refined
  // patch back into the previous image starting from the track's previous position, as a forward-backward
  // KLT check does: then no backward flow is needed (half the dense-flow cost).
  bool backward_flow = true;
  int klt_levels = 3;            // pyramid levels for KLT (temporal and stereo)
  int klt_window = 21;           // KLT window size (px)
  int klt_iterations = 10;       // KLT iterations per pyramid level (OpenCV's default of 30 costs ~1.6x)
  int patch_radius = 3;          // patch refinement: half size (px) of the square patch around each point
  int refine_iterations = 10;    // Gauss-Newton iterations of the patch refinement
  // Patch refinement: RMS of the LSSD residual (intensities divided by their patch mean) above which the
  // refined point is rejected; 0.2 keeps dark, noisy but correct patches (KITTI trees) and drops mismatches.
  double refine_max_residual = 0.2;
  // Match every track into the right image by KLT, started from the track's disparity in the previous
  // frame, else from that of the nearest matched track in the 3 x 3 cells around it, else at the left
  // position; a rectified rig also needs a positive disparity.
  bool stereo = false;
  double epipolar_threshold_px = 1.0;  // rectified: |row difference|; general: distance to the epipolar line

  Status Validate() const;
};

// Tracks alive in the current frame. Parallel arrays; ids are unique over the tracker's lifetime.
struct FrameTracks {
  std::vector<int64_t> ids;
  std::vector<Eigen::Vector2f> uv;                       // left image
  std::vector<std::optional<Eigen::Vector2f>> uv_right;  // right image match (stereo), else nullopt
  std::vector<int> ages;                                 // frames this track has been seen, >= 1
  size_t size() const { return ids.size(); }
};

// Counters of the last Track() call, for logs and ablations.
struct TrackerStats {
  int tracked = 0;            // survived from the previous frame
  int rejected_fb = 0;        // dropped by the forward-backward check
  int rejected_refine = 0;    // dropped: the patch refinement diverged, left the image, ended with a large
                              // residual or had no usable (textured, inside) template
  int lost = 0;               // left the image (border), failed KLT or had no finite forward flow
  int new_points = 0;         // seeded this frame
  int stereo_matched = 0;     // tracks with a right-image match
  int rejected_epipolar = 0;  // right-image matches dropped by the epipolar (and disparity) check
};

// One point p of the previous image followed into the current one along the dense flow, as the tracker's
// flow modes do (options.mode kFlowWarp or kFlowWarpRefine, with its patch and forward-backward settings,
// options.border kept free): prev and cur are grey 8-bit, flow_fw previous -> current, flow_bw current ->
// previous (only read with options.backward_flow).
enum class FollowOutcome { kTracked, kLost, kRejectedFb, kRejectedRefine };
struct FollowResult {
  FollowOutcome outcome = FollowOutcome::kLost;
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();  // in the current image (kTracked and kRejectedFb)
};
FollowResult FollowFlow(const cv::Mat& prev, const cv::Mat& cur, const Eigen::Vector2f& p, const cv::Mat& flow_fw,
                        const cv::Mat& flow_bw, const PointTrackerOptions& options);

// Points of the previous image followed into the current one by pyramidal KLT (options.klt_window,
// klt_levels, klt_iterations) started at a guess of where each one is now, then back by KLT started at the
// point itself: a round trip that misses by more than options.fb_threshold_px is kRejectedFb, a point that
// KLT loses or that ends within options.border of the edge kLost. For points whose dense flow is wrong,
// guessed from another cue: the coarse levels of DIS give a small object that moves fast the flow of the
// background around it. Only the part of the images around the points and guesses is used.
std::vector<FollowResult> FollowFromGuesses(const cv::Mat& prev, const cv::Mat& cur,
                                            const std::vector<Eigen::Vector2f>& points,
                                            const std::vector<Eigen::Vector2f>& guesses,
                                            const PointTrackerOptions& options);

class PointTracker {
 public:
  // `rig` is required when options.stereo (its left camera must have the size of `left`); `left` gives the
  // image size. The epipolar check uses the rig's cameras and T_l_r.
  PointTracker(const PointTrackerOptions& options, const geometry::PinholeCamera& left,
               const std::optional<geometry::StereoRig>& rig = std::nullopt);

  // Processes the next frame: grey 8-bit left (and right when stereo) images; flow_fw is the flow from the
  // PREVIOUS frame to this one, flow_bw from this frame to the previous one (both needed by the flow modes
  // and the forward-backward check; either may be empty in kKlt mode, where the check runs KLT backwards).
  // The first call only seeds keypoints (and matches them into the right image).
  //
  // Forward-backward check per mode: kKlt tracks back by KLT; kFlowWarp follows flow_bw from the warped
  // point; kFlowWarpRefine follows flow_bw from the refined point and refines that backward guess with a
  // patch of this frame aligned to the previous one. A track is dropped when it does not come back within
  // fb_threshold_px of where it started (TrackerStats::rejected_fb counts every failure of the backward pass).
  const FrameTracks& Track(const cv::Mat& left, const cv::Mat& right = cv::Mat(),
                           const cv::Mat& flow_fw = cv::Mat(), const cv::Mat& flow_bw = cv::Mat());

  const FrameTracks& Current() const { return current_; }
  const TrackerStats& LastStats() const { return stats_; }
  // Mean track length (MTL) so far: mean over all tracks (ended or alive) of the number of frames each was
  // seen in, a track seen in one frame counting 1.
  double MeanTrackLength() const;

 private:
  // Next-frame positions of the current tracks and why the others end.
  void TrackKlt(std::vector<Eigen::Vector2f>& next, std::vector<FollowOutcome>& outcome) const;
  void TrackFlow(const cv::Mat& left, const cv::Mat& flow_fw, const cv::Mat& flow_bw,
                 std::vector<Eigen::Vector2f>& next, std::vector<FollowOutcome>& outcome) const;
  // New tracks in the cells without one.
  void Seed(const cv::Mat& left, const cv::Mat& flow_fw, const cv::Mat& flow_bw);
  // Right-image matches of all tracks; `offsets` (right minus left, from the previous frame) seed KLT, for
  // tracks without one from their nearest neighbour's.
  void MatchStereo(const cv::Mat& right, const std::vector<std::optional<Eigen::Vector2f>>& offsets);
  bool PassesEpipolar(const Eigen::Vector2f& uv_left, const Eigen::Vector2f& uv_right) const;
  bool InsideBorder(const Eigen::Vector2f& uv) const;
  void BuildPyramid(const cv::Mat& image, bool with_derivatives, std::vector<cv::Mat>& pyramid) const;

  PointTrackerOptions options_;
  geometry::PinholeCamera left_;
  std::optional<geometry::StereoRig> rig_;
  bool rectified_ = false;
  Eigen::Matrix3d E_l_r_ = Eigen::Matrix3d::Zero();  // essential matrix: x_l^T E_l_r x_r = 0 (normalised rays)
  FrameTracks current_;
  TrackerStats stats_;
  cv::Mat prev_left_;                  // own copy: the caller may reuse its buffer
  // KLT pyramids of the previous (kKlt only) and current left image and of the right image; kept as
  // members so that their buffers are reused from frame to frame.
  std::vector<cv::Mat> prev_pyramid_, pyramid_, right_pyramid_;
  int64_t next_id_ = 0;
  int64_t ended_tracks_ = 0;      // tracks dropped so far
  int64_t ended_length_sum_ = 0;  // sum of their ages
};

}  // namespace dynoflow::flow
