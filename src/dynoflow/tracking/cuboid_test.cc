#include "dynoflow/tracking/cuboid.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <tuple>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "dynoflow/tracking/size_priors.h"

namespace dynoflow::tracking {
namespace {

using geometry::SE3d;

constexpr double kPi = std::numbers::pi;

// KITTI's left colour camera (sequence 0001 calibration, rounded).
geometry::PinholeCamera KittiCamera() {
  geometry::PinholeCamera c;
  c.width = 1242;
  c.height = 375;
  c.fx = c.fy = 721.5377;
  c.cx = 609.5593;
  c.cy = 172.854;
  return c;
}

// Angle difference modulo pi (a box without heading is symmetric).
double AxisAngleDiff(double a, double b) {
  double d = std::fmod(std::abs(a - b), kPi);
  return std::min(d, kPi - d);
}
double AngleDiff(double a, double b) { return std::abs(std::remainder(a - b, 2 * kPi)); }

TEST(CuboidTest, CornersSpanTheSize) {
  const auto corners = CuboidCorners(Eigen::Vector3d(4, 2, 1.5));  // l, w, h
  Eigen::Vector3d lo = corners[0], hi = corners[0];
  for (const auto& c : corners) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  EXPECT_EQ(hi - lo, Eigen::Vector3d(4, 1.5, 2));  // x: length, y: height, z: width
  EXPECT_EQ(lo + hi, Eigen::Vector3d::Zero());
}

TEST(CuboidTest, ProjectKnownCube) {
  geometry::PinholeCamera c;
  c.width = 100;
  c.height = 100;
  c.fx = c.fy = 100;
  c.cx = c.cy = 50;
  const SE3d T_c_o(geometry::SO3d(), Eigen::Vector3d(0, 0, 10));
  const std::optional<cv::Rect2d> box = ProjectCuboid(T_c_o, Eigen::Vector3d(2, 2, 2), c);
  ASSERT_TRUE(box.has_value());
  // Nearest face at z = 9, half size 1: u in 50 +- 100 / 9, shifted by half a pixel into box coordinates.
  EXPECT_NEAR(box->x, 50.5 - 100.0 / 9.0, 1e-12);
  EXPECT_NEAR(box->width, 200.0 / 9.0, 1e-12);
  EXPECT_NEAR(box->y, 50.5 - 100.0 / 9.0, 1e-12);
  // Clipped at the image border, and nothing behind the camera.
  const std::optional<cv::Rect2d> clipped = ProjectCuboid(SE3d(geometry::SO3d(), Eigen::Vector3d(5, 0, 10)),
                                                          Eigen::Vector3d(2, 2, 2), c);
  ASSERT_TRUE(clipped.has_value());
  EXPECT_DOUBLE_EQ(clipped->x + clipped->width, 100.0);
  EXPECT_FALSE(ProjectCuboid(SE3d(geometry::SO3d(), Eigen::Vector3d(0, 0, 0.5)), Eigen::Vector3d(2, 2, 2), c));
}

TEST(CuboidTest, GroundRotationIsOrthonormalWithYDown) {
  EXPECT_LT((GroundRotation(Eigen::Vector3d(0, -1, 0)) - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  const Eigen::Vector3d up = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, -1, 0);
  const Eigen::Matrix3d R = GroundRotation(up);
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT((R.col(1) + up).norm(), 1e-12);
  // World with z up (EuRoC, TUM): y_g points down, x_g stays x.
  const Eigen::Matrix3d Rz = GroundRotation(Eigen::Vector3d(0, 0, 1));
  EXPECT_LT((Rz.col(0) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((Rz.col(1) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
}

// Points sampled uniformly on the surface of a box, with noise.
std::vector<Eigen::Vector3d> SurfacePoints(const SE3d& T_x_o, const Eigen::Vector3d& size_lwh, int n, double sigma,
                                           std::mt19937& rng) {
  const Eigen::Vector3d e(size_lwh.x(), size_lwh.z(), size_lwh.y());  // extents along object x, y, z
  const double areas[3] = {e.y() * e.z(), e.x() * e.z(), e.x() * e.y()};  // faces normal to x, y, z
  std::discrete_distribution<int> face({areas[0], areas[1], areas[2]});
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::normal_distribution<double> noise(0.0, sigma);
  std::bernoulli_distribution side(0.5);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const int f = face(rng);
    Eigen::Vector3d p(u(rng) * e.x(), u(rng) * e.y(), u(rng) * e.z());
    p[f] = (side(rng) ? 0.5 : -0.5) * e[f];
    points.push_back(T_x_o * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  return points;
}

TEST(CuboidTest, FitToNoisySurfacePointsRecoversBox) {
  std::mt19937 rng(11);
  // A camera pitched down by 5 deg: the ground normal is tilted in its frame.
  const Eigen::Vector3d up_c = Eigen::AngleAxisd(0.087, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, -1, 0);
  const Eigen::Vector3d size(4.2, 1.8, 1.5);
  const double yaw = 0.6;
  const SE3d T_c_o(GroundYawRotation(up_c, yaw), Eigen::Vector3d(3.0, 1.0, 15.0));
  std::vector<Eigen::Vector3d> points = SurfacePoints(T_c_o, size, 3000, 0.01, rng);
  // 1 % gross outliers (e.g. background points leaking into the object mask).
  std::uniform_real_distribution<double> far(-4.0, 4.0);
  for (int i = 0; i < 30; ++i) points.push_back(T_c_o.translation() + Eigen::Vector3d(far(rng), far(rng), far(rng)) * 3.0);

  for (const bool with_heading : {false, true}) {
    std::optional<Eigen::Vector3d> heading;
    if (with_heading) heading = T_c_o.so3() * Eigen::Vector3d(2.0, 0.0, 0.0);  // motion direction
    PointCuboidOptions options;
    options.percentile = 0.02;
    const Expected<Cuboid> fit = FitCuboidToPoints(points, up_c, heading, options);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    EXPECT_LT((fit->T_x_o.translation() - T_c_o.translation()).norm(), 0.05);
    EXPECT_LT((fit->size - size).cwiseAbs().maxCoeff(), 0.06) << fit->size.transpose();
    // The box stands on the ground: its y axis is the down direction.
    EXPECT_LT((fit->T_x_o.so3() * Eigen::Vector3d::UnitY() + up_c).norm(), 1e-9);
    const Eigen::Vector3d x_fit = fit->T_x_o.so3() * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d x_true = T_c_o.so3() * Eigen::Vector3d::UnitX();
    if (with_heading) {
      EXPECT_GT(x_fit.dot(x_true), std::cos(1e-6));  // exactly the heading
    } else {
      EXPECT_GT(std::abs(x_fit.dot(x_true)), std::cos(1.0 * kPi / 180));  // within 1 deg, up to the sign
    }
  }
}

// Seen from a corner, only two faces have points: an L on the ground. Its rectangle and the one along the
// L's hypotenuse have the same area (a right triangle's), so the minimum-area rectangle may pick either;
// the edge closeness finds the box.
TEST(CuboidTest, FitToTwoSeenFacesFindsTheLShape) {
  std::mt19937 rng(5);
  const Eigen::Vector3d up_c(0, -1, 0);
  const Eigen::Vector3d size(3.0, 1.5, 1.4);
  for (const double yaw : {0.5, 0.8, 1.2, -0.7, 2.0}) {
    SCOPED_TRACE(yaw);
    const SE3d T_c_o(GroundYawRotation(up_c, yaw), Eigen::Vector3d(1.0, 0.5, 8.0));
    // Keep the faces whose outward normal points towards the camera (at the origin).
    std::vector<Eigen::Vector3d> seen;
    for (const Eigen::Vector3d& p : SurfacePoints(T_c_o, size, 4000, 0.01, rng)) {
      const Eigen::Vector3d p_o = T_c_o.inverse() * p;
      const Eigen::Vector3d half(size.x() / 2, size.z() / 2, size.y() / 2);
      int face = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::abs(std::abs(p_o[k]) - half[k]) < std::abs(std::abs(p_o[face]) - half[face])) face = k;
      }
      if (face == 1) continue;  // top and bottom
      Eigen::Vector3d n_o = Eigen::Vector3d::Zero();
      n_o[face] = p_o[face] > 0 ? 1.0 : -1.0;
      if ((T_c_o.so3() * n_o).dot(-p) > 0) seen.push_back(p);
    }
    const Expected<Cuboid> fit = FitCuboidToPoints(seen, up_c);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    const Eigen::Vector3d x_fit = fit->T_x_o.so3() * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d x_true = T_c_o.so3() * Eigen::Vector3d::UnitX();
    EXPECT_GT(std::abs(x_fit.dot(x_true)), std::cos(1.0 * kPi / 180));
    EXPECT_LT((fit->size - size).cwiseAbs().maxCoeff(), 0.1) << fit->size.transpose();
    EXPECT_LT((fit->T_x_o.translation() - T_c_o.translation()).norm(), 0.1);
  }
}

// The ends of noisy values: quantiles lie ~2.3 sigma out of a face seen head-on, the blurred-uniform ends
// do not; a side seen along its length keeps its ends, also with a few of a face's values piled up at one
// of them, but not when the face holds most of them.
TEST(CuboidTest, BlurredUniformEndsSeeThroughTheNoise) {
  std::mt19937 rng(11);
  std::normal_distribution<double> unit;
  std::vector<double> x, sigma;
  const auto add = [&](int n, double from, double to, double s) {
    std::uniform_real_distribution<double> along(from, to);
    for (int i = 0; i < n; ++i) {
      x.push_back((from == to ? from : along(rng)) + s * unit(rng));
      sigma.push_back(s);
    }
  };
  add(600, 22.0, 22.0, 1.5);  // a face 22 m away seen head-on through stereo noise
  auto [a, b] = BlurredUniformEnds(x, sigma, 0.05, 300);
  // The likelihood hardly tells a width below the noise from none: the ends scatter about the face by up
  // to about the noise, their middle is the face.
  EXPECT_NEAR((a + b) / 2, 22.0, 0.2);
  EXPECT_GT(a, 22.0 - 1.5);
  EXPECT_LT(b, 22.0 + 1.5);
  std::vector<double> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_LT(sorted[6], 22.0 - 3.0);  // the 1 % quantile

  // A side seen along its length: 1000 values, so that each end has ~50 within the noise of it.
  x.clear(), sigma.clear();
  add(4000, 0.0, 4.0, 0.2);
  std::tie(a, b) = BlurredUniformEnds(x, sigma, 0.05, 1000);
  EXPECT_NEAR(a, 0.0, 0.1);
  EXPECT_NEAR(b, 4.0, 0.1);
  add(400, 0.0, 0.0, 0.2);  // and a face at its near end with a tenth of the values: the side still counts
  std::tie(a, b) = BlurredUniformEnds(x, sigma, 0.05, 1000);
  EXPECT_NEAR(a, 0.0, 0.3);
  EXPECT_NEAR(b, 4.0, 0.15);
  add(8000, 0.0, 0.0, 0.2);  // a face with most of the values draws both ends in
  std::tie(a, b) = BlurredUniformEnds(x, sigma, 0.05, 300);
  EXPECT_NEAR((a + b) / 2, 0.0, 0.2);
  EXPECT_LT(b, 1.0);
}

// The back face of a car 25 m ahead and 6 m to the side, seen through stereo depth noise (1 m along the
// rays): the rays cross the car's width at a slant, so the quantiles widen it and move it; through the
// points' noise the box keeps its width and lateral place.
TEST(CuboidTest, FitThroughPointNoiseKeepsTheWidthAcrossSlantedRays) {
  std::mt19937 rng(5);
  std::normal_distribution<double> unit;
  std::uniform_real_distribution<double> across(-0.9, 0.9), up(-0.75, 0.75);
  const Eigen::Vector3d centre(-6.0, 0.0, 25.0);  // the back face's centre; the car points along +z
  std::vector<Eigen::Vector3d> points;
  std::vector<PointNoise> noise;
  for (int i = 0; i < 1500; ++i) {
    const Eigen::Vector3d p = centre + Eigen::Vector3d(across(rng), up(rng), 0.0);
    const Eigen::Vector3d ray = p.normalized();
    points.push_back(p + 1.0 * unit(rng) * ray);
    noise.push_back({1.0, ray});
  }
  const Eigen::Vector3d up_c(0, -1, 0), heading(0, 0, 1);
  const auto quantiles = FitCuboidToPoints(points, up_c, heading);
  const auto through_noise = FitCuboidToPoints(points, up_c, heading, {}, &noise);
  ASSERT_TRUE(quantiles.ok() && through_noise.ok());
  // Width: size y; lateral place: x.
  EXPECT_GT(quantiles->size.y(), 1.8 + 0.3);
  EXPECT_NEAR(through_noise->size.y(), 1.8, 0.15);
  EXPECT_NEAR(through_noise->T_x_o.translation().x(), centre.x(), 0.1);
  EXPECT_NEAR(through_noise->size.z(), 1.5, 0.05);  // the height keeps its quantiles
}

TEST(CuboidTest, FitToPointsNeedsEnoughPoints) {
  const std::vector<Eigen::Vector3d> few(5, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(FitCuboidToPoints(few, Eigen::Vector3d(0, -1, 0)).ok());
  std::mt19937 rng(1);
  const auto points = SurfacePoints(SE3d(), Eigen::Vector3d(4, 2, 1.5), 100, 0.0, rng);
  EXPECT_FALSE(FitCuboidToPoints(points, Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 1, 0)).ok());
}

// A car standing on the ground 1.65 m below a level KITTI camera.
SE3d CarOnGround(const Eigen::Vector3d& size, double x, double z, double ry) {
  return SE3d(GroundYawRotation(Eigen::Vector3d(0, -1, 0), ry), Eigen::Vector3d(x, 1.65 - size.z() / 2, z));
}

TEST(CuboidTest, MonocularFitWithKnownYawRecoversCentre) {
  const geometry::PinholeCamera camera = KittiCamera();
  const Eigen::Vector3d size = ClassSizePrior(io::ObjectClass::kCar)->size;
  for (const auto& [x, z, ry] : {std::tuple{3.0, 15.0, 0.5}, {-6.0, 25.0, -1.2}, {1.0, 8.0, 3.0}}) {
    const SE3d T_c_o = CarOnGround(size, x, z, ry);
    const cv::Rect2d box = *ProjectCuboid(T_c_o, size, camera);
    const Expected<MonocularCuboid> fit = FitCuboidMonocular(box, size, camera, GroundPlane{}, ry);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    EXPECT_LT((fit->cuboid.T_x_o.translation() - T_c_o.translation()).norm(), 1e-4) << x << " " << z;
    EXPECT_LT(fit->rms_px, 1e-3);
    EXPECT_NEAR(AngleDiff(fit->yaw, ry), 0.0, 1e-12);
    EXPECT_EQ(fit->fitted_edges, 4);
  }
}

TEST(CuboidTest, MonocularFitSearchesYawToFitTheBox) {
  const geometry::PinholeCamera camera = KittiCamera();
  const Eigen::Vector3d size = ClassSizePrior(io::ObjectClass::kCar)->size;
  std::mt19937 rng(5);
  std::normal_distribution<double> px(0.0, 0.5);
  for (const auto& [x, z, ry] : {std::tuple{3.0, 15.0, 0.5}, {-6.0, 25.0, -1.2}, {4.0, 12.0, 2.2}}) {
    const SE3d T_c_o = CarOnGround(size, x, z, ry);
    const cv::Rect2d exact = *ProjectCuboid(T_c_o, size, camera);
    for (const double noise : {0.0, 1.0}) {
      cv::Rect2d box = exact;
      box.x += noise * px(rng);
      box.y += noise * px(rng);
      box.width += noise * px(rng);
      box.height += noise * px(rng);
      const Expected<MonocularCuboid> fit = FitCuboidMonocular(box, size, camera, GroundPlane{});
      ASSERT_TRUE(fit.ok()) << fit.status().message();
      // The box is fitted (to the noise level).
      EXPECT_LT(fit->rms_px, noise == 0.0 ? 0.05 : 1.0);
      // Four box edges barely constrain the yaw: from an exact box it is the true one or its mirror about the
      // viewing ray (modulo pi), within 3 deg; with 0.5 px of edge noise it is not reliable (10-15 deg, or the
      // mirror), which is why CubeSLAM scores image edges and vanishing points as well. The distance, set by
      // the height prior, stays within 4 % (exact) or 5 % (noisy) of the depth.
      if (noise == 0.0) {
        const double view = std::atan2(x, z);  // azimuth of the viewing ray about y
        const double mirror = 2 * view - ry;
        EXPECT_LT(std::min(AxisAngleDiff(fit->yaw, ry), AxisAngleDiff(fit->yaw, mirror)), 3.0 * kPi / 180)
            << "ry " << ry << " fit " << fit->yaw;
      }
      EXPECT_LT((fit->cuboid.T_x_o.translation() - T_c_o.translation()).norm(), (noise == 0.0 ? 0.04 : 0.05) * z);
    }
  }
}

TEST(CuboidTest, MonocularFitIgnoresTruncatedEdgesAndRejectsBoxesAboveHorizon) {
  const geometry::PinholeCamera camera = KittiCamera();
  const Eigen::Vector3d size = ClassSizePrior(io::ObjectClass::kCar)->size;
  // A car cut by the left image border.
  const SE3d T_c_o = CarOnGround(size, -7.5, 9.0, 0.3);
  const cv::Rect2d box = *ProjectCuboid(T_c_o, size, camera);
  ASSERT_DOUBLE_EQ(box.x, 0.0);
  const Expected<MonocularCuboid> fit = FitCuboidMonocular(box, size, camera, GroundPlane{}, 0.3);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->fitted_edges, 3);
  EXPECT_LT((fit->cuboid.T_x_o.translation() - T_c_o.translation()).norm(), 1e-3);
  // A box entirely above the horizon (cy = 173) cannot stand on the ground.
  EXPECT_FALSE(FitCuboidMonocular(cv::Rect2d(600, 50, 40, 30), size, camera, GroundPlane{}).ok());
}

TEST(CuboidTest, SizePriorsAreThoseOfTheSources) {
  EXPECT_NEAR(ClassSizePrior(io::ObjectClass::kCar)->size.x(), 3.883, 1e-9);  // KITTI mean car length
  EXPECT_EQ(ClassSizePrior(io::ObjectClass::kBus)->source, "nuscenes");
  for (const auto cls : {io::ObjectClass::kCar, io::ObjectClass::kVan, io::ObjectClass::kTruck, io::ObjectClass::kBus,
                         io::ObjectClass::kPedestrian, io::ObjectClass::kCyclist, io::ObjectClass::kMotorcycle}) {
    const auto prior = ClassSizePrior(cls);
    ASSERT_TRUE(prior.has_value()) << io::ToString(cls);
    EXPECT_GT(prior->size.minCoeff(), 0.3);
    EXPECT_LT(prior->size.maxCoeff(), 12.0);
  }
  EXPECT_FALSE(ClassSizePrior(io::ObjectClass::kUnknown).has_value());
}

}  // namespace
}  // namespace dynoflow::tracking
