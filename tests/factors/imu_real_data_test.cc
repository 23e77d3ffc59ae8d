// IMU preintegration against EuRoC V1_02_medium ground truth (see
// ../shared/data/euroc_v1_02_medium_imu_gt_segment/SOURCE.md): 40 s of ADIS16448 IMU at 200 Hz
// and the ASL state ground truth (position, orientation, velocity and IMU biases) at ~40 Hz.
// Consecutive 0.5 s windows between ground-truth rows are preintegrated with the ground-truth
// biases and compared with the ground-truth deltas (gravity included):
//   DeltaR_gt = R_i^T R_j,  DeltaV_gt = R_i^T (v_j - v_i - g dt),
//   DeltaP_gt = R_i^T (p_j - p_i - v_i dt - g dt^2 / 2).
// Two ground truths: the ASL estimate of V1_02 and open_vins' vicon2gt re-estimate of V1_01. On
// neither is the datasheet covariance consistent (NEES ~450-700 for 9 dof: see the tests), so the
// error figures are asserted, with bounds derived from the data as written at each test.
// A small local CSV/yaml reader is used (factors/ does not depend on io/).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/factors/imu_preintegration.h"
#include "common/test_data.h"

namespace cairn::factors {
namespace {

using Eigen::Vector3d;

struct ImuRow {
  int64_t t_ns;
  Vector3d gyro, accel;
};

struct GtRow {
  int64_t t_ns;
  Vector3d p;
  Eigen::Quaterniond q;
  Vector3d v, bg, ba;
};

// Numeric rows of an ASL csv file (lines starting with '#' are headers); `columns` values each.
std::vector<std::vector<double>> ReadCsv(const std::string& path, int columns,
                                         std::vector<int64_t>* timestamps) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');
    timestamps->push_back(std::stoll(cell));
    std::vector<double> values;
    while (std::getline(ss, cell, ',')) values.push_back(std::stod(cell));
    EXPECT_EQ(static_cast<int>(values.size()), columns) << path << ":" << line_number;
    rows.push_back(values);
  }
  return rows;
}

// "key: value" scalars of a Kalibr/ASL yaml file (comments after '#').
std::map<std::string, double> ReadYamlScalars(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::map<std::string, double> values;
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos || line[0] == '#' || line[0] == ' ') continue;
    std::string rest = line.substr(colon + 1);
    rest = rest.substr(0, rest.find('#'));
    char* end = nullptr;
    const double v = std::strtod(rest.c_str(), &end);
    if (end != rest.c_str()) values[line.substr(0, colon)] = v;
  }
  return values;
}

// The 16 numbers of "data: [...]" (T_BS) in an ASL sensor.yaml.
std::vector<double> ReadYamlMatrixData(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<double> data;
  const auto open = text.find('[', text.find("data:"));
  const auto close = text.find(']', open);
  if (open == std::string::npos || close == std::string::npos) return data;
  std::stringstream list(text.substr(open + 1, close - open - 1));
  std::string cell;
  while (std::getline(list, cell, ',')) data.push_back(std::stod(cell));
  return data;
}

struct WindowStats {
  int windows = 0;
  double rms_rot_deg = 0.0, rms_vel = 0.0, rms_pos = 0.0, mean_nees = 0.0;
  double max_rot_deg = 0.0, max_vel = 0.0, max_pos = 0.0;
  Vector3d mean_vel_error_world = Vector3d::Zero();  // mean of R_i (DeltaV - DeltaV_gt)
  std::vector<double> nees;                          // per window, 9 dof
};

// Index of the IMU sample within 0.1 ms of `t_ns` (ground-truth and IMU clocks agree to a few
// 100 ns in these files), or -1.
long NearestSample(const std::vector<ImuRow>& imu, int64_t t_ns) {
  const auto it = std::lower_bound(imu.begin(), imu.end(), t_ns,
                                   [](const ImuRow& r, int64_t t) { return r.t_ns < t; });
  long best = -1;
  for (auto c : {it - 1, it}) {
    if (c < imu.begin() || c >= imu.end()) continue;
    if (std::abs(c->t_ns - t_ns) <= 100'000 &&
        (best < 0 || std::abs(c->t_ns - t_ns) < std::abs(imu[best].t_ns - t_ns))) {
      best = c - imu.begin();
    }
  }
  return best;
}

// The 9-vector [Log(DeltaR_gt^T DeltaR); DeltaV - DeltaV_gt; DeltaP - DeltaP_gt] of one window.
Eigen::Matrix<double, 9, 1> WindowError(const ImuPreintegration& p, const GtRow& a,
                                        const GtRow& b) {
  const Vector3d g = DefaultGravity();
  const double dt = p.delta_t();
  const SO3d R_i(a.q), R_j(b.q);
  const SO3d dR_gt = R_i.Inverse() * R_j;
  const Vector3d dv_gt = R_i.Inverse() * (b.v - a.v - g * dt);
  const Vector3d dp_gt = R_i.Inverse() * (b.p - a.p - a.v * dt - 0.5 * g * dt * dt);
  Eigen::Matrix<double, 9, 1> e;
  e << (dR_gt.Inverse() * p.DeltaR()).Log(), p.DeltaV() - dv_gt, p.DeltaP() - dp_gt;
  return e;
}

void Finish(WindowStats* s) {
  if (s->windows == 0) return;
  s->rms_rot_deg = std::sqrt(s->rms_rot_deg / s->windows);
  s->rms_vel = std::sqrt(s->rms_vel / s->windows);
  s->rms_pos = std::sqrt(s->rms_pos / s->windows);
  s->mean_nees /= s->windows;
  s->mean_vel_error_world /= s->windows;
}

// Preintegrates every 0.5 s window between ground-truth rows inside the IMU segment (rows whose
// time has an IMU sample) with the biases `use_gt_bias` ? ground truth : zero.
WindowStats EvaluateWindows(const std::vector<ImuRow>& imu, const std::vector<GtRow>& gt,
                            const ImuNoise& noise, bool use_gt_bias) {
  const int64_t window_ns = 500'000'000;
  const int64_t t_origin = imu.front().t_ns;
  WindowStats s;
  size_t i = 0;
  while (i < gt.size()) {
    // Row j: the first ground-truth row at t_i + 0.5 s (within 1 ms).
    size_t j = i + 1;
    while (j < gt.size() && gt[j].t_ns < gt[i].t_ns + window_ns - 1'000'000) ++j;
    if (j >= gt.size()) break;
    const long a = NearestSample(imu, gt[i].t_ns);
    const long b = NearestSample(imu, gt[j].t_ns);
    if (a < 0 || b < 0 || std::abs(gt[j].t_ns - gt[i].t_ns - window_ns) > 1'000'000) {
      i = j;  // window endpoints not on IMU samples: skip
      continue;
    }
    ImuBias bias;
    if (use_gt_bias) {
      bias.gyro = gt[i].bg;
      bias.accel = gt[i].ba;
    }
    ImuPreintegration p(noise, bias);
    for (long k = a; k <= b; ++k) {
      p.AddMeasurement(1e-9 * static_cast<double>(imu[k].t_ns - t_origin), imu[k].gyro,
                       imu[k].accel);
    }
    const Eigen::Matrix<double, 9, 1> e = WindowError(p, gt[i], gt[j]);
    const double rot_deg = e.head<3>().norm() * 180.0 / M_PI;
    const double vel = e.segment<3>(3).norm();
    const double pos = e.tail<3>().norm();
    s.rms_rot_deg += rot_deg * rot_deg;
    s.rms_vel += vel * vel;
    s.rms_pos += pos * pos;
    s.max_rot_deg = std::max(s.max_rot_deg, rot_deg);
    s.max_vel = std::max(s.max_vel, vel);
    s.max_pos = std::max(s.max_pos, pos);
    s.nees.push_back(e.dot(p.Covariance().ldlt().solve(e)));
    s.mean_nees += s.nees.back();
    s.mean_vel_error_world += SO3d(gt[i].q) * e.segment<3>(3);
    ++s.windows;
    i = j;
  }
  Finish(&s);
  return s;
}

// The ADIS16448 noise densities of EuRoC's imu0/sensor.yaml.
ImuNoise ReadNoise(const std::string& imu_yaml) {
  const std::map<std::string, double> yaml = ReadYamlScalars(imu_yaml);
  EXPECT_DOUBLE_EQ(yaml.at("rate_hz"), 200.0);
  ImuNoise noise;
  noise.gyro_noise_density = yaml.at("gyroscope_noise_density");
  noise.accel_noise_density = yaml.at("accelerometer_noise_density");
  noise.gyro_random_walk = yaml.at("gyroscope_random_walk");
  noise.accel_random_walk = yaml.at("accelerometer_random_walk");
  noise.Check();
  return noise;
}

std::vector<ImuRow> ReadImu(const std::string& csv) {
  std::vector<int64_t> t;
  const auto rows = ReadCsv(csv, 6, &t);
  std::vector<ImuRow> imu;
  for (size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    imu.push_back({t[k], Vector3d(r[0], r[1], r[2]), Vector3d(r[3], r[4], r[5])});
  }
  return imu;
}

// Ground-truth rows inside the IMU segment; both files use the ASL column order p, q_wxyz, v,
// b_w, b_a.
std::vector<GtRow> ReadGroundTruth(const std::string& csv, const std::vector<ImuRow>& imu) {
  std::vector<int64_t> t;
  const auto rows = ReadCsv(csv, 16, &t);
  std::vector<GtRow> gt;
  for (size_t k = 0; k < rows.size(); ++k) {
    if (imu.empty() || t[k] < imu.front().t_ns || t[k] > imu.back().t_ns) continue;
    const auto& r = rows[k];
    gt.push_back({t[k], Vector3d(r[0], r[1], r[2]), Eigen::Quaterniond(r[3], r[4], r[5], r[6]),
                  Vector3d(r[7], r[8], r[9]), Vector3d(r[10], r[11], r[12]),
                  Vector3d(r[13], r[14], r[15])});
  }
  return gt;
}

TEST(ImuRealData, EurocV102PreintegrationMatchesGroundTruth) {
  CAIRN_REQUIRE_DATA(imu_csv, "euroc_v1_02_medium_imu_gt_segment/mav0/imu0/data.csv");
  CAIRN_REQUIRE_DATA(gt_csv, "euroc_v1_02_medium_imu_gt_segment/mav0/gt0/data.csv");
  CAIRN_REQUIRE_DATA(gt_yaml, "euroc_v1_02_medium_imu_gt_segment/mav0/gt0/sensor.yaml");
  CAIRN_REQUIRE_DATA(imu_yaml, "euroc_v1_01_easy_micro/mav0/imu0/sensor.yaml");

  // The ground-truth body frame is the IMU frame: T_BS of gt0 is the identity.
  const std::vector<double> T_BS = ReadYamlMatrixData(gt_yaml);
  ASSERT_EQ(T_BS.size(), 16u);
  for (int k = 0; k < 16; ++k) EXPECT_EQ(T_BS[k], k % 5 == 0 ? 1.0 : 0.0) << "T_BS[" << k << "]";

  const ImuNoise noise = ReadNoise(imu_yaml);
  const std::vector<ImuRow> imu = ReadImu(imu_csv);
  const std::vector<GtRow> gt = ReadGroundTruth(gt_csv, imu);
  ASSERT_GT(imu.size(), 7000u);
  ASSERT_GT(gt.size(), 1000u);

  const WindowStats with_bias = EvaluateWindows(imu, gt, noise, /*use_gt_bias=*/true);
  const WindowStats no_bias = EvaluateWindows(imu, gt, noise, /*use_gt_bias=*/false);
  std::printf(
      "EuRoC V1_02 0.5 s windows: %d\n"
      "  GT biases:   RMS rot %.4f deg, vel %.4f m/s, pos %.4f m (max %.3f deg, %.4f m/s, %.4f "
      "m), mean NEES %.1f (9 dof)\n"
      "               mean world-frame velocity error (%.4f, %.4f, %.4f) m/s\n"
      "  zero biases: RMS rot %.4f deg, vel %.4f m/s, pos %.4f m, mean NEES %.1f\n",
      with_bias.windows, with_bias.rms_rot_deg, with_bias.rms_vel, with_bias.rms_pos,
      with_bias.max_rot_deg, with_bias.max_vel, with_bias.max_pos, with_bias.mean_nees,
      with_bias.mean_vel_error_world.x(), with_bias.mean_vel_error_world.y(),
      with_bias.mean_vel_error_world.z(), no_bias.rms_rot_deg, no_bias.rms_vel, no_bias.rms_pos,
      no_bias.mean_nees);

  EXPECT_GE(with_bias.windows, 70);  // 40 s of IMU, GT from 1 s in: 77 windows
  // Thresholds. Over T = 0.5 s the noise model alone predicts per-axis standard deviations of
  // sigma_phi = sigma_g sqrt(T) = 1.2e-4 rad (0.007 deg), sigma_v ~ sigma_a sqrt(T) = 1.4 mm/s and
  // sigma_p ~ sigma_a T^1.5 / sqrt(3) = 0.4 mm: the errors are dominated by the ground truth.
  //  - Rotation: the GT orientation (Vicon + IMU batch estimate) is good to a few 0.01 deg per
  //    pose, i.e. ~0.05-0.1 deg for a difference of two poses. RMS < 0.15 deg, max < 0.5 deg. A
  //    gyro-bias error of 0.01 rad/s (an eighth of the GT z bias) alone would add 0.29 deg.
  //  - Velocity: the GT velocity agrees with the GT positions' central differences to 2-3 mm/s,
  //    but its world frame is not exactly gravity-aligned: the velocity error has a constant
  //    world-frame part of ~1.5 cm/s per window (printed above), i.e. a tilt of ~0.17 deg
  //    (|g| T theta). With the per-window scatter (accelerometer scale/misalignment, GT bias
  //    error ~0.03 m/s^2 -> 1.5 cm/s) the RMS is ~3 cm/s: RMS < 5 cm/s, max < 12 cm/s. Ignoring
  //    gravity would give ~4.9 m/s; the GT accelerometer bias alone (|b_a| = 0.14 m/s^2) is
  //    7 cm/s, and dropping both GT biases gives 14 cm/s RMS (printed).
  //  - Position: dominated by the GT velocity error at t_i times T (and half the above):
  //    RMS < 1.5 cm, max < 4 cm.
  EXPECT_LT(with_bias.rms_rot_deg, 0.15);
  EXPECT_LT(with_bias.max_rot_deg, 0.5);
  EXPECT_LT(with_bias.rms_vel, 0.05);
  EXPECT_LT(with_bias.max_vel, 0.12);
  EXPECT_LT(with_bias.rms_pos, 0.015);
  EXPECT_LT(with_bias.max_pos, 0.04);
  // The GT biases must help a lot (a wrong sign convention would double the zero-bias error).
  EXPECT_GT(no_bias.rms_rot_deg, 10.0 * with_bias.rms_rot_deg);
  EXPECT_GT(no_bias.rms_vel, 2.0 * with_bias.rms_vel);
  // The NEES is not asserted on this ground truth: it is dominated by the GT errors above (~500
  // from the velocity alone, 3 (1.8 cm/s / 1.4 mm/s)^2), not by the IMU noise. The consistency
  // of the covariance is tested on vicon2gt below.
}

// V1_01_easy, the whole 145 s of IMU against open_vins' vicon2gt ground truth (20 Hz, with
// velocity and biases).
TEST(ImuRealData, EurocV101PreintegrationMatchesVicon2gt) {
  CAIRN_REQUIRE_DATA(imu_csv, "euroc_v1_01_easy_micro/mav0/imu0/data.csv");
  CAIRN_REQUIRE_DATA(gt_csv, "euroc_v1_01_easy_micro/groundtruth/V1_01_easy_vicon2gt.csv");
  CAIRN_REQUIRE_DATA(imu_yaml, "euroc_v1_01_easy_micro/mav0/imu0/sensor.yaml");
  const ImuNoise noise = ReadNoise(imu_yaml);
  const std::vector<ImuRow> imu = ReadImu(imu_csv);
  const std::vector<GtRow> gt = ReadGroundTruth(gt_csv, imu);
  ASSERT_GT(imu.size(), 29000u);
  ASSERT_GT(gt.size(), 2800u);
  const WindowStats s = EvaluateWindows(imu, gt, noise, /*use_gt_bias=*/true);
  std::vector<double> sorted = s.nees;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  const double within_95 = static_cast<double>(std::count_if(sorted.begin(), sorted.end(),
                                                             [](double x) { return x < 16.919; })) /
                           std::max<size_t>(sorted.size(), 1);
  std::printf(
      "EuRoC V1_01 (vicon2gt) 0.5 s windows: %d\n"
      "  RMS rot %.4f deg, vel %.4f m/s, pos %.4f m (max %.3f deg, %.4f m/s, %.4f m)\n"
      "  NEES (9 dof): mean %.2f, median %.2f, %.1f %% below the chi2 95 %% point 16.92\n",
      s.windows, s.rms_rot_deg, s.rms_vel, s.rms_pos, s.max_rot_deg, s.max_vel, s.max_pos,
      s.mean_nees, median, 100.0 * within_95);
  EXPECT_GE(s.windows, 280);  // 145 s of IMU, vicon2gt rows from its first sample: 289 windows
  // The covariance is not consistent with these errors either: the datasheet densities give
  // sigma_v = 1.4 mm/s and sigma_phi = 0.007 deg per window, the errors are 15-20x that (rotor
  // vibration, acc std 0.2-0.6 m/s^2 per SOURCE.md, aliased at 200 Hz, and the GT's own error),
  // so the NEES is ~440, not 9. What is asserted instead are the figures this data gives
  // (measured 2026-12: RMS 0.068 deg, 2.55 cm/s, 6.5 mm; max 0.176 deg, 5.2 cm/s, 1.2 cm;
  // median NEES 438) with ~40 % margin. Dropping the GT biases multiplies the rotation error by
  // ~30 (V1_02 above); a covariance wrong by a factor of 2 or more (dt vs dt^2, a missing noise
  // term) moves the median NEES (438) out of [230, 830].
  EXPECT_LT(s.rms_rot_deg, 0.095);
  EXPECT_LT(s.max_rot_deg, 0.25);
  EXPECT_LT(s.rms_vel, 0.036);
  EXPECT_LT(s.max_vel, 0.073);
  EXPECT_LT(s.rms_pos, 0.0091);
  EXPECT_LT(s.max_pos, 0.017);
  EXPECT_GT(median, 230.0);
  EXPECT_LT(median, 830.0);
}

}  // namespace
}  // namespace cairn::factors
