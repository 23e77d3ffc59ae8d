// A map to relocalise in, for the Relocalizer's tests and benchmark: a rendered stereo sequence
// (system/rendered_sequence.h) tracked from its true first pose by the Tracker with the
// backend::Smoother behind its LocalMapper (as the System wires them, inline), every keyframe's
// features in a KeyframeFeatureStore, and a bow recognizer whose vocabulary is trained on those
// keyframes' descriptors (k = 8, L = 3) and whose database holds every keyframe.
#pragma once

#include <memory>
#include <set>
#include <utility>
#include <vector>

#include "cairn/backend/smoother.h"
#include "cairn/frontend/keyframe_features.h"
#include "cairn/frontend/local_mapper.h"
#include "cairn/frontend/tracker.h"
#include "cairn/plugins/bow/bow_place_recognizer.h"
#include "cairn/plugins/bow/vocabulary_training.h"
#include "system/rendered_sequence.h"

namespace cairn::test {

// The LocalMapper's window optimisation by the smoother (what the System's Impl does).
class SmootherOptimizer final : public frontend::KeyframeOptimizer {
 public:
  explicit SmootherOptimizer(backend::Smoother* smoother) : smoother_(smoother) {}
  frontend::KeyframeOptimizerSummary InsertAndOptimize(backend::Keyframe keyframe) override {
    frontend::KeyframeOptimizerSummary out;
    out.keyframe_id = keyframe.id;
    const backend::SmootherSummary s = smoother_->InsertKeyframe(std::move(keyframe));
    out.left_window = s.left_window;
    return out;
  }

 private:
  backend::Smoother* smoother_;
};

struct RelocalizationMap {
  frontend::TrackerOptions tracker_options;
  std::unique_ptr<frontend::Tracker> tracker;
  std::unique_ptr<backend::Smoother> smoother;
  std::unique_ptr<SmootherOptimizer> optimizer;
  frontend::KeyframeFeatureStore features;
  std::unique_ptr<plugins::bow::BowPlaceRecognizer> recognizer;
  std::set<std::int64_t> keyframe_frames;  // sequence indices of the frames made keyframes

  const backend::Map& map() const { return smoother->map(); }
};

inline frontend::TrackerOptions RelocalizationTrackerOptions(const RenderedSequence& seq) {
  frontend::TrackerOptions o;
  o.mode = frontend::SensorMode::kStereo;
  o.extractor_options.Set("num_features", 500);
  o.initial_world_from_body = seq.ground_truth[0].world_from_body;
  return o;
}

// Tracks seq's frames [0, num_frames) (all when num_frames < 0) into a RelocalizationMap.
inline std::unique_ptr<RelocalizationMap> BuildRelocalizationMap(
    const RenderedSequence& seq, const frontend::TrackerOptions& options, int num_frames = -1) {
  auto m = std::make_unique<RelocalizationMap>();
  m->tracker_options = options;
  m->tracker = std::make_unique<frontend::Tracker>(options, seq.rig, frontend::BuiltinPlugins());
  backend::SmootherOptions smoother_options;
  smoother_options.window_size = 6;
  m->smoother = std::make_unique<backend::Smoother>(smoother_options, m->tracker->tracking_rig());
  m->optimizer = std::make_unique<SmootherOptimizer>(m->smoother.get());
  m->tracker->SetMap(&m->smoother->map());
  m->tracker->local_mapper().SetBackend(m->smoother->mutable_map(), m->optimizer.get());
  RelocalizationMap* raw = m.get();
  m->tracker->SetKeyframeSink([raw](frontend::KeyframeUpdate u) {
    std::vector<backend::KeyframeId> ids;
    for (const backend::Keyframe& kf : u.keyframes) ids.push_back(kf.id);
    const auto sets = u.features;
    raw->tracker->local_mapper().Process(std::move(u));
    for (std::size_t k = 0; k < ids.size() && k < sets.size(); ++k) {
      raw->features.Add(ids[k], sets[k]);
    }
  });
  const int n = num_frames < 0 ? static_cast<int>(seq.times.size()) : num_frames;
  for (int k = 0; k < n; ++k) {
    const frontend::FrameResult r = m->tracker->Track(seq.times[k], seq.images[k]);
    if (r.is_keyframe) m->keyframe_frames.insert(k);
    m->tracker->SyncFromMap();
  }
  // Vocabulary from the keyframes' descriptors, then every keyframe in the database.
  std::vector<cv::Mat> training;
  const std::vector<backend::KeyframeId> ids = [&] {
    auto lock = m->map().ReadLock();
    return m->map().KeyframeIds();
  }();
  for (backend::KeyframeId id : ids) {
    if (auto set = m->features.Find(id)) training.push_back(set->descriptors);
  }
  plugins::bow::VocabularyTrainingOptions vocabulary_options;
  vocabulary_options.branching = 8;
  vocabulary_options.levels = 3;
  auto vocabulary = std::make_shared<const plugins::bow::Vocabulary>(plugins::bow::TrainVocabulary(
      training, {frontend::DescriptorMetric::kHamming, 32, "orb"}, vocabulary_options));
  m->recognizer = std::make_unique<plugins::bow::BowPlaceRecognizer>(vocabulary, 1);
  for (backend::KeyframeId id : ids) {
    if (auto set = m->features.Find(id)) m->recognizer->Add(id, m->recognizer->Describe(*set));
  }
  return m;
}

}  // namespace cairn::test
