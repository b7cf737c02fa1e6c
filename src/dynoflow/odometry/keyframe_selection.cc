#include "dynoflow/odometry/keyframe_selection.h"

#include <unordered_set>

#include "dynoflow/common/check.h"

namespace dynoflow::odometry {

Status KeyframeOptions::Validate() const {
  if (!(min_parallax_px > 0.0)) return Status::Error("keyframe min_parallax_px must be > 0");
  if (!(min_tracked_fraction >= 0.0 && min_tracked_fraction <= 1.0)) {
    return Status::Error("keyframe min_tracked_fraction must be in [0, 1]");
  }
  if (max_interval < 1) return Status::Error("keyframe max_interval must be >= 1");
  return Status::Ok();
}

KeyframeCues ComputeKeyframeCues(const std::unordered_map<int64_t, Eigen::Vector2d>& keyframe_uv,
                                 const std::vector<int64_t>& keyframe_landmark_tracks,
                                 const std::vector<int64_t>& current_ids,
                                 const std::vector<Eigen::Vector2d>& current_uv,
                                 const std::vector<int64_t>& current_inlier_tracks, int frames_since_keyframe) {
  DYNOFLOW_CHECK_EQ(current_ids.size(), current_uv.size());
  KeyframeCues cues;
  cues.frames_since_keyframe = frames_since_keyframe;
  double sum = 0.0;
  int shared = 0;
  for (size_t i = 0; i < current_ids.size(); ++i) {
    const auto it = keyframe_uv.find(current_ids[i]);
    if (it == keyframe_uv.end()) continue;
    sum += (current_uv[i] - it->second).norm();
    ++shared;
  }
  cues.mean_parallax_px = shared > 0 ? sum / shared : 0.0;
  if (keyframe_landmark_tracks.empty()) {
    cues.tracked_fraction = 0.0;
  } else {
    const std::unordered_set<int64_t> inliers(current_inlier_tracks.begin(), current_inlier_tracks.end());
    int tracked = 0;
    for (int64_t id : keyframe_landmark_tracks) tracked += inliers.count(id) > 0 ? 1 : 0;
    cues.tracked_fraction = static_cast<double>(tracked) / static_cast<double>(keyframe_landmark_tracks.size());
  }
  return cues;
}

bool IsKeyframe(const KeyframeCues& cues, const KeyframeOptions& options) {
  return cues.frames_since_keyframe >= options.max_interval || cues.mean_parallax_px >= options.min_parallax_px ||
         cues.tracked_fraction < options.min_tracked_fraction;
}

Status FrameGraphOptions::Validate() const {
  if (candidate_keyframes < 1) return Status::Error("frame_graph candidate_keyframes must be >= 1");
  if (min_shared_landmarks < 3) return Status::Error("frame_graph min_shared_landmarks must be >= 3");
  return Status::Ok();
}

std::optional<size_t> LargestFlowLink(const TrackObservations& newest,
                                      const std::vector<const TrackObservations*>& candidates,
                                      const std::function<bool(int64_t)>& is_landmark, int min_shared) {
  std::optional<size_t> best;
  double best_flow = -1.0;
  for (size_t c = 0; c < candidates.size(); ++c) {
    double sum = 0.0;
    int shared = 0;
    for (const auto& [track, obs] : *candidates[c]) {
      const auto it = newest.find(track);
      if (it == newest.end() || !is_landmark(track)) continue;
      sum += (it->second.uv - obs.uv).norm();
      ++shared;
    }
    if (shared < min_shared) continue;
    const double flow = sum / shared;
    if (flow > best_flow) {
      best_flow = flow;
      best = c;
    }
  }
  return best;
}

}  // namespace dynoflow::odometry
