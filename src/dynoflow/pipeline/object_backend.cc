#include "dynoflow/pipeline/object_backend.h"

#include <set>
#include <utility>

#include "dynoflow/common/check.h"

namespace dynoflow::pipeline {

using geometry::SE3d;

namespace {

// ObjectWindowBA, then once more without the observations that ended outside its 95 % gate (a followed
// point that slid off its place, a depth from the background), started at the first solution.
optimization::ObjectWindowResult SolveWithoutOutliers(const optimization::ObjectWindowProblem& problem,
                                                      const optimization::CameraModel& model,
                                                      const optimization::ObjectBundleOptions& ba) {
  optimization::ObjectWindowResult solved = optimization::ObjectWindowBA(problem, model, ba);
  if (!solved.report.usable) return solved;
  optimization::ObjectWindowProblem inliers = problem;
  inliers.observations.clear();
  inliers.dynamic_observations.clear();
  inliers.point_to_plane.clear();
  inliers.boxes.clear();
  for (size_t i = 0; i < problem.observations.size(); ++i) {
    if (solved.static_inliers[i]) inliers.observations.push_back(problem.observations[i]);
  }
  for (size_t i = 0; i < problem.dynamic_observations.size(); ++i) {
    if (solved.dynamic_inliers[i]) inliers.dynamic_observations.push_back(problem.dynamic_observations[i]);
  }
  for (size_t i = 0; i < problem.point_to_plane.size(); ++i) {
    if (solved.point_to_plane_inliers[i]) inliers.point_to_plane.push_back(problem.point_to_plane[i]);
  }
  for (size_t i = 0; i < problem.boxes.size(); ++i) {
    if (solved.box_inliers[i]) inliers.boxes.push_back(problem.boxes[i]);
  }
  if (inliers.observations.size() + inliers.dynamic_observations.size() + inliers.point_to_plane.size() +
          inliers.boxes.size() ==
      problem.observations.size() + problem.dynamic_observations.size() + problem.point_to_plane.size() +
          problem.boxes.size()) {
    return solved;
  }
  for (size_t i = 0; i < solved.frames.size(); ++i) inliers.frames[i].T_w_c = solved.frames[i].T_w_c;
  for (size_t i = 0; i < solved.object_poses.size(); ++i) inliers.object_poses[i].T_w_o = solved.object_poses[i].T_w_o;
  for (size_t i = 0; i < solved.object_points.size(); ++i) inliers.object_points[i].p_o = solved.object_points[i].p_o;
  optimization::ObjectWindowResult again = optimization::ObjectWindowBA(inliers, model, ba);
  return again.report.usable ? again : solved;
}

}  // namespace

Status ObjectBackendOptions::Validate() const {
  if (window_frames < 2) return Status::Error("window_frames must be >= 2");
  if (!(pixel_sigma_px > 0.0)) return Status::Error("pixel_sigma_px must be > 0");
  if (!(robust_scale_px > 0.0)) return Status::Error("robust_scale_px must be > 0");
  const bool prior = motion_sigma_rot_rad > 0.0 && motion_sigma_trans_m > 0.0;
  const bool no_prior = motion_sigma_rot_rad == 0.0 && motion_sigma_trans_m == 0.0;
  if (!prior && !no_prior) {
    return Status::Error("motion_sigma_rot_rad and motion_sigma_trans_m must be both > 0, or both 0 (no motion prior)");
  }
  if (max_iterations < 1) return Status::Error("max_iterations must be >= 1");
  if (min_object_points < 3) return Status::Error("min_object_points must be >= 3");
  if (object_depth != "reprojection" && object_depth != "point_to_plane" && object_depth != "none") {
    return Status::Error("object_depth must be reprojection, point_to_plane or none, got '" + object_depth + "'");
  }
  if (!(box_sigma_px >= 0.0)) return Status::Error("box_sigma_px must be >= 0 (0: off)");
  if (!(reprojection_to_point_to_plane_ratio > 0.0) || !(point_to_plane_sigma_m > 0.0)) {
    return Status::Error("reprojection_to_point_to_plane_ratio and point_to_plane_sigma_m must be > 0");
  }
  const bool estimator_prior = estimator_sigma_rot_rad > 0.0 && estimator_sigma_trans_m > 0.0;
  if (!estimator_prior && !(estimator_sigma_rot_rad == 0.0 && estimator_sigma_trans_m == 0.0)) {
    return Status::Error("estimator_sigma_rot_rad and estimator_sigma_trans_m must be both > 0, or both 0 (off)");
  }
  return Status::Ok();
}

ObjectBackend::ObjectBackend(const ObjectBackendOptions& options) : options_(options) {
  DYNOFLOW_CHECK(options.Validate().ok()) << options.Validate().message();
}

optimization::ObjectWindowProblem ObjectBackend::BuildProblem(std::set<ObjectId>* solved_objects) const {
  optimization::ObjectWindowProblem problem;
  // Static landmarks seen at least twice in the window, at their newest position.
  std::map<LandmarkId, int> static_count;
  std::map<LandmarkId, Eigen::Vector3d> static_p_w;
  for (const BackendFrame& f : window_) {
    for (const odometry::StaticObservation& s : f.statics) {
      ++static_count[s.landmark];
      static_p_w[s.landmark] = s.p_w;
    }
  }
  for (const BackendFrame& f : window_) {
    // With the map fixed it fixes the gauge; refined landmarks need the oldest camera fixed.
    const bool gauge = options_.refine_landmarks && problem.frames.empty();
    problem.frames.push_back({f.id, f.T_w_c, gauge || !options_.refine_cameras});
    for (const odometry::StaticObservation& s : f.statics) {
      if (static_count.at(s.landmark) >= 2) problem.observations.push_back({f.id, s.landmark, s.obs});
    }
  }
  for (const auto& [id, count] : static_count) {
    if (count >= 2) problem.landmarks.push_back({id, static_p_w.at(id), !options_.refine_landmarks});
  }

  if (options_.dynamic_points) {
    // Object points seen at least twice; objects with enough of them, in at least two frames.
    std::map<std::pair<ObjectId, LandmarkId>, int> point_count;
    for (const BackendFrame& f : window_) {
      for (const BackendObject& o : f.objects) {
        for (const BackendPointObservation& p : o.points) ++point_count[{o.id, p.point}];
      }
    }
    std::map<ObjectId, int> points_per_object;
    for (const auto& [key, count] : point_count) {
      if (count >= 2) ++points_per_object[key.first];
    }
    std::set<std::pair<ObjectId, LandmarkId>> added_points;
    std::set<ObjectId> posed;  // objects whose oldest pose in the window is already in (and fixed)
    for (const BackendFrame& f : window_) {
      for (const BackendObject& o : f.objects) {
        const auto n = points_per_object.find(o.id);
        if (n == points_per_object.end() || n->second < options_.min_object_points) continue;
        int observed = 0;
        for (const BackendPointObservation& p : o.points) observed += point_count.at({o.id, p.point}) >= 2 ? 1 : 0;
        if (observed == 0) continue;
        problem.object_poses.push_back({o.id, f.id, o.T_w_b, !posed.contains(o.id)});
        posed.insert(o.id);
        if (options_.box_sigma_px > 0.0 && o.box) {
          problem.boxes.push_back({f.id, o.id, o.box->box, o.box->size, o.box->T_b_box});
        }
        for (const BackendPointObservation& p : o.points) {
          if (point_count.at({o.id, p.point}) < 2) continue;
          if (added_points.insert({o.id, p.point}).second) {
            problem.object_points.push_back({o.id, p.point, o.T_w_b.inverse() * (f.T_w_c * p.p_c), false});
          }
          optimization::Observation obs = p.obs;
          if (options_.object_depth != "reprojection") obs.uv_right.reset();
          problem.dynamic_observations.push_back({f.id, o.id, p.point, obs});
          if (options_.object_depth == "point_to_plane" && p.n_c) {
            problem.point_to_plane.push_back({f.id, o.id, p.point, p.p_c, *p.n_c});
          }
        }
      }
    }
    // An object needs a free pose next to its fixed one.
    std::map<ObjectId, int> poses_per_object;
    for (const optimization::ObjectPose& p : problem.object_poses) ++poses_per_object[p.object];
    for (const auto& [id, count] : poses_per_object) {
      if (count >= 2) solved_objects->insert(id);
    }
    auto unsolved = [&](ObjectId id) { return !solved_objects->contains(id); };
    std::erase_if(problem.object_poses, [&](const optimization::ObjectPose& p) { return unsolved(p.object); });
    std::erase_if(problem.object_points, [&](const optimization::ObjectPoint& p) { return unsolved(p.object); });
    std::erase_if(problem.dynamic_observations,
                  [&](const optimization::DynamicObservation& o) { return unsolved(o.object); });
    std::erase_if(problem.point_to_plane,
                  [&](const optimization::PointToPlaneObservation& o) { return unsolved(*o.object); });
    std::erase_if(problem.boxes, [&](const optimization::BoxObservation& o) { return unsolved(o.object); });
  }
  if (options_.estimator_sigma_rot_rad > 0.0) {
    std::set<std::pair<ObjectId, FrameId>> posed;
    for (const optimization::ObjectPose& p : problem.object_poses) posed.insert({p.object, p.frame});
    for (size_t k = 1; k < window_.size(); ++k) {
      for (const BackendObject& o : window_[k].objects) {
        if (!o.estimator_motion || !posed.contains({o.id, window_[k].id}) || !posed.contains({o.id, window_[k - 1].id})) {
          continue;
        }
        problem.motion_priors.push_back({o.id, window_[k - 1].id, window_[k].id, *o.estimator_motion,
                                         options_.estimator_sigma_rot_rad, options_.estimator_sigma_trans_m});
      }
    }
  }
  return problem;
}

BackendResult ObjectBackend::Add(BackendFrame frame, const optimization::CameraModel& model) {
  // The cameras and the static landmarks stay in the front end's world (its map fixes the gauge); an object
  // seen in the previous frame starts from its refined pose there moved by the estimator's motion since.
  std::map<ObjectId, SE3d> input_T_w_b;
  for (const BackendObject& o : frame.objects) input_T_w_b[o.id] = o.T_w_b;
  for (const BackendObject& o : frame.objects) {
    if (!o.new_body_frame) continue;
    for (BackendFrame& f : window_) std::erase_if(f.objects, [&](const BackendObject& p) { return p.id == o.id; });
    prev_input_T_w_b_.erase(o.id);
  }
  if (!window_.empty()) {
    for (BackendObject& o : frame.objects) {
      const auto prev_input = prev_input_T_w_b_.find(o.id);
      if (prev_input == prev_input_T_w_b_.end()) continue;
      for (const BackendObject& p : window_.back().objects) {
        if (p.id != o.id) continue;
        o.estimator_motion = prev_input->second.inverse() * o.T_w_b;
        o.T_w_b = p.T_w_b * *o.estimator_motion;
      }
    }
  }
  prev_input_T_w_b_ = std::move(input_T_w_b);
  window_.push_back(std::move(frame));
  while (static_cast<int>(window_.size()) > options_.window_frames) window_.pop_front();

  BackendResult result;
  result.T_w_c = window_.back().T_w_c;
  for (const BackendObject& o : window_.back().objects) result.T_w_b[o.id] = o.T_w_b;
  if (window_.size() < 3) return result;

  std::set<ObjectId> solved_objects;
  const optimization::ObjectWindowProblem problem = BuildProblem(&solved_objects);
  result.static_observations = static_cast<int>(problem.observations.size());
  result.dynamic_observations = static_cast<int>(problem.dynamic_observations.size());
  if (problem.observations.empty() && problem.dynamic_observations.empty()) return result;

  optimization::ObjectBundleOptions ba;
  ba.pixel_sigma_px = options_.pixel_sigma_px;
  ba.motion_sigma_rot_rad = options_.motion_sigma_rot_rad;
  ba.motion_sigma_trans_m = options_.motion_sigma_trans_m;
  ba.loss.scale_px = options_.robust_scale_px;
  ba.max_iterations = options_.max_iterations;
  ba.reprojection_to_point_to_plane_ratio = options_.reprojection_to_point_to_plane_ratio;
  ba.point_to_plane_sigma_m = options_.point_to_plane_sigma_m;
  ba.box_sigma_px = options_.box_sigma_px;
  const optimization::ObjectWindowResult solved = SolveWithoutOutliers(problem, model, ba);
  if (!solved.report.usable) return result;

  // Refined poses back into the window.
  std::map<FrameId, SE3d> T_w_c;
  for (const optimization::WindowFrame& f : solved.frames) T_w_c[f.id] = f.T_w_c;
  std::map<std::pair<ObjectId, FrameId>, SE3d> T_w_b;
  for (const optimization::ObjectPose& p : solved.object_poses) T_w_b[{p.object, p.frame}] = p.T_w_o;
  for (BackendFrame& f : window_) {
    f.T_w_c = T_w_c.at(f.id);
    for (BackendObject& o : f.objects) {
      const auto it = T_w_b.find({o.id, f.id});
      if (it != T_w_b.end()) o.T_w_b = it->second;
    }
  }
  result.solved = true;
  result.objects_solved = static_cast<int>(solved_objects.size());
  result.T_w_c = window_.back().T_w_c;
  for (const BackendObject& o : window_.back().objects) result.T_w_b[o.id] = o.T_w_b;
  return result;
}

}  // namespace dynoflow::pipeline
