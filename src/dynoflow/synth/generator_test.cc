#include "dynoflow/synth/generator.h"

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "dynoflow/common/error.h"
#include "dynoflow/io/dataset.h"
#include "tests/support/test_data.h"

namespace dynoflow::synth {
namespace {

using geometry::SE3d;

SynthOptions Options(const std::string& preset, int frames, double noise = 0.0) {
  SynthOptions o;
  o.preset = preset;
  o.frames = frames;
  o.seed = 42;
  o.image_noise_sigma = noise;
  return o;
}

SynthOptions ExactImu(SynthOptions o) {
  o.gyro_noise_density = o.gyro_random_walk = o.accel_noise_density = o.accel_random_walk = 0.0;
  o.gyro_bias.setZero();
  o.accel_bias.setZero();
  return o;
}

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

cv::Mat Grey(const cv::Mat& img) {
  if (img.channels() == 1) return img;
  cv::Mat g;
  cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  return g;
}

// Flow of frame f to frame `other` recomputed from f's depth and mask and the poses, independently of the
// renderer: p_c -> world -> object -> moved object -> other camera. Pixels without depth are NaN.
cv::Mat ReprojectedFlow(const SceneGenerator& g, const io::FrameInput& f, int other) {
  const geometry::PinholeCamera& cam = g.Info().left;
  const TimeNs t0 = f.t_ns, t1 = g.FrameTime(other);
  const SE3d T_w_c0 = g.Rig(t0).T_w_c, T_c1_w = g.Rig(t1).T_w_c.inverse();
  std::map<int, SE3d> motion;  // id -> T_w_o(t1) T_o_w(t0)
  cv::Mat flow(f.depth.size(), CV_32FC2, cv::Scalar::all(std::nanf("")));
  for (int v = 0; v < f.depth.rows; ++v) {
    for (int u = 0; u < f.depth.cols; ++u) {
      const float z = f.depth.at<float>(v, u);
      if (z <= 0) continue;
      const int id = f.instance_mask.at<int>(v, u);
      if (id > 0 && !motion.count(id)) {
        motion[id] = g.ObjectPose(ObjectId(id), t1) * g.ObjectPose(ObjectId(id), t0).inverse();
      }
      Eigen::Vector3d p_w = T_w_c0 * Eigen::Vector3d((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z);
      if (id > 0) p_w = motion[id] * p_w;
      const Eigen::Vector3d p = T_c1_w * p_w;
      if (p.z() <= 0) continue;
      flow.at<cv::Vec2f>(v, u) = cv::Vec2f(static_cast<float>(cam.fx * p.x() / p.z() + cam.cx - u),
                                           static_cast<float>(cam.fy * p.y() / p.z() + cam.cy - v));
    }
  }
  return flow;
}

// Bilinear sample of a CV_32FC2 or CV_32F image at (x, y); false when outside.
template <typename T>
bool SampleAt(const cv::Mat& m, double x, double y, T* out) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return false;
  const double ax = x - x0, ay = y - y0;
  *out = (1 - ay) * ((1 - ax) * m.at<T>(y0, x0) + ax * m.at<T>(y0, x0 + 1)) +
         ay * ((1 - ax) * m.at<T>(y0 + 1, x0) + ax * m.at<T>(y0 + 1, x0 + 1));
  return true;
}

// Pixels of frame k whose surface is visible in frame k + 1 and not near an edge: fw and bw flows agree,
// and the 3x3 neighbourhoods of both ends belong to one object.
cv::Mat NonOccluded(const io::FrameInput& a, const io::FrameInput& b, double tol_px) {
  cv::Mat ok(a.depth.size(), CV_8U, cv::Scalar(0));
  auto uniform = [](const cv::Mat& mask, int x, int y, int id) {
    for (int dy = -1; dy <= 2; ++dy) {
      for (int dx = -1; dx <= 2; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= mask.cols || yy >= mask.rows || mask.at<int>(yy, xx) != id) return false;
      }
    }
    return true;
  };
  for (int v = 2; v < a.depth.rows - 2; ++v) {
    for (int u = 2; u < a.depth.cols - 2; ++u) {
      const cv::Vec2f f = a.flow_fw.at<cv::Vec2f>(v, u);
      if (a.depth.at<float>(v, u) <= 0 || !std::isfinite(f[0])) continue;
      const int id = a.instance_mask.at<int>(v, u);
      if (!uniform(a.instance_mask, u - 1, v - 1, id)) continue;
      const double x = u + f[0], y = v + f[1];
      if (x < 2 || y < 2 || x > a.depth.cols - 3 || y > a.depth.rows - 3) continue;
      if (!uniform(b.instance_mask, static_cast<int>(std::floor(x)) - 1, static_cast<int>(std::floor(y)) - 1, id))
        continue;
      cv::Vec2f back;
      if (!SampleAt(b.flow_bw, x, y, &back) || !std::isfinite(back[0])) continue;
      if (std::hypot(f[0] + back[0], f[1] + back[1]) > tol_px) continue;
      ok.at<uint8_t>(v, u) = 255;
    }
  }
  return ok;
}

TEST(SynthOptions, Validate) {
  EXPECT_TRUE(SynthOptions().Validate().ok());
  for (const std::string& name : PresetNames()) EXPECT_TRUE(Options(name, 5).Validate().ok()) << name;
  SynthOptions o;
  o.preset = "mars";
  EXPECT_NE(o.Validate().message().find("driving_static"), std::string::npos);
  o = SynthOptions();
  o.frames = 0;
  EXPECT_FALSE(o.Validate().ok());
  o.frames = SynthOptions::kMaxFrames + 1;
  EXPECT_FALSE(o.Validate().ok());
  o = SynthOptions();
  o.accel_noise_density = -1e-3;
  EXPECT_FALSE(o.Validate().ok());
  o = SynthOptions();
  o.gyro_bias.x() = std::nan("");
  EXPECT_FALSE(o.Validate().ok());
  o = SynthOptions();
  o.image_noise_sigma = 80;
  EXPECT_FALSE(o.Validate().ok());
  o.preset = "indoor-ish";
  EXPECT_THROW(SceneGenerator{o}, InputError);
}

TEST(SceneGenerator, SameSeedSameFramesOtherSeedOthers) {
  const SynthOptions o = Options("indoor", 8, 1.0);
  const SceneGenerator a(o), b(o);
  SynthOptions o2 = o;
  o2.seed = 43;
  const SceneGenerator c(o2);
  const io::FrameInput fa = a.Render(3), fb = b.Render(3);
  for (const auto& [x, y] : {std::pair{fa.left, fb.left},
                             {fa.depth, fb.depth},
                             {fa.instance_mask, fb.instance_mask},
                             {fa.flow_fw, fb.flow_fw},
                             {fa.flow_bw, fb.flow_bw}}) {
    EXPECT_TRUE(SameBytes(x, y));
  }
  ASSERT_EQ(a.ImuSamples().size(), b.ImuSamples().size());
  for (size_t i = 0; i < a.ImuSamples().size(); ++i) {
    ASSERT_EQ(a.ImuSamples()[i].gyro, b.ImuSamples()[i].gyro);
    ASSERT_EQ(a.ImuSamples()[i].accel, b.ImuSamples()[i].accel);
  }
  EXPECT_GT(cv::norm(fa.left, c.Render(3).left, cv::NORM_L1) / fa.left.total(), 10.0);
  EXPECT_NE(a.ImuSamples()[5].gyro, c.ImuSamples()[5].gyro);
}

TEST(SceneGenerator, RenderDependsOnlyOnTheFrameAndIsThreadSafe) {
  const SceneGenerator g(Options("aerial", 12, 1.0));
  const io::FrameInput first = g.Render(7);
  g.Render(2);
  g.Render(11);
  io::FrameInput in_thread_a, in_thread_b;
  std::thread ta([&] { in_thread_a = g.Render(7); });
  std::thread tb([&] { in_thread_b = g.Render(4); });
  ta.join();
  tb.join();
  EXPECT_TRUE(SameBytes(first.left, g.Render(7).left));
  EXPECT_TRUE(SameBytes(first.left, in_thread_a.left));
  EXPECT_TRUE(SameBytes(first.right, in_thread_a.right));
  EXPECT_TRUE(SameBytes(first.flow_fw, in_thread_a.flow_fw));
  EXPECT_TRUE(SameBytes(g.Render(4).left, in_thread_b.left));
}

struct PresetFrame {
  std::string preset;
  int frames, k;
};

void PrintTo(const PresetFrame& p, std::ostream* os) { *os << p.preset << " frame " << p.k << " of " << p.frames; }

class GroundTruth : public ::testing::TestWithParam<PresetFrame> {};

TEST_P(GroundTruth, FlowMatchesDepthPosesAndMasks) {
  const PresetFrame p = GetParam();
  const SceneGenerator g(Options(p.preset, p.frames));
  const io::FrameInput f = g.Render(p.k);
  for (const auto& [flow, other] : {std::pair{f.flow_fw, p.k + 1}, {f.flow_bw, p.k - 1}}) {
    const cv::Mat expected = ReprojectedFlow(g, f, other);
    int checked = 0, movers = 0;
    double worst = 0;
    for (int v = 0; v < flow.rows; ++v) {
      for (int u = 0; u < flow.cols; ++u) {
        const cv::Vec2f a = flow.at<cv::Vec2f>(v, u), b = expected.at<cv::Vec2f>(v, u);
        if (f.depth.at<float>(v, u) <= 0) continue;
        ASSERT_EQ(std::isfinite(a[0]), std::isfinite(b[0])) << u << "," << v;
        if (!std::isfinite(a[0])) continue;
        worst = std::max(worst, static_cast<double>(std::hypot(a[0] - b[0], a[1] - b[1])));
        ++checked;
        movers += f.instance_mask.at<int>(v, u) > 0;
      }
    }
    EXPECT_LT(worst, 0.01) << p.preset << " frame " << p.k << " to " << other;
    EXPECT_GT(checked, 0.5 * flow.total());
    EXPECT_GT(movers, 1000);
  }
}

TEST_P(GroundTruth, ForwardAndBackwardFlowsCancel) {
  const PresetFrame p = GetParam();
  const SceneGenerator g(Options(p.preset, p.frames));
  const io::FrameInput a = g.Render(p.k), b = g.Render(p.k + 1);
  // Loose gate: only clear occlusions are excluded; the bilinear interpolation of bw is then what remains.
  const cv::Mat ok = NonOccluded(a, b, 1.0);
  int checked = 0, good = 0;
  for (int v = 0; v < ok.rows; ++v) {
    for (int u = 0; u < ok.cols; ++u) {
      if (!ok.at<uint8_t>(v, u)) continue;
      const cv::Vec2f f = a.flow_fw.at<cv::Vec2f>(v, u);
      cv::Vec2f back;
      SampleAt(b.flow_bw, u + f[0], v + f[1], &back);
      ++checked;
      good += std::hypot(f[0] + back[0], f[1] + back[1]) < 0.02;
    }
  }
  EXPECT_GT(checked, 0.4 * ok.total());
  EXPECT_GT(good, 0.99 * checked) << p.preset;
}

TEST_P(GroundTruth, WarpingTheNextFrameByTheFlowReproducesTheFrame) {
  const PresetFrame p = GetParam();
  const SceneGenerator g(Options(p.preset, p.frames));
  const io::FrameInput a = g.Render(p.k), b = g.Render(p.k + 1);
  const cv::Mat ok = NonOccluded(a, b, 0.05);
  cv::Mat map(a.flow_fw.size(), CV_32FC2);
  for (int v = 0; v < map.rows; ++v) {
    for (int u = 0; u < map.cols; ++u) map.at<cv::Vec2f>(v, u) = a.flow_fw.at<cv::Vec2f>(v, u) + cv::Vec2f(u, v);
  }
  const cv::Mat grey_a = Grey(a.left), grey_b = Grey(b.left);
  cv::Mat warped, fa, fw, fb;
  cv::remap(grey_b, warped, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  grey_a.convertTo(fa, CV_32F);
  warped.convertTo(fw, CV_32F);
  grey_b.convertTo(fb, CV_32F);
  const double n = cv::countNonZero(ok);
  const double mad_warp = cv::norm(fa, fw, cv::NORM_L1, ok) / n;
  const double mad_raw = cv::norm(fa, fb, cv::NORM_L1, ok) / n;
  EXPECT_GT(n, 0.4 * ok.total());
  // Both frames sample the same surface texture; what differs is the bilinear resampling of the warp and
  // the mip level (the footprint changes with distance), each well under a grey level on average.
  EXPECT_LT(mad_warp, 1.5) << p.preset << " (without warping " << mad_raw << ")";
  EXPECT_GT(mad_raw, 6.0 * mad_warp) << p.preset;
}

INSTANTIATE_TEST_SUITE_P(Presets, GroundTruth,
                         ::testing::Values(PresetFrame{"driving", 80, 68}, PresetFrame{"junction", 100, 46},
                                           PresetFrame{"indoor", 80, 40}, PresetFrame{"aerial", 80, 40}),
                         [](const auto& info) { return info.param.preset; });

TEST(SceneGenerator, RightImageIsTheLeftShiftedByDisparity) {
  for (const std::string& preset : std::vector<std::string>{"driving", "aerial"}) {
    const SceneGenerator g(Options(preset, 20));
    const io::FrameInput f = g.Render(10);
    const geometry::StereoRig& rig = *g.Info().stereo;
    const double fb = rig.left.fx * rig.Baseline();
    // Right-view visibility by splatting left pixels into the right image (keep the nearest).
    cv::Mat nearest(f.depth.size(), CV_32F, cv::Scalar(1e9));
    for (int v = 0; v < f.depth.rows; ++v) {
      for (int u = 0; u < f.depth.cols; ++u) {
        const float z = f.depth.at<float>(v, u);
        const int x = static_cast<int>(std::lround(u - fb / z));
        if (z > 0 && x >= 0 && x < f.depth.cols) nearest.at<float>(v, x) = std::min(nearest.at<float>(v, x), z);
      }
    }
    const cv::Mat left = Grey(f.left), right = Grey(f.right);
    cv::Mat right_f;
    right.convertTo(right_f, CV_32F);
    double sum = 0;
    int n = 0, geometry_checked = 0;
    for (int v = 1; v < f.depth.rows - 1; ++v) {
      for (int u = 1; u < f.depth.cols - 1; ++u) {
        const float z = f.depth.at<float>(v, u);
        if (z <= 0) continue;
        const double x = u - fb / z;
        const int xi = static_cast<int>(std::lround(x));
        if (x < 1 || x > f.depth.cols - 2 || nearest.at<float>(v, xi) < 0.99f * z) continue;
        // Away from depth edges, where the splat says little.
        if (std::abs(f.depth.at<float>(v, u - 1) - z) > 0.01f * z ||
            std::abs(f.depth.at<float>(v, u + 1) - z) > 0.01f * z)
          continue;
        if ((u + v) % 97 == 0) {
          // The rig's geometry: the left point projects into the right camera at x, same row.
          const Eigen::Vector3d p_l((u - rig.left.cx) / rig.left.fx * z, (v - rig.left.cy) / rig.left.fy * z, z);
          const auto uv = rig.right.Project(rig.T_l_r.inverse() * p_l);
          ASSERT_TRUE(uv.has_value());
          EXPECT_NEAR(uv->x(), x, 1e-6);
          EXPECT_NEAR(uv->y(), v, 1e-6);
          EXPECT_NEAR(rig.DepthFromDisparity(u - x), z, 1e-4 * z);
          ++geometry_checked;
        }
        float r = 0;
        SampleAt(right_f, x, v, &r);
        sum += std::abs(r - left.at<uint8_t>(v, u));
        ++n;
      }
    }
    EXPECT_GT(n, 0.5 * f.depth.total()) << preset;
    EXPECT_GT(geometry_checked, 100);
    EXPECT_LT(sum / n, 1.5) << preset;

    // A stereo matcher recovers the ground-truth disparity on most textured pixels.
    cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(0, 128, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2);
    cv::Mat disp16;
    sgbm->compute(left, right, disp16);
    int valid = 0, close = 0;
    for (int v = 0; v < f.depth.rows; ++v) {
      for (int u = 128; u < f.depth.cols; ++u) {
        const float z = f.depth.at<float>(v, u);
        const short d = disp16.at<short>(v, u);
        if (z <= 0 || d <= 0 || fb / z > 120) continue;
        ++valid;
        close += std::abs(d / 16.0 - fb / z) < 1.0;
      }
    }
    EXPECT_GT(valid, 0.3 * f.depth.total()) << preset;
    EXPECT_GT(close, 0.85 * valid) << preset;
  }
}

// Integrates exact IMU samples from the true state at t0 to t1 with classical Runge-Kutta over steps of
// two sample periods (its stages need the rates at the start, middle and end: three samples), and returns
// the body pose at t1. The state is (q_w_b, v_w, p_w) with q' = q (0, omega / 2), v' = R a + g, p' = v.
SE3d IntegrateImu(const SceneGenerator& g, TimeNs t0, TimeNs t1) {
  struct State {
    Eigen::Vector4d q;  // w, x, y, z
    Eigen::Vector3d v, p;
  };
  auto derivative = [](const State& s, const io::ImuSample& m) {
    const Eigen::Quaterniond q(s.q[0], s.q[1], s.q[2], s.q[3]);
    const Eigen::Quaterniond dq = q * Eigen::Quaterniond(0.0, 0.5 * m.gyro.x(), 0.5 * m.gyro.y(), 0.5 * m.gyro.z());
    return State{Eigen::Vector4d(dq.w(), dq.x(), dq.y(), dq.z()), q.normalized() * m.accel + kGravityW, s.v};
  };
  auto step = [](const State& s, const State& d, double h) {
    return State{s.q + h * d.q, s.v + h * d.v, s.p + h * d.p};
  };
  const RigState s0 = g.Rig(t0);
  const Eigen::Quaterniond q0 = s0.T_w_b.quaternion();
  State s{Eigen::Vector4d(q0.w(), q0.x(), q0.y(), q0.z()), s0.v_w, s0.T_w_b.translation()};
  const auto& imu = g.ImuSamples();
  size_t i = 0;
  while (imu[i].t_ns < t0) ++i;
  for (; i + 2 < imu.size() && imu[i + 2].t_ns <= t1; i += 2) {
    const double h = NsToSeconds(imu[i + 2].t_ns - imu[i].t_ns);
    const State k1 = derivative(s, imu[i]);
    const State k2 = derivative(step(s, k1, h / 2), imu[i + 1]);
    const State k3 = derivative(step(s, k2, h / 2), imu[i + 1]);
    const State k4 = derivative(step(s, k3, h), imu[i + 2]);
    s = State{s.q + h / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q), s.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v),
              s.p + h / 6 * (k1.p + 2 * k2.p + 2 * k3.p + k4.p)};
  }
  EXPECT_EQ(imu[i].t_ns, t1) << "frame times must fall on an even IMU sample";
  return SE3d(Eigen::Quaterniond(s.q[0], s.q[1], s.q[2], s.q[3]), s.p);
}

TEST(SceneGenerator, ExactImuIntegratesToThePoses) {
  for (const std::string& preset : std::vector<std::string>{"driving", "aerial"}) {
    const SceneGenerator g(ExactImu(Options(preset, 60)));
    double worst_rot = 0, worst_pos = 0;
    for (int k = 0; k + 1 < g.NumFrames(); k += 3) {
      const SE3d T_w_b = IntegrateImu(g, g.FrameTime(k), g.FrameTime(k + 1));
      const SE3d T_w_c = T_w_b * g.Info().T_b_c;
      const SE3d truth = *g.Render(k + 1).T_w_c_gt;
      worst_rot = std::max(worst_rot, (truth.so3().inverse() * T_w_c.so3()).Angle());
      worst_pos = std::max(worst_pos, (truth.translation() - T_w_c.translation()).norm());
    }
    // Over one frame interval (0.1 s driving, 0.05 s aerial) RK4 on the 200 Hz samples is off by about
    // 1e-8 m on the smooth car ride and 1e-6 m / 3e-7 rad under the aerial rotor vibration (8-11 Hz):
    // the samples hold the exact rates, so only the integrator's own error remains.
    EXPECT_LT(worst_rot, 1e-6) << preset;
    EXPECT_LT(worst_pos, 5e-6) << preset;
  }
}

TEST(SceneGenerator, ImuNoiseAndBiasFollowTheOptions) {
  SynthOptions o = Options("aerial", 200);
  const SceneGenerator g(o);
  const auto& imu = g.ImuSamples();
  const auto& bias = g.ImuBiases();
  ASSERT_EQ(imu.size(), bias.size());
  EXPECT_EQ(imu.size(), static_cast<size_t>(g.FrameTime(199) / 5'000'000 + 1));
  EXPECT_EQ(bias.front().gyro, o.gyro_bias);
  EXPECT_EQ(bias.front().accel, o.accel_bias);
  double sg = 0, sa = 0, sbg = 0, sba = 0;
  for (size_t i = 0; i < imu.size(); ++i) {
    const RigState s = g.Rig(imu[i].t_ns);
    const Eigen::Vector3d accel_true = s.T_w_b.so3().inverse() * (s.a_w - kGravityW);
    sg += (imu[i].gyro - s.omega_b - bias[i].gyro).squaredNorm();
    sa += (imu[i].accel - accel_true - bias[i].accel).squaredNorm();
    if (i > 0) {
      sbg += (bias[i].gyro - bias[i - 1].gyro).squaredNorm();
      sba += (bias[i].accel - bias[i - 1].accel).squaredNorm();
    }
  }
  const double n = 3.0 * imu.size();
  const double rate = g.Info().imu_noise.rate_hz;
  EXPECT_EQ(rate, 200.0);
  EXPECT_NEAR(std::sqrt(sg / n), o.gyro_noise_density * std::sqrt(rate), 0.05 * o.gyro_noise_density * std::sqrt(rate));
  EXPECT_NEAR(std::sqrt(sa / n), o.accel_noise_density * std::sqrt(rate),
              0.05 * o.accel_noise_density * std::sqrt(rate));
  EXPECT_NEAR(std::sqrt(sbg / n), o.gyro_random_walk / std::sqrt(rate), 0.05 * o.gyro_random_walk / std::sqrt(rate));
  EXPECT_NEAR(std::sqrt(sba / n), o.accel_random_walk / std::sqrt(rate), 0.05 * o.accel_random_walk / std::sqrt(rate));
  // Frames carry the samples in (t_prev, t].
  EXPECT_EQ(g.Render(0).imu.size(), 1u);
  const io::FrameInput f = g.Render(5);
  ASSERT_EQ(f.imu.size(), 10u);
  EXPECT_EQ(f.imu.back().t_ns, f.t_ns);
  EXPECT_EQ(f.imu.front().t_ns, g.FrameTime(4) + 5'000'000);
}

TEST(Presets, Sensors) {
  struct Expected {
    std::string preset;
    int width, height, channels;
    double rate, fx, baseline, depth_scale;
  };
  for (const Expected& e :
       {Expected{"driving", 1242, 375, 1, 10, 718.856, 0.54, 256}, Expected{"junction", 1242, 375, 1, 10, 718.856, 0.54, 256},
        Expected{"indoor", 640, 480, 3, 30, 525, 0, 5000},
        Expected{"aerial", 752, 480, 1, 20, 458, 0.11, 1000}}) {
    for (const std::string& name : {e.preset, e.preset + "_static"}) {
      const SceneGenerator g(Options(name, 4));
      const io::SequenceInfo& info = g.Info();
      EXPECT_EQ(info.dataset_type, "dynoflow");
      EXPECT_EQ(info.num_frames, 4u);
      EXPECT_EQ(info.left.width, e.width);
      EXPECT_EQ(info.left.height, e.height);
      EXPECT_DOUBLE_EQ(info.left.fx, e.fx);
      EXPECT_EQ(g.FrameTime(3), SecondsToNs(3 / e.rate));
      EXPECT_EQ(info.t_end_ns, g.FrameTime(3));
      EXPECT_EQ(info.has_stereo(), e.baseline > 0) << name;
      if (e.baseline > 0) {
        EXPECT_NEAR(info.stereo->Baseline(), e.baseline, 1e-12);
        EXPECT_TRUE(info.stereo->IsRectified());
      }
      EXPECT_EQ(*info.depth_scale, e.depth_scale);
      EXPECT_TRUE(info.has_imu && info.has_gt_poses && info.has_gt_objects && info.has_masks && info.has_flow);
      EXPECT_GT(info.T_b_c.so3().Angle(), 1.0);  // IMU axes differ from the camera's
      const io::FrameInput f = g.Render(3);
      EXPECT_EQ(f.left.size(), cv::Size(e.width, e.height));
      EXPECT_EQ(f.left.channels(), e.channels);
      EXPECT_EQ(f.right.empty(), e.baseline == 0);
      EXPECT_EQ(f.depth.type(), CV_32F);
      EXPECT_EQ(f.instance_mask.type(), CV_32S);
      EXPECT_EQ(f.flow_bw.type(), CV_32FC2);
      EXPECT_TRUE(f.flow_fw.empty());  // last frame
      EXPECT_TRUE(g.Render(0).flow_bw.empty());
    }
  }
}

// Share of the image covered by movers, and the ids of movers seen moving, over frames [0, frames).
struct Activity {
  double peak_coverage = 0;
  std::set<int64_t> moving_ids;
  int frames_with_mover_occlusion = 0;
  std::map<io::ObjectClass, std::set<int64_t>> moving_by_class;
};

Activity Scan(const SceneGenerator& g, int step) {
  std::set<int64_t> movers;
  for (const auto& o : g.Objects()) {
    if (o.mover) movers.insert(o.id.value());
  }
  Activity a;
  for (int k = 0; k < g.NumFrames(); k += step) {
    const io::FrameInput f = g.Render(k);
    int covered = 0;
    for (int i = 0; i < static_cast<int>(f.instance_mask.total()); ++i)
      covered += movers.count(f.instance_mask.at<int>(i)) > 0;
    a.peak_coverage = std::max(a.peak_coverage, static_cast<double>(covered) / f.instance_mask.total());
    bool occluded = false;
    for (const io::ObjectGt& o : f.objects_gt) {
      if (!o.moving) continue;
      a.moving_ids.insert(o.id.value());
      a.moving_by_class[o.cls].insert(o.id.value());
      // Occluded by another mover: partly hidden with an overlapping mover box.
      for (const io::ObjectGt& other : f.objects_gt) {
        if (other.id != o.id && other.moving && o.occlusion >= 1 && (o.box2d & other.box2d).area() > 0) occluded = true;
      }
    }
    a.frames_with_mover_occlusion += occluded;
  }
  return a;
}

TEST(Presets, MoversCoverTheImageAndOccludeEachOther) {
  {
    Activity a = Scan(SceneGenerator(Options("driving", 100)), 3);
    EXPECT_GE(a.peak_coverage, 0.20);
    EXPECT_GE(a.moving_by_class[io::ObjectClass::kCar].size(), 3u);
    EXPECT_GE(a.frames_with_mover_occlusion, 2);
  }
  {
    // The junction's movers dominate the view: the bus alone covers more than half of it.
    Activity a = Scan(SceneGenerator(Options("junction", 100)), 2);
    EXPECT_GE(a.peak_coverage, 0.50);
    EXPECT_GE(a.moving_ids.size(), 4u);
    EXPECT_EQ(a.moving_by_class[io::ObjectClass::kBus].size(), 1u);
    EXPECT_GE(a.frames_with_mover_occlusion, 2);
  }
  {
    Activity a = Scan(SceneGenerator(Options("indoor", 100)), 3);
    EXPECT_GE(a.peak_coverage, 0.20);
    EXPECT_GE(a.moving_by_class[io::ObjectClass::kPedestrian].size(), 3u);
    EXPECT_GE(a.frames_with_mover_occlusion, 2);
  }
  {
    const Activity a = Scan(SceneGenerator(Options("aerial", 100)), 5);
    EXPECT_GE(a.moving_ids.size(), 3u);
    EXPECT_GE(a.peak_coverage, 0.05);
  }
}

TEST(Presets, DrivingMoversRepeatEveryEpisodeWithNewIds) {
  const SceneGenerator g(Options("driving", 250));
  int movers = 0;
  for (const auto& o : g.Objects()) movers += o.mover;
  EXPECT_GE(movers, 12);  // four per 10 s episode
  const Activity second = Scan(g, 25);
  EXPECT_GE(second.moving_ids.size(), 6u);
}

TEST(Presets, StaticVariantsKeepTheWorldWithoutMovers) {
  for (const std::string& base : std::vector<std::string>{"driving", "junction", "indoor", "aerial"}) {
    const SceneGenerator dynamic(Options(base, 80, 1.0)), still(Options(base + "_static", 80, 1.0));
    int parked = 0;
    for (const auto& o : still.Objects()) {
      EXPECT_FALSE(o.mover) << base;
      ++parked;
    }
    std::set<int64_t> movers;
    for (const auto& o : dynamic.Objects()) {
      if (o.mover) movers.insert(o.id.value());
    }
    EXPECT_GE(movers.size(), 3u) << base;
    EXPECT_EQ(parked + static_cast<int>(movers.size()), static_cast<int>(dynamic.Objects().size())) << base;
    if (base == "driving" || base == "junction") {
      EXPECT_GE(parked, 10);
    }
    for (int k : {0, 40, 70}) {
      const io::FrameInput d = dynamic.Render(k), s = still.Render(k);
      ASSERT_TRUE(d.T_w_c_gt && s.T_w_c_gt);
      EXPECT_EQ(d.T_w_c_gt->matrix(), s.T_w_c_gt->matrix());
      for (const io::ObjectGt& o : s.objects_gt) EXPECT_FALSE(o.moving);
      // Wherever no mover is seen, both variants show exactly the same pixels (noise included).
      int compared = 0, differing = 0;
      const cv::Mat dl = Grey(d.left), sl = Grey(s.left);
      for (int v = 0; v < d.instance_mask.rows; ++v) {
        for (int u = 0; u < d.instance_mask.cols; ++u) {
          if (movers.count(d.instance_mask.at<int>(v, u))) continue;
          ++compared;
          differing += dl.at<uint8_t>(v, u) != sl.at<uint8_t>(v, u) ||
                       d.depth.at<float>(v, u) != s.depth.at<float>(v, u) ||
                       d.instance_mask.at<int>(v, u) != s.instance_mask.at<int>(v, u);
        }
      }
      EXPECT_GT(compared, 0.5 * d.instance_mask.total());
      EXPECT_EQ(differing, 0) << base << " frame " << k;
    }
  }
}

TEST(Presets, TexturesGiveCornersAllOverTheImage) {
  for (const std::string& preset : std::vector<std::string>{"driving", "indoor", "aerial"}) {
    const SceneGenerator g(Options(preset, 30, 1.0));
    for (int k : {0, 20}) {
      const cv::Mat grey = Grey(g.Render(k).left);
      std::vector<cv::Point2f> corners;
      cv::goodFeaturesToTrack(grey, corners, 4000, 0.01, 5);
      constexpr int kCols = 8, kRows = 4;
      int cells[kRows][kCols] = {};
      for (const cv::Point2f& c : corners)
        ++cells[static_cast<int>(c.y * kRows / grey.rows)][static_cast<int>(c.x * kCols / grey.cols)];
      int filled = 0;
      for (const auto& row : cells) {
        for (int n : row) filled += n >= 3;
      }
      EXPECT_GE(corners.size(), 600u) << preset << " frame " << k;
      EXPECT_GE(filled, 27) << preset << " frame " << k;  // of 32 cells; the sky may leave a few empty
    }
  }
}

TEST(ObjectsGt, MatchMasksPosesAndBoxes) {
  const SceneGenerator g(Options("driving", 100));
  std::map<int64_t, SceneGenerator::ObjectInfo> info;
  for (const auto& o : g.Objects()) info[o.id.value()] = o;
  int listed = 0, moving = 0, occluded = 0, truncated = 0;
  for (int k : {30, 50, 62, 70, 76, 85}) {
    const io::FrameInput f = g.Render(k);
    std::map<int64_t, int> pixels;
    std::map<int64_t, cv::Rect> boxes;
    for (int v = 0; v < f.instance_mask.rows; ++v) {
      for (int u = 0; u < f.instance_mask.cols; ++u) {
        const int id = f.instance_mask.at<int>(v, u);
        if (id == 0) continue;
        ++pixels[id];
        boxes[id] = pixels[id] == 1 ? cv::Rect(u, v, 1, 1) : (boxes[id] | cv::Rect(u, v, 1, 1));
      }
    }
    std::set<int64_t> ids;
    for (const io::ObjectGt& o : f.objects_gt) {
      ids.insert(o.id.value());
      EXPECT_GE(pixels[o.id.value()], kMinVisiblePixels);
      EXPECT_EQ(o.box2d, cv::Rect2d(boxes[o.id.value()]));
      ASSERT_TRUE(o.T_w_o.has_value());
      EXPECT_LT((o.T_w_o->matrix() - g.ObjectPose(o.id, f.t_ns).matrix()).norm(), 1e-12);
      EXPECT_LT(((f.T_w_c_gt->inverse() * *o.T_w_o).matrix() - o.T_c_o.matrix()).norm(), 1e-9);
      EXPECT_EQ(o.size, info[o.id.value()].size);
      EXPECT_EQ(o.cls, info[o.id.value()].cls);
      EXPECT_TRUE(o.truncation >= 0 && o.truncation <= 1);
      if (o.moving) {
        EXPECT_TRUE(info[o.id.value()].mover);
      }
      ++listed;
      moving += o.moving;
      occluded += o.occlusion > 0;
      truncated += o.truncation > 0.1;
    }
    // Every object with enough visible pixels is listed.
    for (const auto& [id, n] : pixels) {
      if (n >= kMinVisiblePixels) {
        EXPECT_TRUE(ids.count(id)) << "object " << id << " frame " << k;
      }
    }
  }
  // Six frames of the street: parked cars on both sides, the four movers, some at the image border.
  EXPECT_GT(listed, 40);
  EXPECT_GE(moving, 12);
  EXPECT_GT(occluded, 15);
  EXPECT_GE(truncated, 3);
}

TEST(WriteSequence, WritesEveryFileAndReadsBack) {
  test::TempDir dir;
  for (const std::string& preset : std::vector<std::string>{"indoor", "aerial"}) {
    const SynthOptions o = Options(preset, 3, 1.0);
    const auto out = dir.path() / preset;
    WriteSequence(o, out);
    auto count = [&](const std::string& sub) {
      if (!std::filesystem::is_directory(out / sub)) return 0;
      return static_cast<int>(std::distance(std::filesystem::directory_iterator(out / sub), {}));
    };
    EXPECT_EQ(count("image_0"), 3);
    EXPECT_EQ(count("image_1"), preset == "aerial" ? 3 : 0);
    EXPECT_EQ(count("depth"), 3);
    EXPECT_EQ(count("semantic"), 3);
    EXPECT_EQ(count("flow"), 2);
    EXPECT_EQ(count("flow_bw"), 2);
    for (const char* file :
         {"calib.txt", "times.txt", "pose_gt.txt", "objects_gt.csv", "object_pose.txt", "imu.csv", "imu.yaml"}) {
      EXPECT_TRUE(std::filesystem::is_regular_file(out / file)) << preset << " " << file;
    }
    const SceneGenerator g(o);
    const auto dataset = io::OpenDataset("dynoflow", out);
    ASSERT_EQ(dataset->Size(), 3u);
    EXPECT_EQ(dataset->Info().has_stereo(), preset == "aerial");
    const io::FrameInput read = dataset->Load(1), rendered = g.Render(1);
    EXPECT_TRUE(SameBytes(read.left, rendered.left));
    EXPECT_TRUE(SameBytes(read.instance_mask, rendered.instance_mask));
    EXPECT_LE(cv::norm(read.depth, rendered.depth, cv::NORM_INF), 0.5 / *g.Info().depth_scale + 1e-6);
    EXPECT_LT(cv::norm(read.flow_fw, rendered.flow_fw, cv::NORM_INF), 1e-6);
    EXPECT_EQ(read.objects_gt.size(), rendered.objects_gt.size());
    EXPECT_EQ(read.imu.size(), rendered.imu.size());
    EXPECT_LT((read.T_w_c_gt->matrix() - rendered.T_w_c_gt->matrix()).norm(), 1e-6);
  }
}

}  // namespace
}  // namespace dynoflow::synth
