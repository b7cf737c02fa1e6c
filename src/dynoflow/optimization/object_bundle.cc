#include "dynoflow/optimization/object_bundle.h"

#include <cmath>
#include <map>
#include <memory>
#include <unordered_map>
#include <utility>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "dynoflow/common/check.h"
#include "dynoflow/geometry/manifold.h"

namespace dynoflow::optimization {
namespace {

// 95 % quantiles of the chi-square distribution with 1 to 4 degrees of freedom.
constexpr double kChi2Quantile95[] = {0.0, 3.841, 5.991, 7.815, 9.488};

enum class Kind { kStatic, kDynamic, kPointToPlane, kBox, kPrior };

// A parameter block in the solve buffer.
struct Block {
  size_t offset = 0;
  int size = 0;
  bool fixed = false;
  bool is_point = false;  // static landmark or object point: Schur elimination group 0
  bool in_problem = false;
};

struct Residual {
  Kind kind = Kind::kPrior;
  int index = 0;  // into the problem's list of its kind
  std::unique_ptr<ceres::CostFunction> cost;
  ceres::LossFunction* loss = nullptr;  // not owned; nullptr = plain least squares
  std::vector<int> blocks;
  // Multiplies the cost's residual into the whitened one of the inlier test (static reprojections are in
  // pixels, the other measurement costs already whitened).
  double whitening = 1.0;
};

}  // namespace

Status ObjectBundleOptions::Validate() const {
  if (!(pixel_sigma_px > 0.0)) return Status::Error("pixel_sigma_px must be > 0");
  if (!(point_to_plane_sigma_m > 0.0)) return Status::Error("point_to_plane_sigma_m must be > 0");
  if (!(reprojection_to_point_to_plane_ratio > 0.0) || !std::isfinite(reprojection_to_point_to_plane_ratio)) {
    return Status::Error("reprojection_to_point_to_plane_ratio must be finite and > 0");
  }
  if ((motion_sigma_rot_rad > 0.0) != (motion_sigma_trans_m > 0.0)) {
    return Status::Error("motion_sigma_rot_rad and motion_sigma_trans_m must be both > 0 (prior on) or both <= 0");
  }
  if (Status s = loss.Validate(); !s.ok()) return s;
  if (max_iterations < 1) return Status::Error("max_iterations must be >= 1");
  if (!(function_tolerance > 0.0) || !(parameter_tolerance > 0.0)) {
    return Status::Error("function_tolerance and parameter_tolerance must be > 0");
  }
  if (dense_schur_max_poses < 1) return Status::Error("dense_schur_max_poses must be >= 1");
  if (num_threads < 1) return Status::Error("num_threads must be >= 1");
  return Status::Ok();
}

ceres::CostFunction* CreateDynamicReprojectionCost(const CameraModel& model, const Observation& obs, double sigma_px) {
  if (!model.IsStereo() || !obs.uv_right.has_value()) {
    return DynamicReprojectionError::Create(model.left, obs.uv, sigma_px);
  }
  if (model.kind == CameraModel::Kind::kRectifiedStereo) {
    return RectifiedStereoDynamicReprojectionError::Create(model.left, model.right, model.baseline_m,
                                                           {obs.uv.x(), obs.uv.y(), obs.uv_right->x()}, sigma_px);
  }
  return ObjectPointError<StereoReprojectionError>::Create(
      StereoReprojectionError(model.left, model.right, model.T_r_l,
                              {obs.uv.x(), obs.uv.y(), obs.uv_right->x(), obs.uv_right->y()}),
      sigma_px);
}

ObjectWindowResult ObjectWindowBA(const ObjectWindowProblem& problem, const CameraModel& model,
                                  const ObjectBundleOptions& options) {
  const Status valid = options.Validate();
  DYNOFLOW_CHECK(valid.ok()) << valid.message();

  // All blocks in one buffer, in input order: frames, object poses, landmarks, object points. Ceres sorts a
  // group of the elimination ordering by block address, so a fixed layout gives the same result bit for bit
  // (see BundleProblem::Solve).
  std::vector<Block> blocks;
  size_t buffer_size = 0;
  const auto add_block = [&](int size, bool fixed, bool is_point) {
    blocks.push_back({buffer_size, size, fixed, is_point, false});
    buffer_size += static_cast<size_t>(size);
    return static_cast<int>(blocks.size()) - 1;
  };
  std::unordered_map<FrameId, int> frame_block;
  std::unordered_map<FrameId, int> frame_position;  // index in problem.frames: the time step
  for (const WindowFrame& f : problem.frames) {
    DYNOFLOW_CHECK(frame_block.count(f.id) == 0) << "frame " << f.id << " given twice";
    frame_position[f.id] = static_cast<int>(frame_block.size());
    frame_block[f.id] = add_block(geometry::kSE3ParamSize, f.fixed, false);
  }
  std::map<std::pair<ObjectId, FrameId>, int> object_pose_block;
  for (const ObjectPose& p : problem.object_poses) {
    DYNOFLOW_CHECK(frame_block.count(p.frame) > 0) << "pose of object " << p.object << " at unknown frame " << p.frame;
    const bool added =
        object_pose_block.emplace(std::make_pair(p.object, p.frame), add_block(geometry::kSE3ParamSize, p.fixed, false))
            .second;
    DYNOFLOW_CHECK(added) << "pose of object " << p.object << " at frame " << p.frame << " given twice";
  }
  std::unordered_map<LandmarkId, int> landmark_block;
  for (const WindowLandmark& lm : problem.landmarks) {
    DYNOFLOW_CHECK(landmark_block.count(lm.id) == 0) << "landmark " << lm.id << " given twice";
    landmark_block[lm.id] = add_block(kPointParamSize, lm.fixed, true);
  }
  std::map<std::pair<ObjectId, LandmarkId>, int> object_point_block;
  for (const ObjectPoint& p : problem.object_points) {
    const bool added =
        object_point_block.emplace(std::make_pair(p.object, p.id), add_block(kPointParamSize, p.fixed, true)).second;
    DYNOFLOW_CHECK(added) << "point " << p.id << " of object " << p.object << " given twice";
  }

  std::vector<double> buffer(buffer_size);
  const auto load_inputs = [&]() {
    for (size_t i = 0; i < problem.frames.size(); ++i) {
      geometry::SE3ToParams(problem.frames[i].T_w_c, &buffer[blocks[frame_block.at(problem.frames[i].id)].offset]);
    }
    for (const ObjectPose& p : problem.object_poses) {
      geometry::SE3ToParams(p.T_w_o, &buffer[blocks[object_pose_block.at({p.object, p.frame})].offset]);
    }
    for (const WindowLandmark& lm : problem.landmarks) {
      Eigen::Vector3d::Map(&buffer[blocks[landmark_block.at(lm.id)].offset]) = lm.p_w;
    }
    for (const ObjectPoint& p : problem.object_points) {
      Eigen::Vector3d::Map(&buffer[blocks[object_point_block.at({p.object, p.id})].offset]) = p.p_o;
    }
  };
  load_inputs();

  const auto frame_of = [&](FrameId frame) {
    const auto it = frame_block.find(frame);
    DYNOFLOW_CHECK(it != frame_block.end()) << "observation from unknown frame " << frame;
    return it->second;
  };
  const auto object_pose_of = [&](ObjectId object, FrameId frame) {
    const auto it = object_pose_block.find({object, frame});
    DYNOFLOW_CHECK(it != object_pose_block.end()) << "no pose of object " << object << " at frame " << frame;
    return it->second;
  };
  const auto object_point_of = [&](ObjectId object, LandmarkId point) {
    const auto it = object_point_block.find({object, point});
    DYNOFLOW_CHECK(it != object_point_block.end()) << "unknown point " << point << " of object " << object;
    return it->second;
  };
  const auto landmark_of = [&](LandmarkId landmark) {
    const auto it = landmark_block.find(landmark);
    DYNOFLOW_CHECK(it != landmark_block.end()) << "observation of unknown landmark " << landmark;
    return it->second;
  };

  // Losses, shared by the residuals of a kind. The measurement costs are whitened, so their losses leave the
  // quadratic region at scale_px / pixel_sigma_px sigmas; the static reprojection costs of camera_model.h are
  // in pixels and get the pixel loss scaled by 1 / sigma^2 instead, the same cost.
  RobustLossOptions whitened_loss = options.loss;
  whitened_loss.scale_px = options.loss.scale_px / options.pixel_sigma_px;
  const double inv_pixel_var = 1.0 / (options.pixel_sigma_px * options.pixel_sigma_px);
  const std::unique_ptr<ceres::LossFunction> static_loss(
      new ceres::ScaledLoss(CreateLossFunction(options.loss), inv_pixel_var, ceres::TAKE_OWNERSHIP));
  const std::unique_ptr<ceres::LossFunction> measurement_loss(CreateLossFunction(whitened_loss));
  const std::unique_ptr<ceres::LossFunction> point_to_plane_loss(
      new ceres::ScaledLoss(CreateLossFunction(whitened_loss), 1.0 / options.reprojection_to_point_to_plane_ratio,
                            ceres::TAKE_OWNERSHIP));

  std::vector<Residual> residuals;
  ObjectWindowResult result;
  result.static_inliers.assign(problem.observations.size(), false);
  result.dynamic_inliers.assign(problem.dynamic_observations.size(), false);
  result.point_to_plane_inliers.assign(problem.point_to_plane.size(), false);
  result.box_inliers.assign(problem.boxes.size(), false);
  const auto params_of = [&](const Residual& r) {
    std::vector<double*> params;
    for (int b : r.blocks) params.push_back(&buffer[blocks[b].offset]);
    return params;
  };
  // Keeps a residual that can be evaluated at the start: Ceres fails on a point behind its camera there.
  const auto add = [&](Kind kind, int index, ceres::CostFunction* cost, ceres::LossFunction* loss,
                       std::vector<int> block_ids, double whitening = 1.0) {
    Residual r{kind, index, std::unique_ptr<ceres::CostFunction>(cost), loss, std::move(block_ids), whitening};
    std::vector<double> values(static_cast<size_t>(r.cost->num_residuals()));
    if (!r.cost->Evaluate(params_of(r).data(), values.data(), nullptr)) return;
    residuals.push_back(std::move(r));
  };

  for (size_t i = 0; i < problem.observations.size(); ++i) {
    const WindowObservation& o = problem.observations[i];
    add(Kind::kStatic, static_cast<int>(i), CreateReprojectionCost(model, o.obs), static_loss.get(),
        {frame_of(o.frame), landmark_of(o.landmark)}, 1.0 / options.pixel_sigma_px);
  }
  for (size_t i = 0; i < problem.dynamic_observations.size(); ++i) {
    const DynamicObservation& o = problem.dynamic_observations[i];
    add(Kind::kDynamic, static_cast<int>(i), CreateDynamicReprojectionCost(model, o.obs, options.pixel_sigma_px),
        measurement_loss.get(),
        {frame_of(o.frame), object_pose_of(o.object, o.frame), object_point_of(o.object, o.point)});
  }
  for (size_t i = 0; i < problem.point_to_plane.size(); ++i) {
    const PointToPlaneObservation& o = problem.point_to_plane[i];
    if (o.object.has_value()) {
      add(Kind::kPointToPlane, static_cast<int>(i),
          DynamicPointToPlaneError::Create(o.q_c, o.n_c, options.point_to_plane_sigma_m), point_to_plane_loss.get(),
          {frame_of(o.frame), object_pose_of(*o.object, o.frame), object_point_of(*o.object, o.point)});
    } else {
      add(Kind::kPointToPlane, static_cast<int>(i),
          PointToPlaneError::Create(o.q_c, o.n_c, options.point_to_plane_sigma_m), point_to_plane_loss.get(),
          {frame_of(o.frame), landmark_of(o.point)});
    }
  }
  for (size_t i = 0; i < problem.boxes.size(); ++i) {
    const BoxObservation& o = problem.boxes[i];
    // Checked even when unused: the ids must be consistent either way.
    const std::vector<int> block_ids = {frame_of(o.frame), object_pose_of(o.object, o.frame)};
    if (!options.BoxesEnabled()) continue;
    add(Kind::kBox, static_cast<int>(i), CuboidBoxError::Create(o.size, model.left, o.box, options.box_sigma_px, o.T_o_box),
        measurement_loss.get(), block_ids);
  }
  if (options.MotionPriorEnabled()) {
    // Every three poses of an object at consecutive frames.
    std::map<ObjectId, std::map<int, int>> track;  // object -> frame position -> pose block
    for (const ObjectPose& p : problem.object_poses) {
      track[p.object][frame_position.at(p.frame)] = object_pose_block.at({p.object, p.frame});
    }
    for (const auto& [object, poses] : track) {
      for (const auto& [position, block] : poses) {
        const auto next = poses.find(position + 1);
        const auto after = poses.find(position + 2);
        if (next == poses.end() || after == poses.end()) continue;
        add(Kind::kPrior, 0,
            ObjectConstantVelocityError::Create(options.motion_sigma_rot_rad, options.motion_sigma_trans_m), nullptr,
            {block, next->second, after->second});
      }
    }
  }
  for (const ObjectMotionPrior& prior : problem.motion_priors) {
    DYNOFLOW_CHECK(prior.sigma_rot_rad > 0.0 && prior.sigma_trans_m > 0.0)
        << "motion prior of object " << prior.object << " without sigmas";
    add(Kind::kPrior, 0, ObjectMotionPriorError::Create(prior.H_a_b, prior.sigma_rot_rad, prior.sigma_trans_m),
        nullptr, {object_pose_of(prior.object, prior.from), object_pose_of(prior.object, prior.to)});
  }

  BundleReport& report = result.report;
  report.num_observations = static_cast<int>(problem.observations.size() + problem.dynamic_observations.size() +
                                             problem.point_to_plane.size() + problem.boxes.size());
  if (residuals.empty()) {
    report.usable = true;
    report.termination = ceres::CONVERGENCE;
    report.message = "nothing to optimise";
  } else {
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    geometry::SE3Manifold se3_manifold;  // declared first: outlives the problem
    ceres::Problem ceres_problem(problem_options);
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    int free_poses = 0;
    int free_points = 0;
    for (const Residual& r : residuals) {
      for (int b : r.blocks) {
        Block& block = blocks[b];
        if (block.in_problem) continue;
        block.in_problem = true;
        double* params = &buffer[block.offset];
        ceres_problem.AddParameterBlock(params, block.size, block.is_point ? nullptr : &se3_manifold);
        // Points (static and object) first, then all poses, cameras and objects alike.
        ordering->AddElementToGroup(params, block.is_point ? 0 : 1);
        if (block.fixed) {
          ceres_problem.SetParameterBlockConstant(params);
        } else {
          ++(block.is_point ? free_points : free_poses);
        }
      }
      ceres_problem.AddResidualBlock(r.cost.get(), r.loss, params_of(r));
    }

    ceres::Solver::Options solver_options = LevenbergMarquardtOptions(
        options.max_iterations, options.function_tolerance, options.parameter_tolerance, options.num_threads);
    ChooseLinearSolver(free_points, free_poses, options.dense_schur_max_poses, ordering, solver_options);
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &ceres_problem, &summary);
    report.initial_cost = summary.initial_cost;
    report.final_cost = summary.final_cost;
    report.iterations = static_cast<int>(summary.iterations.size()) - 1;
    report.termination = summary.termination_type;
    report.usable = summary.IsSolutionUsable();
    report.message = summary.message;
    if (!report.usable) load_inputs();
  }
  result.final_cost = report.final_cost;

  // The inlier test at the solution.
  for (const Residual& r : residuals) {
    if (r.kind == Kind::kPrior) continue;
    Eigen::VectorXd values(r.cost->num_residuals());
    if (!r.cost->Evaluate(params_of(r).data(), values.data(), nullptr)) continue;
    const bool inlier = (r.whitening * values).squaredNorm() <= kChi2Quantile95[values.size()];
    switch (r.kind) {
      case Kind::kStatic:
        result.static_inliers[r.index] = inlier;
        break;
      case Kind::kDynamic:
        result.dynamic_inliers[r.index] = inlier;
        break;
      case Kind::kPointToPlane:
        result.point_to_plane_inliers[r.index] = inlier;
        break;
      case Kind::kBox:
        result.box_inliers[r.index] = inlier;
        break;
      case Kind::kPrior:
        break;
    }
    report.num_inliers += inlier ? 1 : 0;
  }

  // Fixed entries exactly as given (the buffer round trip renormalises quaternions).
  result.frames = problem.frames;
  for (WindowFrame& f : result.frames) {
    if (!f.fixed) f.T_w_c = geometry::SE3FromParams(&buffer[blocks[frame_block.at(f.id)].offset]);
  }
  result.object_poses = problem.object_poses;
  for (ObjectPose& p : result.object_poses) {
    if (!p.fixed) p.T_w_o = geometry::SE3FromParams(&buffer[blocks[object_pose_block.at({p.object, p.frame})].offset]);
  }
  result.landmarks = problem.landmarks;
  for (WindowLandmark& lm : result.landmarks) {
    if (!lm.fixed) lm.p_w = Eigen::Vector3d::Map(&buffer[blocks[landmark_block.at(lm.id)].offset]);
  }
  result.object_points = problem.object_points;
  for (ObjectPoint& p : result.object_points) {
    if (!p.fixed) p.p_o = Eigen::Vector3d::Map(&buffer[blocks[object_point_block.at({p.object, p.id})].offset]);
  }
  return result;
}

}  // namespace dynoflow::optimization
