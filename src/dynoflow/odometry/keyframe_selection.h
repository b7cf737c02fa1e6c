#pragma once
// Keyframe selection: a frame becomes a keyframe when the image has moved enough since the last keyframe
// (mean flow of the tracks both share), when too few of the last keyframe's landmarks are still tracked,
// or when the last keyframe is too old. And the frame graph's long link of seed 000: the window's keyframes
// are the newest keyframe's nearest in time; the link adds the earlier keyframe with the largest induced
// flow, for the longest baseline the tracks still span.

#include <cstdint>
#include <functional>
#include <optional>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "dynoflow/common/status.h"
#include "dynoflow/optimization/camera_model.h"

namespace dynoflow::odometry {

struct KeyframeOptions {
  double min_parallax_px = 15.0;      // mean flow of the shared tracks since the last keyframe
  double min_tracked_fraction = 0.7;  // of the last keyframe's landmarks still tracked as inliers
  int max_interval = 10;              // frames; 1 = every frame is a keyframe

  Status Validate() const;
};

struct KeyframeCues {
  double mean_parallax_px = 0.0;
  double tracked_fraction = 1.0;  // 0 when the last keyframe had no landmarks
  int frames_since_keyframe = 0;
};

// Cues of the current frame against the last keyframe. `keyframe_uv` holds the keyframe's track positions
// (pixels) by track id and `keyframe_landmark_tracks` the ids of its tracks that had landmarks;
// `current_ids` / `current_uv` are this frame's tracks and `current_inlier_tracks` the ids whose landmark
// was an inlier of this frame's pose.
KeyframeCues ComputeKeyframeCues(const std::unordered_map<int64_t, Eigen::Vector2d>& keyframe_uv,
                                 const std::vector<int64_t>& keyframe_landmark_tracks,
                                 const std::vector<int64_t>& current_ids,
                                 const std::vector<Eigen::Vector2d>& current_uv,
                                 const std::vector<int64_t>& current_inlier_tracks, int frames_since_keyframe);

bool IsKeyframe(const KeyframeCues& cues, const KeyframeOptions& options);

struct FrameGraphOptions {
  // Link each new keyframe to the earlier keyframe outside the window with the largest induced flow: it
  // joins the window BA with its observations measured directly against the new keyframe. Off by default:
  // it is neutral on the stereo sequences and mixed on monocular ones (docs/RESULTS.md).
  bool largest_flow_link = false;
  int candidate_keyframes = 20;    // keyframes kept after they leave the window, as link candidates
  int min_shared_landmarks = 20;   // a candidate must share this many landmarks with the new keyframe

  Status Validate() const;
};

// The keyframe a new keyframe links to: the index into `candidates` of the one with the largest mean flow
// (|uv in the new keyframe - uv in the candidate|, left image) over the tracks they share that `is_landmark` accepts,
// among those sharing at least `min_shared`; nullopt when none does. Ties go to the earlier candidate.
using TrackObservations = std::unordered_map<int64_t, optimization::Observation>;  // by track id
std::optional<size_t> LargestFlowLink(const TrackObservations& newest,
                                      const std::vector<const TrackObservations*>& candidates,
                                      const std::function<bool(int64_t)>& is_landmark, int min_shared);

}  // namespace dynoflow::odometry
