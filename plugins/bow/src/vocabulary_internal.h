// Helpers shared by the vocabulary readers (not installed).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cairn/plugins/bow/vocabulary.h"

namespace cairn::plugins::bow::internal {

// The whole content of `path`; core::ParseError "<path>: cannot open ..." when unreadable.
std::string ReadFileBytes(const std::string& path);

// A tree as other formats store it: nodes in any order, each naming its parent by id, the root
// being id 0 (implicit, not listed).
struct ImportedTree {
  DescriptorSpec descriptor;
  int branching = 10;
  int levels = 6;
  WordWeighting weighting = WordWeighting::kTfIdf;
  std::vector<std::uint32_t> id;      // per listed node, > 0, unique
  std::vector<std::uint32_t> parent;  // per listed node: 0 or another listed id
  std::vector<std::int32_t> word;     // per listed node, -1: inner
  std::vector<float> weight;          // per listed node (the word's weight on leaves)
  std::vector<std::uint8_t> binary;   // centroids in listing order (hamming)
  std::vector<float> real;            // (l2)
};

// The breadth-first VocabularyData of `tree` (children in listing order). Throws
// std::invalid_argument for duplicate or zero ids, unknown parents and nodes not connected to
// the root; the Vocabulary constructor checks the rest.
VocabularyData ToBreadthFirst(const ImportedTree& tree);

}  // namespace cairn::plugins::bow::internal
