#include "common/synthetic_stream_imu.h"

#include <cmath>
#include <stdexcept>

#include "cairn/sim/imu_synthesis.h"

namespace cairn::test {

StreamImu SynthesizeStreamImu(const SyntheticStereoStream& stream,
                              const StreamImuOptions& options) {
  const int num_keyframes = static_cast<int>(stream.keyframes.size());
  const double per_keyframe = options.rate_hz * SyntheticStereoStream::kKeyframePeriod;
  const int samples_per_keyframe = static_cast<int>(std::lround(per_keyframe));
  if (num_keyframes < 2) throw std::invalid_argument("SynthesizeStreamImu: < 2 keyframes");
  if (samples_per_keyframe < 1 || std::abs(per_keyframe - samples_per_keyframe) > 1e-9) {
    throw std::invalid_argument("SynthesizeStreamImu: rate_hz puts no sample on keyframe times");
  }
  const double end = SyntheticStereoStream::kKeyframePeriod * (num_keyframes - 1);
  std::vector<sim::TimedPose> poses;
  const int num_poses = 10 * (num_keyframes - 1) + 1;  // every 10 ms
  for (int i = 0; i < num_poses; ++i) {
    const double t = end * i / (num_poses - 1);
    poses.push_back({t, stream.TruePose(t)});
  }
  sim::SplineFitOptions fit_options;
  fit_options.knot_spacing = 0.02;
  fit_options.smoothing_weight = 1e-4;
  StreamImu out;
  const sim::SE3Spline spline = sim::SE3Spline::Fit(poses, fit_options, &out.fit);

  sim::ImuSynthesisOptions imu_options;
  imu_options.rate_hz = options.rate_hz;
  imu_options.noise = options.noise;
  imu_options.initial_bias = options.true_initial_bias;
  imu_options.seed = options.seed;
  const std::vector<sim::ImuSample> samples = sim::SynthesizeImu(spline, imu_options);

  out.preintegrations.resize(num_keyframes);
  for (int k = 0; k < num_keyframes; ++k) {
    const size_t at = static_cast<size_t>(k) * samples_per_keyframe;
    if (at >= samples.size()) throw std::invalid_argument("SynthesizeStreamImu: too few samples");
    const double t = spline.TimeFromNs(samples[at].timestamp_ns);
    out.true_velocities.push_back(spline.Evaluate(t).velocity);
    out.true_biases.push_back(samples[at].bias.ToVector());
    if (k == 0) continue;
    auto preintegration =
        std::make_shared<factors::ImuPreintegration>(options.noise, options.linearization_bias);
    for (size_t i = at - samples_per_keyframe; i <= at; ++i) {
      preintegration->AddMeasurement(spline.TimeFromNs(samples[i].timestamp_ns), samples[i].gyro,
                                     samples[i].accel);
    }
    out.preintegrations[k] = std::move(preintegration);
  }
  return out;
}

}  // namespace cairn::test
