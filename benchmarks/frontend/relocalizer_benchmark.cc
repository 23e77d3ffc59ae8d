// One relocalisation attempt (frontend/relocalizer.h: BoW query and covisibility groups, matching
// through the ORB matcher, P3P RANSAC, pose-only optimisation, guided search and the second
// optimisation) in a map of ~100 keyframes: a rendered stereo sequence (10 s at 20 Hz, half
// resolution, 500 ORB features) tracked with a keyframe every 2 frames (relocalization_map.h).
// Issue 12's goal: <= 30 ms. The frame is one between two keyframes; counters: keyframes in the
// database, inliers, candidates tried, success.
#include <benchmark/benchmark.h>

#include <memory>

#include "cairn/frontend/frame_builder.h"
#include "cairn/frontend/relocalizer.h"
#include "frontend/relocalization_map.h"

namespace cairn::frontend {
namespace {

struct Scene {
  test::RenderedSequence sequence;
  std::unique_ptr<test::RelocalizationMap> map;
};

const Scene& GetScene() {
  static const Scene* scene = [] {
    auto* s = new Scene;
    s->sequence = test::RenderSequence(10.0, 20.0, 0.5, false);
    TrackerOptions options = test::RelocalizationTrackerOptions(s->sequence);
    options.max_frames_between_keyframes = 2;
    s->map = test::BuildRelocalizationMap(s->sequence, options);
    return s;
  }();
  return *scene;
}

void BM_RelocalizeIn100KeyframeMap(benchmark::State& state) {
  const Scene& scene = GetScene();
  const test::RelocalizationMap& m = *scene.map;
  FrameBuilder builder(ToFrameBuilderOptions(m.tracker_options), scene.sequence.rig,
                       BuiltinPlugins());
  std::size_t k = scene.sequence.times.size() / 2;
  while (m.keyframe_frames.count(static_cast<std::int64_t>(k))) ++k;
  Frame frame = builder.Build(scene.sequence.times[k], scene.sequence.images[k], cv::Mat());
  builder.CompleteStereo(&frame);
  std::unique_ptr<Matcher> matcher = BuiltinPlugins().CreateMatcher("orb", {});
  const Relocalizer relocalizer(WithTrackerMeasurements(RelocalizationOptions(), m.tracker_options),
                                m.tracker->tracking_rig(), m.recognizer.get(), &m.features,
                                &m.map(), matcher.get());
  RelocalizationSummary summary;
  for (auto _ : state) {
    benchmark::DoNotOptimize(relocalizer.Relocalize(frame, &summary));
  }
  state.counters["keyframes"] = static_cast<double>(m.recognizer->size());
  state.counters["inliers"] = summary.num_inliers;
  state.counters["tried"] = summary.candidates_tried;
  state.counters["success"] = summary.success ? 1 : 0;
}
BENCHMARK(BM_RelocalizeIn100KeyframeMap)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace cairn::frontend
