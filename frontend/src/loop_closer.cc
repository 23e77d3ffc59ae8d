#include "cairn/frontend/loop_closer.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "cairn/core/check.h"

namespace cairn::frontend {

void LoopClosingOptions::Check() const {
  core::Checker check("LoopClosingOptions");
  check(min_keyframe_gap >= 1, "min_keyframe_gap must be >= 1");
  check(min_map_keyframes >= 1, "min_map_keyframes must be >= 1");
  check(covisibility_weight >= 1, "covisibility_weight must be >= 1");
  check(min_shared_words_fraction >= 0.0 && min_shared_words_fraction <= 1.0,
        "min_shared_words_fraction must be in [0, 1]");
  check(group_size >= 0, "group_size must be >= 0");
  check(group_score_ratio > 0.0 && group_score_ratio <= 1.0, "group_score_ratio must be in (0, 1]");
  check(consistent_keyframes >= 1, "consistent_keyframes must be >= 1");
  check(max_candidates >= 1, "max_candidates must be >= 1");
  check(min_matches >= 3, "min_matches must be >= 3");
  check(projection_radius > 0.0f, "projection_radius must be > 0");
  check(projection_keyframes >= 0, "projection_keyframes must be >= 0");
  check(min_loop_matches >= 3, "min_loop_matches must be >= 3");
  check(pixel_sigma > 0.0, "pixel_sigma must be > 0");
  check(max_drift_ratio >= 0.0, "max_drift_ratio must be >= 0");
  check(max_drift_offset >= 0.0, "max_drift_offset must be >= 0");
  check(max_drift_degrees_per_unit >= 0.0, "max_drift_degrees_per_unit must be >= 0");
  check(max_drift_degrees >= 0.0, "max_drift_degrees must be >= 0");
  ransac.Check();
  refinement.Check();
}

LoopCloser::LoopCloser(LoopClosingOptions options, bool fix_scale,
                       const factors::CameraRig& tracking_rig, PlaceRecognizer* recognizer,
                       const KeyframeFeatureStore* store, const backend::Map* map,
                       std::unique_ptr<Matcher> matcher, LoopSink sink)
    : options_(options),
      fix_scale_(fix_scale),
      rig_(tracking_rig),
      recognizer_(recognizer),
      store_(store),
      map_(map),
      matcher_(std::move(matcher)),
      sink_(std::move(sink)) {
  options_.ransac.fix_scale = fix_scale_;
  options_.Check();
  core::Require(recognizer_ != nullptr && store_ != nullptr && map_ != nullptr && matcher_,
                "LoopCloser: recognizer, feature store, map and matcher are required");
  core::Require(rig_.num_cameras() >= 1, "LoopCloser: the rig has no camera");
}

void LoopCloser::Consume(backend::KeyframeId id) {
  const std::shared_ptr<const FeatureSet> features = store_->Find(id);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++summary_.keyframes;
  }
  if (!features) return;  // removed meanwhile (redundant keyframe culling)
  PlaceDescription description = recognizer_->Describe(*features);
  std::vector<backend::KeyframeId> candidates;
  if (options_.enabled &&
      (last_loop_keyframe_ < 0 || id - last_loop_keyframe_ >= options_.min_keyframe_gap)) {
    candidates = DetectCandidates(id, description);
  }
  recognizer_->Add(id, std::move(description));
  for (backend::KeyframeId candidate : candidates) {
    LoopEvent event;
    std::optional<LoopClosure> closure = Verify(id, candidate, &event);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      events_.push_back(event);
      ++summary_.detected;
      ++(closure ? summary_.accepted : summary_.rejected);
    }
    if (closure) {
      last_loop_keyframe_ = id;
      consistent_groups_.clear();
      if (sink_) sink_(std::move(*closure));
      return;
    }
  }
}

std::vector<backend::KeyframeId> LoopCloser::DetectCandidates(backend::KeyframeId id,
                                                              const PlaceDescription& description) {
  std::set<backend::KeyframeId> covisible;
  {
    auto lock = map_->ReadLock();
    if (!map_->HasKeyframe(id) || map_->num_keyframes() < options_.min_map_keyframes) return {};
    for (const auto& [k, w] : map_->Covisible(id, options_.covisibility_weight))
      covisible.insert(k);
  }
  // min_score: the least similar covisible keyframe (ORB-SLAM's minScore).
  double min_score = 1.0;
  bool any = false;
  for (backend::KeyframeId k : covisible) {
    if (const std::shared_ptr<const PlaceDescription> d = recognizer_->Find(k)) {
      min_score = std::min(min_score, recognizer_->Score(description, *d));
      any = true;
    }
  }
  if (!any) min_score = 0.0;
  PlaceQueryOptions query;
  query.max_results = 1000;
  query.min_score = min_score;
  query.min_shared_words_fraction = options_.min_shared_words_fraction;
  const int gap = options_.min_keyframe_gap;
  query.exclude = [&](backend::KeyframeId k) {
    return k == id || covisible.count(k) > 0 || id - k < gap;
  };
  const std::vector<PlaceCandidate> found = recognizer_->Query(description, query);
  return ConsistentCandidates(GroupCandidates(found));
}

// Covisibility-group accumulation: each candidate with the candidates among its best covisible
// keyframes; the best keyframe of every group scoring >= ratio x the best group.
std::vector<backend::KeyframeId> LoopCloser::GroupCandidates(
    const std::vector<PlaceCandidate>& candidates) {
  std::map<backend::KeyframeId, double> score;
  for (const PlaceCandidate& c : candidates) score[c.keyframe_id] = c.score;
  struct Group {
    double accumulated = 0.0;
    backend::KeyframeId best = -1;
    double best_score = -1.0;
  };
  std::vector<Group> groups;
  double best_accumulated = 0.0;
  {
    auto lock = map_->ReadLock();
    for (const PlaceCandidate& c : candidates) {
      if (!map_->HasKeyframe(c.keyframe_id)) continue;
      Group g{c.score, c.keyframe_id, c.score};
      for (backend::KeyframeId k : map_->BestCovisible(c.keyframe_id, options_.group_size)) {
        const auto it = score.find(k);
        if (it == score.end()) continue;
        g.accumulated += it->second;
        if (it->second > g.best_score) g = {g.accumulated, k, it->second};
      }
      best_accumulated = std::max(best_accumulated, g.accumulated);
      groups.push_back(g);
    }
  }
  std::vector<backend::KeyframeId> out;
  for (const Group& g : groups) {
    if (g.accumulated >= options_.group_score_ratio * best_accumulated &&
        std::find(out.begin(), out.end(), g.best) == out.end()) {
      out.push_back(g.best);
    }
  }
  return out;
}

// Temporal consistency (ORB-SLAM2 LoopClosing::DetectLoop): a proposal's group must overlap a
// group kept for the previous keyframe; its consistency grows by one per consecutive keyframe.
std::vector<backend::KeyframeId> LoopCloser::ConsistentCandidates(
    const std::vector<backend::KeyframeId>& proposals) {
  std::vector<ConsistentGroup> current;
  std::vector<backend::KeyframeId> consistent;
  for (backend::KeyframeId p : proposals) {
    ConsistentGroup group;
    group.keyframes.insert(p);
    {
      auto lock = map_->ReadLock();
      if (!map_->HasKeyframe(p)) continue;
      for (const auto& [k, w] : map_->Covisible(p, options_.covisibility_weight)) {
        group.keyframes.insert(k);
      }
    }
    int consistency = 1;
    for (const ConsistentGroup& previous : consistent_groups_) {
      const bool overlaps =
          std::any_of(group.keyframes.begin(), group.keyframes.end(),
                      [&](backend::KeyframeId k) { return previous.keyframes.count(k) > 0; });
      if (overlaps) consistency = std::max(consistency, previous.consistency + 1);
    }
    group.consistency = consistency;
    current.push_back(group);
    if (consistency >= options_.consistent_keyframes &&
        static_cast<int>(consistent.size()) < options_.max_candidates) {
      consistent.push_back(p);
    }
  }
  consistent_groups_ = std::move(current);
  return consistent;
}

std::vector<LoopEvent> LoopCloser::events() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return events_;
}

LoopCloserSummary LoopCloser::summary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return summary_;
}

}  // namespace cairn::frontend
