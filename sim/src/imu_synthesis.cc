#include "cairn/sim/imu_synthesis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cairn/core/imu_log_screen.h"
#include "cairn/core/parse_error.h"
#include "cairn/core/strings.h"

namespace cairn::sim {

std::uint64_t GaussianGenerator::Next() {
  // SplitMix64 (Steele, Lea, Flood 2014).
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double GaussianGenerator::Uniform() {
  // 53 random bits, shifted by half a step so that 0 and 1 are never returned.
  return (static_cast<double>(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double GaussianGenerator::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  constexpr double kTwoPi = 6.283185307179586;
  const double r = std::sqrt(-2.0 * std::log(Uniform()));
  const double theta = kTwoPi * Uniform();
  spare_ = r * std::sin(theta);
  has_spare_ = true;
  return r * std::cos(theta);
}

void ImuSynthesisOptions::Check() const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("ImuSynthesisOptions.rate_hz must be finite and > 0 (got " +
                                core::FormatDouble(rate_hz) + ")");
  }
  if (add_noise) noise.Check();
  if (!initial_bias.gyro.allFinite() || !initial_bias.accel.allFinite()) {
    throw std::invalid_argument("ImuSynthesisOptions.initial_bias is not finite");
  }
  if (!gravity.allFinite()) {
    throw std::invalid_argument("ImuSynthesisOptions.gravity is not finite");
  }
}

void IdealImuMeasurement(const SplineState& state, const Eigen::Vector3d& gravity,
                         Eigen::Vector3d* gyro, Eigen::Vector3d* accel) {
  *gyro = state.angular_velocity;
  *accel = state.world_from_body.rotation().Inverse() * (state.acceleration - gravity);
}

std::vector<ImuSample> SynthesizeImu(const SE3Spline& spline, const ImuSynthesisOptions& options) {
  options.Check();
  const double period_ns = 1e9 / options.rate_hz;
  const double dt = 1.0 / options.rate_hz;
  const std::int64_t start_ns = spline.start_ns();
  const std::int64_t end_ns = spline.end_ns();
  const double gyro_sigma = options.noise.gyro_noise_density / std::sqrt(dt);
  const double accel_sigma = options.noise.accel_noise_density / std::sqrt(dt);
  const double gyro_walk_sigma = options.noise.gyro_random_walk * std::sqrt(dt);
  const double accel_walk_sigma = options.noise.accel_random_walk * std::sqrt(dt);

  GaussianGenerator rng(options.seed);
  factors::ImuBias bias = options.initial_bias;
  std::vector<ImuSample> samples;
  samples.reserve(static_cast<std::size_t>((end_ns - start_ns) / period_ns) + 2);
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t ns = start_ns + std::llround(k * period_ns);
    if (ns > end_ns) break;
    const SplineState state = spline.Evaluate(spline.TimeFromNs(ns));
    ImuSample sample;
    sample.timestamp_ns = ns;
    IdealImuMeasurement(state, options.gravity, &sample.gyro, &sample.accel);
    sample.bias = bias;
    sample.gyro += bias.gyro;
    sample.accel += bias.accel;
    if (options.add_noise) {
      sample.gyro += gyro_sigma * rng.Normal3();
      sample.accel += accel_sigma * rng.Normal3();
      bias.gyro += gyro_walk_sigma * rng.Normal3();
      bias.accel += accel_walk_sigma * rng.Normal3();
    }
    samples.push_back(sample);
  }
  return samples;
}

ImuLogAlignmentResult AlignImuLog(const std::vector<ImuSample>& log, const SE3Spline& spline,
                                  ImuLogAlignment alignment) {
  if (log.empty()) throw std::invalid_argument("AlignImuLog: the IMU log is empty");
  for (std::size_t k = 1; k < log.size(); ++k) {
    if (log[k].timestamp_ns <= log[k - 1].timestamp_ns) {
      throw std::invalid_argument("AlignImuLog: IMU sample " + std::to_string(k) + " timestamp " +
                                  std::to_string(log[k].timestamp_ns) +
                                  " does not follow the previous one");
    }
  }
  const std::int64_t start_ns = spline.start_ns();
  const std::int64_t end_ns = spline.end_ns();
  bool start_aligned = alignment == ImuLogAlignment::kStartAligned;
  if (alignment == ImuLogAlignment::kAuto) {
    const std::int64_t overlap =
        std::min(end_ns, log.back().timestamp_ns) - std::max(start_ns, log.front().timestamp_ns);
    start_aligned = 2 * overlap < end_ns - start_ns;
  }
  ImuLogAlignmentResult result;
  result.start_aligned = start_aligned;
  result.offset_ns = start_aligned ? start_ns - log.front().timestamp_ns : 0;
  for (const ImuSample& s : log) {
    const std::int64_t ns = s.timestamp_ns + result.offset_ns;
    if (ns < start_ns || ns > end_ns) continue;
    ImuSample shifted = s;
    shifted.timestamp_ns = ns;
    result.samples.push_back(shifted);
  }
  if (result.samples.empty()) {
    throw std::invalid_argument("AlignImuLog: no IMU sample falls inside the trajectory [" +
                                std::to_string(start_ns) + ", " + std::to_string(end_ns) +
                                "] ns (log " + std::to_string(log.front().timestamp_ns) + " .. " +
                                std::to_string(log.back().timestamp_ns) + " ns)");
  }
  return result;
}

namespace {

// The fields of one ASL IMU row ("timestamp, 6 numbers"); throws core::ParseError for a malformed
// row. NaN and infinite values are returned as they are (ImuLogScreen drops them).
void ParseAslImuRow(const std::string& line, const std::string& path, std::size_t line_number,
                    std::int64_t* timestamp_ns, std::array<double, 6>* values) {
  std::vector<std::string> fields;
  std::stringstream ss(line);
  std::string field;
  while (std::getline(ss, field, ',')) fields.push_back(field);
  if (fields.size() != 7) {
    throw core::ParseError(path, line_number,
                           "expected 7 columns, found " + std::to_string(fields.size()));
  }
  try {
    std::size_t used = 0;
    *timestamp_ns = std::stoll(fields[0], &used);
    if (fields[0].find_first_not_of(" \t", used) != std::string::npos) throw std::exception();
    for (std::size_t k = 0; k < values->size(); ++k) {
      (*values)[k] = std::stod(fields[k + 1], &used);
      if (fields[k + 1].find_first_not_of(" \t", used) != std::string::npos) {
        throw std::exception();
      }
    }
  } catch (const std::exception&) {
    throw core::ParseError(path, line_number, core::StrCat("malformed number in '", line, "'"));
  }
}

}  // namespace

std::vector<ImuSample> ReadAslImuCsv(const std::string& path, std::vector<std::string>* warnings) {
  std::ifstream in(path);
  if (!in) throw core::ParseError(path, 0, "cannot open for reading");
  core::ImuLogScreen screen(path);
  std::vector<ImuSample> samples;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    ImuSample sample;
    std::array<double, 6> v{};
    ParseAslImuRow(line, path, line_number, &sample.timestamp_ns, &v);
    if (screen.Screen(line_number, sample.timestamp_ns, v) != core::ImuLogScreen::Verdict::kKeep) {
      continue;
    }
    sample.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
    sample.accel = Eigen::Vector3d(v[3], v[4], v[5]);
    samples.push_back(sample);
  }
  screen.Finish();
  if (warnings != nullptr) *warnings = screen.warnings();
  return samples;
}

}  // namespace cairn::sim
