#include "cairn/plugins/bow/bow_database.h"

#include <algorithm>
#include <mutex>
#include <utility>

#include "cairn/core/check.h"

namespace cairn::plugins::bow {

using frontend::PlaceCandidate;
using frontend::PlaceDescription;

BowDatabase::BowDatabase(std::size_t num_words) : postings_(num_words) {}

void BowDatabase::Add(backend::KeyframeId id, PlaceDescription description) {
  description.Check();
  for (const frontend::WordWeight& w : description.words) {
    core::Require(w.word < postings_.size(), "BowDatabase::Add: keyframe ", id, " has word ",
                  w.word, ", the vocabulary has ", postings_.size(), " words");
  }
  auto shared = std::make_shared<const PlaceDescription>(std::move(description));
  std::unique_lock lock(mutex_);
  core::Require(slot_of_.count(id) == 0, "BowDatabase::Add: keyframe ", id, " is stored already");
  std::uint32_t slot = 0;
  if (free_slots_.empty()) {
    slot = static_cast<std::uint32_t>(slots_.size());
    slots_.emplace_back();
  } else {
    slot = free_slots_.back();
    free_slots_.pop_back();
  }
  slots_[slot] = {id, shared};
  slot_of_[id] = slot;
  for (const frontend::WordWeight& w : shared->words) postings_[w.word].push_back({slot, w.weight});
}

bool BowDatabase::Erase(backend::KeyframeId id) {
  std::unique_lock lock(mutex_);
  const auto it = slot_of_.find(id);
  if (it == slot_of_.end()) return false;
  const std::uint32_t slot = it->second;
  for (const frontend::WordWeight& w : slots_[slot].description->words) {
    std::vector<Posting>& list = postings_[w.word];
    const auto p = std::find_if(list.begin(), list.end(),
                                [slot](const Posting& posting) { return posting.slot == slot; });
    if (p != list.end()) {
      *p = list.back();
      list.pop_back();
    }
  }
  slots_[slot] = Slot();
  free_slots_.push_back(slot);
  slot_of_.erase(it);
  return true;
}

std::vector<PlaceCandidate> BowDatabase::Query(const PlaceDescription& query,
                                               const frontend::PlaceQueryOptions& options) const {
  options.Check();
  std::shared_lock lock(mutex_);
  std::vector<double> score(slots_.size(), 0.0);
  std::vector<int> shared(slots_.size(), 0);
  std::vector<std::uint32_t> touched;
  for (const frontend::WordWeight& q : query.words) {
    if (q.word >= postings_.size()) continue;  // no keyframe has it
    for (const Posting& p : postings_[q.word]) {
      if (shared[p.slot]++ == 0) touched.push_back(p.slot);
      score[p.slot] += std::min(q.weight, p.weight);
    }
  }
  int most_shared = 0;
  for (std::uint32_t slot : touched) most_shared = std::max(most_shared, shared[slot]);
  const double fraction_floor = options.min_shared_words_fraction * most_shared;
  std::vector<PlaceCandidate> candidates;
  for (std::uint32_t slot : touched) {
    const double s = std::clamp(score[slot], 0.0, 1.0);
    if (shared[slot] < options.min_shared_words || shared[slot] < fraction_floor ||
        s < options.min_score) {
      continue;
    }
    if (options.exclude && options.exclude(slots_[slot].id)) continue;
    candidates.push_back({slots_[slot].id, s, shared[slot]});
  }
  const auto better = [](const PlaceCandidate& a, const PlaceCandidate& b) {
    return a.score != b.score ? a.score > b.score : a.keyframe_id < b.keyframe_id;
  };
  const std::size_t keep = std::min(candidates.size(), std::size_t(options.max_results));
  std::partial_sort(candidates.begin(), candidates.begin() + keep, candidates.end(), better);
  candidates.resize(keep);
  return candidates;
}

std::shared_ptr<const PlaceDescription> BowDatabase::Find(backend::KeyframeId id) const {
  std::shared_lock lock(mutex_);
  const auto it = slot_of_.find(id);
  return it == slot_of_.end() ? nullptr : slots_[it->second].description;
}

std::size_t BowDatabase::size() const {
  std::shared_lock lock(mutex_);
  return slot_of_.size();
}

}  // namespace cairn::plugins::bow
