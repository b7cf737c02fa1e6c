#include "dynoflow/pipeline/keyframe_graph.h"

#include <utility>

namespace dynoflow::pipeline {

using geometry::SE3d;

Status GlobalBaOptions::Validate() const {
  if (max_iterations < 1) return Status::Error("max_iterations must be >= 1");
  if (!(outlier_threshold_px > 0.0)) return Status::Error("outlier_threshold_px must be > 0");
  return Status::Ok();
}

void KeyframeGraph::Add(FrameId id, const SE3d& T_w_c, bool keyframe,
                        std::vector<odometry::StaticObservation> observations) {
  if (keyframe) keyframes_.push_back({id, T_w_c, std::move(observations)});
  frames_.push_back({id, T_w_c, static_cast<int>(keyframes_.size()) - 1});
}

GlobalRefinement KeyframeGraph::Optimize(const odometry::BundleSetup& setup, const GlobalBaOptions& options) const {
  GlobalRefinement out;
  out.stereo_cx_offset_px = setup.stereo_cx_offset_px;
  out.keyframes = static_cast<int>(keyframes_.size());
  for (const Frame& f : frames_) out.corrections[f.id] = SE3d();
  // Each landmark at its latest position and seen by at least two keyframes.
  std::map<LandmarkId, int> seen;
  for (const Keyframe& k : keyframes_) {
    for (const odometry::StaticObservation& o : k.observations) {
      ++seen[o.landmark];
      out.landmarks[o.landmark] = o.p_w;
    }
  }
  if (keyframes_.size() < 2) return out;

  optimization::WindowProblem problem;
  for (const Keyframe& k : keyframes_) {
    problem.frames.push_back({k.id, k.T_w_c, problem.frames.empty()});
    for (const odometry::StaticObservation& o : k.observations) {
      if (seen.at(o.landmark) >= 2) problem.observations.push_back({k.id, o.landmark, o.obs});
    }
  }
  for (const auto& [id, p_w] : out.landmarks) {
    if (seen.at(id) >= 2) problem.landmarks.push_back({id, p_w, false});
  }
  out.observations = static_cast<int>(problem.observations.size());
  optimization::BundleOptions ba;
  ba.max_iterations = options.max_iterations;
  ba.outlier_threshold_px = options.outlier_threshold_px;
  problem.stereo_cx_offset_px = setup.stereo_cx_offset_px;
  const optimization::WindowResult result = optimization::WindowBA(problem, setup.model, ba, setup.offset);
  if (!result.report.usable) return out;

  out.solved = true;
  out.inliers = result.report.num_inliers;
  out.stereo_cx_offset_px = result.stereo_cx_offset_px;
  for (const optimization::WindowLandmark& lm : result.landmarks) out.landmarks[lm.id] = lm.p_w;
  std::vector<SE3d> keyframe_correction;
  for (size_t i = 0; i < keyframes_.size(); ++i) {
    keyframe_correction.push_back(result.frames[i].T_w_c * keyframes_[i].T_w_c.inverse());
  }
  for (const Frame& f : frames_) {
    if (f.keyframe >= 0) out.corrections[f.id] = keyframe_correction[static_cast<size_t>(f.keyframe)];
  }
  return out;
}

}  // namespace dynoflow::pipeline
