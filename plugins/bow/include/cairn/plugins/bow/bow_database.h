// BowDatabase: the keyframe database of the "bow" place recognizer, an inverted index
// (word -> the keyframes containing it, with their weights; DBoW2's Database).
//
// Query(q) visits only the posting lists of q's words: for every keyframe k met there it sums
// min(q_w, k_w) over the shared words w in ascending word order, which is exactly L1Score(q, k)
// (place_recognizer.h), and counts the shared words. Cost: the total length of q's posting
// lists, not the database size.
//
// Thread safety: a std::shared_mutex; Query, Find and size share it, Add and Erase hold it
// alone. Safe from any number of threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <shared_mutex>
#include <unordered_map>
#include <vector>

#include "cairn/frontend/place_recognizer.h"

namespace cairn::plugins::bow {

class BowDatabase {
 public:
  // A database for descriptions over words 0 .. num_words - 1.
  explicit BowDatabase(std::size_t num_words);

  // Throws std::invalid_argument when `id` is stored already, the description fails Check(),
  // or a word is >= num_words.
  void Add(backend::KeyframeId id, frontend::PlaceDescription description);
  bool Erase(backend::KeyframeId id);
  std::vector<frontend::PlaceCandidate> Query(const frontend::PlaceDescription& query,
                                              const frontend::PlaceQueryOptions& options) const;
  std::shared_ptr<const frontend::PlaceDescription> Find(backend::KeyframeId id) const;
  std::size_t size() const;
  std::size_t num_words() const { return postings_.size(); }

 private:
  struct Posting {
    std::uint32_t slot;  // into slots_
    float weight;
  };
  struct Slot {
    backend::KeyframeId id = -1;
    std::shared_ptr<const frontend::PlaceDescription> description;  // null: free slot
  };

  mutable std::shared_mutex mutex_;
  std::vector<std::vector<Posting>> postings_;  // by word
  std::vector<Slot> slots_;
  std::vector<std::uint32_t> free_slots_;
  std::unordered_map<backend::KeyframeId, std::uint32_t> slot_of_;
};

}  // namespace cairn::plugins::bow
