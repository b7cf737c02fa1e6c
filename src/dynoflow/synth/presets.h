#pragma once
// The preset worlds (driving, indoor, aerial): sensors, camera path, static world and movers. Internal to
// the generator; see generator.h for what each preset contains.

#include <functional>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "dynoflow/geometry/camera.h"
#include "dynoflow/synth/motion.h"
#include "dynoflow/synth/random.h"
#include "dynoflow/synth/scene.h"

namespace dynoflow::synth {

struct Preset {
  geometry::PinholeCamera camera;
  std::optional<double> baseline_m;  // rectified stereo when set
  double rate_hz = 10.0;
  double max_depth_m = 100.0;  // depth beyond is written as 0 (invalid), like a sensor's range
  double depth_scale = 256.0;  // for the 16-bit depth files
  bool colour = false;         // BGR images, else grey
  RigTrajectory rig;
  Scene scene;
};

// The preset `base` ("driving", "indoor", "aerial") for `frames` frames, with or without movers. The
// static world, camera path and parked objects do not depend on `with_movers`.
Preset BuildPreset(const std::string& base, bool with_movers, uint64_t seed, int frames);

namespace internal {

// Random streams of a preset, kept apart so that the static variant draws the same world.
enum Stream : uint64_t { kWorldTextures = 1, kLayout = 2, kMoverTextures = 3 };

// The IMU sits 5 cm behind, 3 cm left of and 2 cm below the camera, axes x forward, y left, z up, with a
// small misalignment, the same in every preset.
geometry::SE3d DefaultTbc();

// Collects textures (converted to grey for grey presets) and objects.
class SceneBuilder {
 public:
  explicit SceneBuilder(bool grey) : grey_(grey) { scene_.objects.emplace_back(); }
  Scene& scene() { return scene_; }
  const Scene& scene() const { return scene_; }
  int Texture(const cv::Mat& bgr) { return scene_.AddTexture(bgr, grey_); }
  // Adds a part of the static world.
  BoxPart& AddStatic(BoxPart part);
  // Adds an object with the next id (ids are 1, 2, ... in the order of adding).
  SceneObject& AddObject(SceneObject object);

 private:
  bool grey_;
  Scene scene_;
};

// An axis-aligned box of the static world from its extents (x0 < x1, y0 < y1, z0 < z1), metres.
BoxPart AxisBox(double x0, double x1, double y0, double y1, double z0, double z1);
// Every face tiled by one texture (texels per metre along u and v, offset in texels).
void TileAll(const Scene& scene, BoxPart& part, int texture, double tpm_u, double tpm_v,
             const Eigen::Vector2d& offset = Eigen::Vector2d::Zero());
// Every face covered once by one texture.
void FitAll(const Scene& scene, BoxPart& part, int texture);

// Texture ids of a car's faces in the scene.
struct CarLook {
  int body_side, body_front, body_rear, cabin_side, cabin_front, cabin_rear, roof;
};
CarLook AddCarLook(SceneBuilder& b, Rng& rng, cv::Scalar paint);
// A car (two boxes: body and cabin) of size (length, width, height); vans have a longer, taller cabin.
SceneObject MakeCar(const Scene& scene, const CarLook& look, const Eigen::Vector3d& size,
                    io::ObjectClass cls = io::ObjectClass::kCar);
// A person-sized box (0.4 long, 0.5 wide, 1.7 m tall) with its own textures.
SceneObject MakePerson(SceneBuilder& b, Rng& rng);

// T_w_o(t) for an upright object whose box centre moves along `path` at y = y_centre, with arclength
// `profile` of (t - t0).
std::function<geometry::SE3d(double)> PathPose(PlanarPath path, SpeedProfile profile, double y_centre, double t0);

Preset BuildDriving(bool with_movers, uint64_t seed, int frames);
// The driving street with one junction, where the camera slows almost to a stop while a bus, a van and
// two cars cross in front of it (the movers dominate the view), then drives on.
Preset BuildJunction(bool with_movers, uint64_t seed, int frames);
Preset BuildIndoor(bool with_movers, uint64_t seed);
Preset BuildAerial(bool with_movers, uint64_t seed);

}  // namespace internal
}  // namespace dynoflow::synth
