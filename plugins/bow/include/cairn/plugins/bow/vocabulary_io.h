// Vocabulary files: Cairn's own binary format, and readers for the formats users already have.
//
// Cairn vocabulary file (".cvoc"), version 1, little-endian, no padding:
//   char[8]  magic "CAIRNVOC"
//   u32      version (1)
//   u8       metric (0 hamming, 1 l2); u8 weighting (WordWeighting, 0..3); u8 scoring (0 = L1);
//   u8       0
//   u32      descriptor width (bytes for hamming, floats for l2)
//   u32      k; u32 L; u32 number of nodes N (root included); u32 number of words W
//   u32      length of the descriptor type name (<= 255), then its characters
//   u32[N]   parent of each node (breadth-first order, vocabulary.h)
//   i32[N]   word of each node (-1: inner node)
//   f32[W]   weight of each word
//   N x width u8 (hamming) or f32 (l2): centroids, node-major (the root's are zeros)
//   u32      CRC-32 (zlib's, ISO-HDLC) of every byte before it
// A 10^6-word ORB vocabulary is ~49 MB and loads in well under the 3 s budget (benchmark
// cairn_bow_benchmark, BM_LoadVocabulary).
//
// Other formats (read; ORB-SLAM's text also written):
//  - DBoW2 / DBoW3 YAML (OpenCV FileStorage, also .yml.gz): "vocabulary: {k, L, scoringType,
//    weightingType, nodes: [{nodeId, parentId, weight, descriptor}], words: [{wordId, nodeId}]}".
//    DBoW2 descriptors are the decimal bytes ("212 176 ..."); DBoW3 prefixes them with the
//    OpenCV type and width ("0 32 212 176 ...": CV_8U, 32 columns; type 5 = CV_32F floats).
//  - ORB-SLAM text (ORBvoc.txt): a line "k L scoring weighting", then one line per node but the
//    root, in node-id order from 1: "parent_id is_leaf d_0 ... d_{w-1} weight"; words are the
//    leaves numbered in file order.
// Only L1 scoring (DBoW2 scoringType 0) is supported: other scorings are rejected.
//
// Errors: every reader throws core::ParseError "<file>[:<line>]: <what>" for a missing,
// truncated, corrupt (checksum) or malformed file, and for a vocabulary whose descriptors are
// not those the caller expects (CheckVocabularyDescriptor).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "cairn/core/enum_names.h"
#include "cairn/plugins/bow/vocabulary.h"

namespace cairn::plugins::bow {

enum class VocabularyFormat {
  kAuto,         // by content: the magic, a YAML/gzip header, else ORB-SLAM text
  kCairn,        // Cairn's binary format (above)
  kDbowYaml,     // DBoW2 / DBoW3 YAML
  kOrbSlamText,  // ORBvoc.txt
};
const char* ToString(VocabularyFormat format);  // "auto", "cairn", "dbow_yaml", "orbslam_text"
VocabularyFormat VocabularyFormatFromString(const std::string& name);
// The table behind both (for option schemas).
const core::EnumNames<VocabularyFormat, 4>& VocabularyFormatNames();

inline constexpr std::uint32_t kVocabularyFileVersion = 1;

// The bytes of `vocabulary` in Cairn's format (write them with io::WriteFileAtomically).
std::string SerializeVocabulary(const Vocabulary& vocabulary);
// Parses Cairn's format from `bytes`; errors name `file`.
Vocabulary ParseVocabulary(std::string_view bytes, const std::string& file);

// The text of `vocabulary` in ORB-SLAM's ORBvoc.txt format. Binary descriptors only
// (std::invalid_argument otherwise); words are renumbered in breadth-first leaf order (the
// order ORB-SLAM's reader gives them), which is the trainer's own numbering.
std::string FormatOrbSlamText(const Vocabulary& vocabulary);

// Reads `path` in `format`. DBoW and ORB-SLAM files do not name their descriptor:
// `descriptor_type` is given to them (Cairn files keep their own).
Vocabulary ReadVocabulary(const std::string& path,
                          VocabularyFormat format = VocabularyFormat::kAuto,
                          const std::string& descriptor_type = "orb");
Vocabulary ReadCairnVocabulary(const std::string& path);
Vocabulary ReadDbowYaml(const std::string& path, const std::string& descriptor_type = "orb");
Vocabulary ReadOrbSlamText(const std::string& path, const std::string& descriptor_type = "orb");

// The format of `path` by its first bytes (ParseError when it cannot be opened).
VocabularyFormat DetectVocabularyFormat(const std::string& path);

// Throws core::ParseError naming `file` unless `vocabulary` quantises descriptors of `expected`
// (metric and width; type too when both name one).
void CheckVocabularyDescriptor(const Vocabulary& vocabulary, const DescriptorSpec& expected,
                               const std::string& file);

}  // namespace cairn::plugins::bow
