#include "dynoflow/synth/presets.h"

#include <cmath>

#include "dynoflow/common/check.h"

namespace dynoflow::synth {

using geometry::SE3d;

Preset BuildPreset(const std::string& base, bool with_movers, uint64_t seed, int frames) {
  if (base == "driving") return internal::BuildDriving(with_movers, seed, frames);
  if (base == "junction") return internal::BuildJunction(with_movers, seed, frames);
  if (base == "indoor") return internal::BuildIndoor(with_movers, seed);
  DYNOFLOW_CHECK(base == "aerial") << "unknown preset " << base;
  return internal::BuildAerial(with_movers, seed);
}

namespace internal {

SE3d DefaultTbc() {
  Eigen::Matrix3d R_b_c;
  // Camera x (right) = body -y, camera y (down) = body -z, camera z (forward) = body x.
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const geometry::SO3d misalignment = geometry::SO3d::Exp(Eigen::Vector3d(0.006, -0.004, 0.009));
  return SE3d(misalignment.matrix() * R_b_c, Eigen::Vector3d(0.05, -0.03, 0.02));
}

BoxPart& SceneBuilder::AddStatic(BoxPart part) {
  scene_.objects.front().parts.push_back(std::move(part));
  return scene_.objects.front().parts.back();
}

SceneObject& SceneBuilder::AddObject(SceneObject object) {
  object.id = ObjectId(static_cast<int64_t>(scene_.objects.size()));
  scene_.objects.push_back(std::move(object));
  return scene_.objects.back();
}

BoxPart AxisBox(double x0, double x1, double y0, double y1, double z0, double z1) {
  DYNOFLOW_CHECK(x0 < x1 && y0 < y1 && z0 < z1) << "empty box";
  BoxPart p;
  p.half_size = 0.5 * Eigen::Vector3d(x1 - x0, y1 - y0, z1 - z0);
  p.T_o_p = SE3d(geometry::SO3d(), 0.5 * Eigen::Vector3d(x0 + x1, y0 + y1, z0 + z1));
  return p;
}

void TileAll(const Scene& scene, BoxPart& part, int texture, double tpm_u, double tpm_v,
             const Eigen::Vector2d& offset) {
  for (int f = 0; f < 6; ++f) {
    part.faces[f] = TiledFace(scene, texture, static_cast<BoxFace>(f), part.inside, tpm_u, tpm_v, offset);
  }
}

void FitAll(const Scene& scene, BoxPart& part, int texture) {
  for (int f = 0; f < 6; ++f) {
    part.faces[f] = FittedFace(scene, texture, static_cast<BoxFace>(f), part.inside, part.half_size);
  }
}

CarLook AddCarLook(SceneBuilder& b, Rng& rng, cv::Scalar paint) {
  const textures::CarTextureSet t = textures::Car(rng, paint);
  return {b.Texture(t.body_side),   b.Texture(t.body_front), b.Texture(t.body_rear), b.Texture(t.cabin_side),
          b.Texture(t.cabin_front), b.Texture(t.cabin_rear), b.Texture(t.roof)};
}

SceneObject MakeCar(const Scene& scene, const CarLook& look, const Eigen::Vector3d& size, io::ObjectClass cls) {
  const bool van = cls == io::ObjectClass::kVan || cls == io::ObjectClass::kBus;
  const double l = size.x(), w = size.y(), h = size.z();
  const double body_h = (van ? 0.45 : 0.5) * h, cabin_h = h - body_h;
  const double cabin_l = (van ? 0.78 : 0.55) * l;
  SceneObject car;
  car.cls = cls;
  car.size = size;
  // Object frame: x forward, y down, z = x cross y (to the left); the body sits on the ground (y = h/2).
  BoxPart body;
  body.half_size = Eigen::Vector3d(l / 2, body_h / 2, w / 2);
  body.T_o_p = SE3d(geometry::SO3d(), Eigen::Vector3d(0, h / 2 - body_h / 2, 0));
  BoxPart cabin;
  cabin.half_size = Eigen::Vector3d(cabin_l / 2, cabin_h / 2, 0.46 * w);
  cabin.T_o_p = SE3d(geometry::SO3d(), Eigen::Vector3d((van ? -0.1 : -0.06) * l, -h / 2 + cabin_h / 2, 0));
  auto fit = [&](BoxPart& p, BoxFace f, int tex) { p.faces[f] = FittedFace(scene, tex, f, false, p.half_size); };
  fit(body, kPosX, look.body_front);
  fit(body, kNegX, look.body_rear);
  fit(body, kPosZ, look.body_side);
  fit(body, kNegZ, look.body_side);
  fit(body, kPosY, look.roof);
  fit(body, kNegY, look.roof);
  fit(cabin, kPosX, look.cabin_front);
  fit(cabin, kNegX, look.cabin_rear);
  fit(cabin, kPosZ, look.cabin_side);
  fit(cabin, kNegZ, look.cabin_side);
  fit(cabin, kPosY, look.roof);
  fit(cabin, kNegY, look.roof);
  car.parts = {body, cabin};
  return car;
}

SceneObject MakePerson(SceneBuilder& b, Rng& rng) {
  const textures::PersonTextureSet t = textures::Person(rng);
  const int front = b.Texture(t.front), back = b.Texture(t.back), side = b.Texture(t.side), top = b.Texture(t.top);
  SceneObject person;
  person.cls = io::ObjectClass::kPedestrian;
  person.size = Eigen::Vector3d(0.4, 0.5, 1.7);
  BoxPart box;
  box.half_size = Eigen::Vector3d(0.2, 0.85, 0.25);
  const Scene& scene = b.scene();
  auto fit = [&](BoxFace f, int tex) { box.faces[f] = FittedFace(scene, tex, f, false, box.half_size); };
  fit(kPosX, front);
  fit(kNegX, back);
  fit(kPosZ, side);
  fit(kNegZ, side);
  fit(kPosY, top);
  fit(kNegY, top);
  person.parts = {box};
  return person;
}

std::function<SE3d(double)> PathPose(PlanarPath path, SpeedProfile profile, double y_centre, double t0) {
  return [path = std::move(path), profile = std::move(profile), y_centre, t0](double t) {
    const PlanarPose p = path.At(profile.At(t - t0));
    return SE3d(HeadingRotation(p.heading), Eigen::Vector3d(p.xz.x(), y_centre, p.xz.y()));
  };
}

}  // namespace internal
}  // namespace dynoflow::synth
