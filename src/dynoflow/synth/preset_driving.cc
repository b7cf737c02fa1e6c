// The driving and junction presets: a KITTI-like stereo rig in a city street (junction: see BuildJunction).
//
// Street layout (world x across, z along, y down; the ground is y = 0): the camera drives in the lane
// centred at x = 0, the oncoming lane is centred at x = -3.6, cars park at x = 3.0 and x = -6.6, curbs
// 15 cm high bound sidewalks up to the facades at x = 7.5 and x = -11.1. Side streets cross at fixed
// offsets ahead of the camera's position at the start of each 10 s episode, and the movers' choreography
// repeats every episode with new objects (and ids):
//   car A  comes out of the right side street at I0 and turns right into the camera's lane ahead of it,
//          drives straight, stops at the stop line of I1 (stop-and-go), pulls away and turns right into the
//          side street of the next episode's I0;
//   car B  crosses the street at I1 from left to right in front of car A while A waits (A occludes B);
//   van C  follows B out of the left side street of I1, turns right into the oncoming lane and passes the
//          camera closely (the peak of image coverage);
//   car D  turns out of the next episode's left side street into the oncoming lane and passes later,
//          behind C in the same lane.
// Movers enter and leave the scene inside side streets or behind the camera, never in view.

#include <algorithm>
#include <cmath>

#include "dynoflow/synth/presets.h"

namespace dynoflow::synth::internal {

using geometry::SE3d;
using geometry::SO3d;

namespace {

constexpr double kRoadLeft = -7.8, kRoadRight = 4.2;
constexpr double kParkLeft = -6.6, kParkRight = 3.0;
constexpr double kFacadeLeft = -11.1, kFacadeRight = 7.5;
constexpr double kCurb = 0.15;
constexpr double kBuildingDepth = 30.0;
constexpr double kGroundFloor = 4.0;
constexpr double kSideStreetHalf = 6.0;
constexpr double kLaneOffset = 1.8;  // lane centres from a street's centre line
constexpr double kEpisode = 10.0;
constexpr double kI0 = 22.0, kI1 = 70.0;  // side streets ahead of the episode's start
constexpr double kCameraHeight = 1.65;

// Texture scales, texels per metre.
constexpr double kRoadTpm = 512.0 / (kRoadRight - kRoadLeft);
constexpr double kFacadeTpm = 512.0 / 6.0;  // 2 x 2 window modules of 3 m
constexpr double kShopTpmU = 512.0 / 6.0, kShopTpmV = 256.0 / kGroundFloor;

RigTrajectory DrivingRig(int episodes) {
  RigTrajectory rig;
  rig.T_b_c = DefaultTbc();
  rig.yaw_follows_heading = true;
  // About 1 m per frame, slowing to 5 m/s for the intersection in every episode.
  rig.z.Linear(10.0);
  for (int e = 0; e <= episodes; ++e) rig.z.GaussianDip(5.0, e * kEpisode + 5.0, 1.4);
  rig.x.Sine(0.45, 1.0 / 9.0, 0.0).Sine(0.2, 1.0 / 5.3, 1.0);
  // Suspension shake: vertical bounce, pitch and roll vibration.
  rig.y.Constant(-kCameraHeight).Sine(0.01, 1.7, 0.0).Sine(0.005, 3.1, 0.5);
  rig.pitch.Sine(0.004, 1.3, 0.0).Sine(0.002, 2.9, 1.0);
  rig.roll.Sine(0.003, 1.1, 0.3).Sine(0.002, 3.3, 0.0);
  rig.yaw.Sine(0.002, 0.9, 0.0);
  return rig;
}

struct WorldTextures {
  int road, asphalt, paving, concrete, pole, bin, sign, sky;
  std::vector<int> facades, shops, posters, boxes;
  std::vector<CarLook> parked;
};

WorldTextures MakeWorldTextures(SceneBuilder& b, Rng& rng) {
  WorldTextures t;
  // Solid lines at the parking strips (x = -5.4, 1.8), the dashed centre line at x = -1.8; 12 cm wide,
  // 3 m dashes every 12 m.
  auto across = [](double x) { return (x - kRoadLeft) / (kRoadRight - kRoadLeft); };
  t.road = b.Texture(
      textures::Road(rng, cv::Size(512, 1024), {across(-5.4), across(1.8)}, {across(-1.8)}, 0.12 * kRoadTpm, 0.25));
  t.asphalt = b.Texture(textures::Asphalt(rng, cv::Size(512, 512)));
  t.paving = b.Texture(textures::PavingTiles(rng, cv::Size(256, 256), 64, cv::Scalar(160, 165, 170)));
  t.concrete = b.Texture(textures::Concrete(rng, cv::Size(256, 256), 128));
  t.pole = b.Texture(textures::Metal(rng, cv::Size(256, 256), cv::Scalar(120, 125, 130)));
  t.bin = b.Texture(textures::Metal(rng, cv::Size(256, 256), cv::Scalar(60, 110, 50)));
  t.sign = b.Texture(textures::PosterWall(rng, cv::Size(256, 256), cv::Scalar(200, 200, 200), 2));
  t.sky = b.Texture(textures::Sky(rng, cv::Size(1024, 256)));
  const cv::Scalar walls[] = {{150, 170, 200}, {120, 140, 160}, {180, 190, 195}, {90, 110, 150}};
  for (int i = 0; i < 4; ++i)
    t.facades.push_back(b.Texture(textures::Facade(rng, cv::Size(512, 512), 2, 2, walls[i], i % 2 == 0)));
  for (int i = 0; i < 3; ++i)
    t.shops.push_back(b.Texture(textures::Shopfront(rng, cv::Size(512, 256), walls[(i + 1) % 4])));
  for (int i = 0; i < 2; ++i)
    t.posters.push_back(b.Texture(textures::PosterWall(rng, cv::Size(512, 512), walls[i + 2], 9)));
  for (int i = 0; i < 2; ++i) t.boxes.push_back(b.Texture(textures::Cardboard(rng, cv::Size(256, 256))));
  const cv::Scalar paints[] = {{40, 40, 180}, {200, 200, 205}, {60, 60, 60},
                               {150, 90, 30}, {40, 140, 200},  {120, 160, 120}};
  for (const cv::Scalar& p : paints) t.parked.push_back(AddCarLook(b, rng, p));
  return t;
}

bool NearAny(double z, const std::vector<double>& centres, double margin) {
  return std::any_of(centres.begin(), centres.end(), [&](double c) { return std::abs(z - c) < margin; });
}

void AddBuilding(SceneBuilder& b, Rng& rng, const WorldTextures& tex, bool right, double z0, double z1, double height) {
  const Scene& s = b.scene();
  const double x_in = right ? kFacadeRight : kFacadeLeft;
  const double x_out = right ? x_in + kBuildingDepth : x_in - kBuildingDepth;
  const double xa = std::min(x_in, x_out), xb = std::max(x_in, x_out);
  const Eigen::Vector2d offset(rng.Uniform(0, 512), 0);
  BoxPart ground = AxisBox(xa, xb, -kGroundFloor, 0, z0, z1);
  const bool shop = rng.Uniform() < 0.7;
  const int ground_tex = shop ? tex.shops[rng.UniformInt(0, 2)] : tex.posters[rng.UniformInt(0, 1)];
  const double gu = shop ? kShopTpmU : 64.0, gv = shop ? kShopTpmV : 64.0;
  // Texture rows start at the top of the ground floor.
  TileAll(s, ground, ground_tex, gu, gv, {offset.x(), gv * kGroundFloor / 2 - 0.5});
  b.AddStatic(ground);
  BoxPart upper = AxisBox(xa, xb, -height, -kGroundFloor, z0, z1);
  const double upper_h = height - kGroundFloor;
  TileAll(s, upper, tex.facades[rng.UniformInt(0, 3)], kFacadeTpm, kFacadeTpm,
          {offset.x(), kFacadeTpm * upper_h / 2 - 0.5});
  b.AddStatic(upper);
}

void AddStreet(SceneBuilder& b, Rng& rng, const WorldTextures& tex, double z_min, double z_max,
               const std::vector<double>& side_streets) {
  const Scene& s = b.scene();
  // Road, the ground beside it, sidewalks (cut at side streets), buildings (cut at side streets).
  BoxPart road = AxisBox(kRoadLeft, kRoadRight, 0, 1, z_min - 100, z_max + 100);
  TileAll(s, road, tex.road, kRoadTpm, kRoadTpm, {256.0 - 0.5, 0});
  b.AddStatic(road);
  for (bool right : {false, true}) {
    BoxPart ground = right ? AxisBox(kRoadRight, 90, 0, 1, z_min - 100, z_max + 100)
                           : AxisBox(-90, kRoadLeft, 0, 1, z_min - 100, z_max + 100);
    TileAll(s, ground, tex.asphalt, 40, 40);
    b.AddStatic(ground);
  }
  std::vector<double> cuts{z_min - 100};
  for (double c : side_streets) cuts.insert(cuts.end(), {c - kSideStreetHalf, c + kSideStreetHalf});
  cuts.push_back(z_max + 100);
  for (bool right : {false, true}) {
    const double x0 = right ? kRoadRight : kFacadeLeft, x1 = right ? kFacadeRight : kRoadLeft;
    for (size_t i = 0; i + 1 < cuts.size(); i += 2) {
      BoxPart walk = AxisBox(x0, x1, -kCurb, 0, cuts[i], cuts[i + 1]);
      TileAll(s, walk, tex.paving, 160, 160);
      for (BoxFace f : {kPosX, kNegX, kPosZ, kNegZ}) walk.faces[f] = TiledFace(s, tex.concrete, f, false, 128, 128);
      b.AddStatic(walk);
    }
    for (size_t i = 0; i + 1 < cuts.size(); i += 2) {
      for (double z = cuts[i]; z < cuts[i + 1] - 1.0;) {
        const double w = std::min(rng.Uniform(8, 18), cuts[i + 1] - z);
        AddBuilding(b, rng, tex, right, z, z + w, rng.Uniform(9, 24));
        z += w;
      }
    }
    // Buildings closing the side streets.
    for (double c : side_streets) {
      const double xa = right ? 42.0 : -54.0;
      BoxPart back = AxisBox(xa, xa + 12.0, -rng.Uniform(10, 25), 0, c - 10, c + 10);
      TileAll(s, back, tex.facades[rng.UniformInt(0, 3)], kFacadeTpm, kFacadeTpm);
      b.AddStatic(back);
    }
  }
  BoxPart end = AxisBox(-90, 90, -30, 0, z_max, z_max + 10);
  TileAll(s, end, tex.facades[0], kFacadeTpm / 2, kFacadeTpm / 2);
  b.AddStatic(end);
}

void AddClutter(SceneBuilder& b, Rng& rng, const WorldTextures& tex, double z_min, double z_max,
                const std::vector<double>& side_streets) {
  const Scene& s = b.scene();
  for (bool right : {false, true}) {
    const double pole_x = right ? kRoadRight + 0.35 : kRoadLeft - 0.35;
    for (double z = z_min + rng.Uniform(0, 10); z < z_max; z += rng.Uniform(12, 25)) {
      if (NearAny(z, side_streets, kSideStreetHalf + 1)) continue;
      BoxPart pole = AxisBox(pole_x - 0.06, pole_x + 0.06, -4.6, -kCurb, z - 0.06, z + 0.06);
      TileAll(s, pole, tex.pole, 200, 200);
      b.AddStatic(pole);
      if (rng.Uniform() < 0.5) {
        BoxPart sign = AxisBox(pole_x - 0.03, pole_x + 0.03, -4.5, -3.7, z - 0.4, z + 0.4);
        FitAll(s, sign, tex.sign);
        b.AddStatic(sign);
      }
    }
    const double wall_x = right ? kFacadeRight : kFacadeLeft;
    const double dir = right ? -1.0 : 1.0;  // from the facade toward the street
    for (double z = z_min + rng.Uniform(0, 15); z < z_max; z += rng.Uniform(8, 30)) {
      if (NearAny(z, side_streets, kSideStreetHalf + 2)) continue;
      if (rng.Uniform() < 0.5) {
        const double x = wall_x + dir * 0.5;
        BoxPart bin = AxisBox(x - 0.3, x + 0.3, -kCurb - 1.0, -kCurb, z - 0.3, z + 0.3);
        FitAll(s, bin, tex.bin);
        b.AddStatic(bin);
      } else {
        double y = -kCurb;
        for (int k = rng.UniformInt(1, 3); k > 0; --k) {
          const double e = rng.Uniform(0.4, 0.9);
          const double x = wall_x + dir * (0.1 + e / 2);
          BoxPart box = AxisBox(x - e / 2, x + e / 2, y - e * 0.8, y, z - e / 2, z + e / 2);
          const int t = tex.boxes[rng.UniformInt(0, 1)];
          FitAll(s, box, t);
          b.AddStatic(box);
          y -= e * 0.8;
        }
      }
    }
  }
}

void AddParkedCars(SceneBuilder& b, Rng& rng, const WorldTextures& tex, double z_min, double z_max,
                   const std::vector<double>& side_streets) {
  for (bool right : {false, true}) {
    for (double z = z_min + 5; z < z_max - 20;) {
      const double l = rng.Uniform(3.9, 4.7);
      const bool park = rng.Uniform() < 0.75 && !NearAny(z + l / 2, side_streets, 11.0 + l / 2);
      if (!park) {
        z += rng.Uniform(3, 8);
        continue;
      }
      const Eigen::Vector3d size(l, rng.Uniform(1.7, 1.85), rng.Uniform(1.4, 1.55));
      const double x = (right ? kParkRight : kParkLeft) + rng.Uniform(-0.15, 0.15);
      const double heading = (right ? 0.0 : M_PI) + rng.Uniform(-0.03, 0.03);
      SceneObject car = MakeCar(b.scene(), tex.parked[rng.UniformInt(0, 5)], size);
      const SE3d T_w_o(HeadingRotation(heading), Eigen::Vector3d(x, -size.z() / 2, z + l / 2));
      car.pose = [T_w_o](double) { return T_w_o; };
      b.AddObject(std::move(car));
      z += l + rng.Uniform(1.0, 3.0);
    }
  }
}

// Adds `obj` as a mover along `path` with arclength profile(t - t0), in the scene while the profile runs
// (from t0 + its start) until t0 + to.
void AddMover(SceneBuilder& b, SceneObject obj, PlanarPath path, const SpeedProfile& profile, double t0, double to) {
  obj.mover = true;
  obj.pose = PathPose(std::move(path), profile, -obj.size.z() / 2, t0);
  obj.active_from = t0 + profile.StartTime();
  obj.active_to = t0 + to;
  b.AddObject(std::move(obj));
}

// The movers' own looks, one per role (A, B, C, D), shared by the episodes so that long sequences do not
// grow the texture memory.
struct MoverLooks {
  CarLook a, b, c, d;
};

MoverLooks MakeMoverLooks(SceneBuilder& b, Rng& rng) {
  return {AddCarLook(b, rng, cv::Scalar(30, 30, 170)), AddCarLook(b, rng, cv::Scalar(200, 120, 40)),
          AddCarLook(b, rng, cv::Scalar(215, 215, 210)), AddCarLook(b, rng, cv::Scalar(50, 160, 60))};
}

void AddEpisodeMovers(SceneBuilder& b, const MoverLooks& looks, double t_e, double z_e, double z_next) {
  const Scene& s = b.scene();
  constexpr double kArc6 = 6.0 * M_PI / 2, kArc5 = 5.0 * M_PI / 2;
  constexpr double kSideStart = 45.0;  // movers start and end this far down a side street, out of sight
  // Episode times (s): A stops at I1, B's centre crosses the middle of the road, C and D start turning.
  constexpr double kStopTime = 4.2, kCrossTime = 4.7, kVanTurn = 5.4, kCarDTurn = 6.4;
  auto add = [&](SceneObject obj, PlanarPath path, const SpeedProfile& profile, double to) {
    AddMover(b, std::move(obj), std::move(path), profile, t_e, to);
  };
  // A profile built by `build(t0)` shifted so that it ends at `time`.
  auto ending_at = [](double time, const auto& build) { return build(time - build(0.0).EndTime()); };
  {  // Car A: right turn into the lane from I0, stop at I1, right turn into the next I0.
    const Eigen::Vector3d size(4.4, 1.8, 1.5);
    const double turn_x = kSideStart - 6.0;
    const double lane_z = z_e + kI0 + kLaneOffset + 6.0;
    const double lane_s = turn_x + kArc6;
    const double stop_z = z_e + kI1 - kSideStreetHalf - 2.0 - size.x() / 2;
    const double stop_s = lane_s + stop_z - lane_z;
    const double straight = (z_next + kI0 - kLaneOffset - 6.0) - lane_z;
    const double out_s = lane_s + straight;
    SpeedProfile p = ending_at(kStopTime, [&](double t0) {
      SpeedProfile q(t0, 0.0, 9.0);
      q.HoldUntil(turn_x - 11.25)
          .Ramp(1.5, 6.0)
          .Hold(kArc6 / 6.0)
          .Ramp(1.6, 9.0)
          .HoldUntil(stop_s - 13.5)
          .Ramp(3.0, 0.0);
      return q;
    });
    p.Hold(1.0).Ramp(2.7, 12.0).HoldUntil(out_s - 13.5).Ramp(1.5, 6.0).Hold(kArc6 / 6.0).Ramp(2.0, 10.0);
    PlanarPath path({kSideStart, z_e + kI0 + kLaneOffset}, -M_PI / 2);
    path.Straight(turn_x).Arc(6.0, M_PI / 2).Straight(straight).Arc(6.0, M_PI / 2).Straight(200.0);
    add(MakeCar(s, looks.a, size), path, p, p.TimeAt(out_s + kArc6 + turn_x));
  }
  const Eigen::Vector2d left_start(-kSideStart, z_e + kI1 - kLaneOffset);
  {  // Car B: straight across I1, left to right.
    const double speed = 8.0;
    SpeedProfile p(kCrossTime - (kSideStart - kLaneOffset) / speed, 0.0, speed);
    p.Hold(2.0 * kSideStart / speed);
    PlanarPath path(left_start, M_PI / 2);
    path.Straight(2.0 * kSideStart);
    add(MakeCar(s, looks.b, Eigen::Vector3d(4.2, 1.75, 1.45)), path, p, p.EndTime());
  }
  const double turn_x = -3.6 - 5.0;  // start of a right turn into the oncoming lane
  const double to_turn = turn_x + kSideStart;
  {  // Van C: behind B out of the left street of I1, right turn toward the camera.
    SpeedProfile p = ending_at(kVanTurn, [&](double t0) {
      SpeedProfile q(t0, 0.0, 8.0);
      q.HoldUntil(to_turn - 9.75).Ramp(1.5, 5.0);
      return q;
    });
    p.Hold(kArc5 / 5.0).Ramp(2.0, 10.0);
    PlanarPath path(left_start, M_PI / 2);
    path.Straight(to_turn).Arc(5.0, M_PI / 2).Straight(300.0);
    add(MakeCar(s, looks.c, Eigen::Vector3d(5.2, 2.0, 2.4), io::ObjectClass::kVan), path, p, 10.5);
  }
  {  // Car D: out of the left street of the next I0, toward the camera behind C.
    SpeedProfile p = ending_at(kCarDTurn, [&](double t0) {
      SpeedProfile q(t0, 0.0, 9.0);
      q.HoldUntil(to_turn - 11.25).Ramp(1.5, 6.0);
      return q;
    });
    p.Hold(kArc5 / 6.0).Ramp(2.0, 11.0);
    PlanarPath path({-kSideStart, z_next + kI0 - kLaneOffset}, M_PI / 2);
    path.Straight(to_turn).Arc(5.0, M_PI / 2).Straight(300.0);
    add(MakeCar(s, looks.d, Eigen::Vector3d(4.5, 1.8, 1.5)), path, p, 12.0);
  }
}

// The KITTI-like grey stereo camera of both street presets (their rig trajectory and scene are left empty).
Preset KittiLikeRig() {
  Preset p;
  p.camera.width = 1242;
  p.camera.height = 375;
  p.camera.fx = p.camera.fy = 718.856;
  p.camera.cx = 607.1928;
  p.camera.cy = 185.2157;
  p.baseline_m = 0.54;
  p.rate_hz = 10.0;
  p.max_depth_m = 200.0;
  p.depth_scale = 256.0;
  p.colour = false;
  return p;
}

// The junction's rig: the driving rig's shakes, straight down the lane at 8 m/s, below 1.5 m/s from 3.5 to
// 6.5 s and creeping at ~0.4 m/s from 4 to 6 s (four overlapping speed dips make a flat bottom) while the
// traffic crosses.
RigTrajectory JunctionRig() {
  RigTrajectory rig = DrivingRig(0);
  rig.z = Signal();
  rig.z.Linear(8.0);
  for (double centre : {3.5, 4.5, 5.5, 6.5}) rig.z.GaussianDip(5.35, centre, 0.8);
  rig.x = Signal();
  return rig;
}

// Traffic across the junction at z_c while the camera waits at z_s (both world z), as times of the
// junction preset (s): the bus fills up to ~60 % of the image as it passes 10 m ahead.
void AddJunctionMovers(SceneBuilder& b, Rng& rng, const MoverLooks& looks, double z_s, double z_c) {
  const Scene& s = b.scene();
  constexpr double kSideStart = 45.0;  // out of sight down the cross street
  const double near_lane = z_c - kLaneOffset, far_lane = z_c + kLaneOffset;
  // The bus carries advertising on its sides.
  CarLook bus = AddCarLook(b, rng, cv::Scalar(40, 140, 200));
  bus.body_side = b.Texture(textures::PosterWall(rng, cv::Size(1024, 256), cv::Scalar(40, 140, 200), 6));
  bus.cabin_side = b.Texture(textures::PosterWall(rng, cv::Size(1024, 256), cv::Scalar(40, 140, 200), 6));
  // A mover along `path` at `speed` whose arclength is `s_at` at time `t_at`, in the scene until `to`.
  auto add = [&](SceneObject obj, PlanarPath path, double speed, double s_at, double t_at, double to) {
    SpeedProfile profile(t_at - s_at / speed, 0.0, speed);
    profile.Hold(to - profile.StartTime());
    AddMover(b, std::move(obj), std::move(path), profile, 0.0, to);
  };
  {  // Bus: left to right in the near lane, its centre ahead of the camera at 5.0 s.
    PlanarPath path({-kSideStart, near_lane}, M_PI / 2);
    path.Straight(2.0 * kSideStart);
    add(MakeCar(s, bus, Eigen::Vector3d(12.0, 2.55, 3.4), io::ObjectClass::kBus), path, 7.0, kSideStart, 5.0,
        5.0 + kSideStart / 7.0);
  }
  {  // Van: right to left in the far lane, ahead of the camera at 4.4 s, half hidden by the bus.
    PlanarPath path({kSideStart, far_lane}, -M_PI / 2);
    path.Straight(2.0 * kSideStart);
    add(MakeCar(s, looks.b, Eigen::Vector3d(5.2, 2.0, 2.4), io::ObjectClass::kVan), path, 8.0, kSideStart, 4.4,
        4.4 + kSideStart / 8.0);
  }
  {  // Car E: behind the bus in the near lane (3 m gap), ahead of the camera at 6.46 s.
    PlanarPath path({-kSideStart, near_lane}, M_PI / 2);
    path.Straight(2.0 * kSideStart);
    add(MakeCar(s, looks.a, Eigen::Vector3d(4.4, 1.8, 1.5)), path, 7.0, kSideStart, 6.46, 6.46 + kSideStart / 7.0);
  }
  {  // Car F: behind the van in the far lane, turns left into the oncoming lane and passes the camera.
    const double turn_x = -3.6 + 5.0;  // a left turn of radius 5 m ends in the oncoming lane's centre
    PlanarPath path({kSideStart, far_lane}, -M_PI / 2);
    path.Straight(kSideStart - turn_x).Arc(5.0, -M_PI / 2).Straight(300.0);
    const double s_passing = (kSideStart - turn_x) + 5.0 * M_PI / 2 + (far_lane - 5.0 - z_s);
    add(MakeCar(s, looks.d, Eigen::Vector3d(4.5, 1.8, 1.5)), path, 8.0, s_passing, 8.6, 8.6 + 40.0 / 8.0);
  }
}

// The static world of both street presets between z_min and z_max: its textures first, then the street with
// its side streets, buildings, clutter and parked cars.
void AddWorld(SceneBuilder& b, uint64_t seed, double z_min, double z_max, const std::vector<double>& side_streets) {
  Rng tex_rng(MixSeed(seed, kWorldTextures)), layout(MixSeed(seed, kLayout));
  const WorldTextures tex = MakeWorldTextures(b, tex_rng);
  b.scene().sky_texture = tex.sky;
  AddStreet(b, layout, tex, z_min, z_max, side_streets);
  AddClutter(b, layout, tex, z_min, z_max, side_streets);
  AddParkedCars(b, layout, tex, z_min, z_max, side_streets);
}

}  // namespace

Preset BuildJunction(bool with_movers, uint64_t seed, int frames) {
  Preset p = KittiLikeRig();
  p.rig = JunctionRig();
  const double duration_s = (frames - 1) / p.rate_hz;
  const double z_s = p.rig.z.Eval(5.0).f;   // where the camera waits
  const double z_c = z_s + 10.0 + kLaneOffset;  // the cross street: its near lane 10 m ahead

  SceneBuilder b(!p.colour);
  AddWorld(b, seed, -60.0, std::max(p.rig.z.Eval(duration_s).f + 250.0, z_c + 100.0), {z_c});
  if (with_movers) {
    Rng mover_rng(MixSeed(seed, kMoverTextures));
    AddJunctionMovers(b, mover_rng, MakeMoverLooks(b, mover_rng), z_s, z_c);
  }
  p.scene = std::move(b.scene());
  return p;
}

Preset BuildDriving(bool with_movers, uint64_t seed, int frames) {
  Preset p = KittiLikeRig();
  const double duration_s = (frames - 1) / p.rate_hz;
  const int episodes = static_cast<int>(std::ceil(duration_s / kEpisode)) + 1;
  p.rig = DrivingRig(episodes);

  SceneBuilder b(!p.colour);
  std::vector<double> episode_z;
  for (int e = 0; e <= episodes; ++e) episode_z.push_back(p.rig.z.Eval(e * kEpisode).f);
  std::vector<double> side_streets;
  for (double z : episode_z) side_streets.insert(side_streets.end(), {z + kI0, z + kI1});
  AddWorld(b, seed, -60.0, std::max(p.rig.z.Eval(duration_s).f + 250.0, side_streets.back() + 40.0), side_streets);
  if (with_movers) {
    Rng mover_rng(MixSeed(seed, kMoverTextures));
    const MoverLooks looks = MakeMoverLooks(b, mover_rng);
    for (int e = 0; e < episodes; ++e) AddEpisodeMovers(b, looks, e * kEpisode, episode_z[e], episode_z[e + 1]);
  }
  p.scene = std::move(b.scene());
  return p;
}

}  // namespace dynoflow::synth::internal
