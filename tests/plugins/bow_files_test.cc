// Vocabulary files: Cairn's format and ORB-SLAM's text round trip; the DBoW2/DBoW3 YAML files of
// ../shared/data/dbow_vocabularies_small load with the k, L and sizes of their SOURCE.md; every
// bad file (missing, truncated, corrupt, mismatched, malformed) gives an error naming it.
#include <cmath>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "bow_test_utils.h"
#include "cairn/core/parse_error.h"
#include "cairn/plugins/bow/vocabulary_io.h"
#include "cairn/plugins/bow/vocabulary_training.h"
#include "common/test_data.h"

namespace cairn::plugins::bow {
namespace {

using ::testing::HasSubstr;

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// A trained k = 4, L = 3 ORB-like vocabulary (binary) over 8 random images.
Vocabulary TrainedVocabulary() {
  std::vector<cv::Mat> images;
  images.reserve(8);
  for (int i = 0; i < 8; ++i) images.push_back(test::RandomBinary(120, 32, 300 + i));
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 3;
  return TrainVocabulary(images, {frontend::DescriptorMetric::kHamming, 32, "orb"}, options);
}

void ExpectSameVocabulary(const Vocabulary& a, const Vocabulary& b) {
  EXPECT_EQ(a.descriptor(), b.descriptor());
  EXPECT_EQ(a.branching(), b.branching());
  EXPECT_EQ(a.levels(), b.levels());
  EXPECT_EQ(a.weighting(), b.weighting());
  EXPECT_EQ(a.data().parent, b.data().parent);
  EXPECT_EQ(a.data().word, b.data().word);
  EXPECT_EQ(a.data().word_weight, b.data().word_weight);
  EXPECT_EQ(a.data().binary, b.data().binary);
  EXPECT_EQ(a.data().real, b.data().real);
}

// The message of the core::ParseError that `read` throws ("no error" when none).
template <typename Read>
std::string ParseErrorOf(Read read) {
  try {
    read();
  } catch (const core::ParseError& e) {
    return e.what();
  }
  return "no error";
}

TEST(BowFilesTest, CairnFormatRoundTripKeepsEveryWordAndWeight) {
  const Vocabulary trained = TrainedVocabulary();
  const std::string path = test::ScratchPath("voc.cvoc");
  WriteFile(path, SerializeVocabulary(trained));
  EXPECT_EQ(DetectVocabularyFormat(path), VocabularyFormat::kCairn);
  const Vocabulary loaded = ReadVocabulary(path);
  ExpectSameVocabulary(trained, loaded);
  const cv::Mat probe = test::RandomBinary(200, 32, 999);
  EXPECT_EQ(trained.Describe(probe, 1).words, loaded.Describe(probe, 1).words);
}

TEST(BowFilesTest, CairnFormatRoundTripOfFloatDescriptors) {
  cv::Mat m(40, 3, CV_32F);
  cv::randu(m, -1.0f, 1.0f);
  VocabularyTrainingOptions options;
  options.branching = 3;
  options.levels = 2;
  const Vocabulary trained =
      TrainVocabulary({m.rowRange(0, 20), m.rowRange(20, 40)},
                      {frontend::DescriptorMetric::kL2, 3, "point"}, options);
  const std::string path = test::ScratchPath("float.cvoc");
  WriteFile(path, SerializeVocabulary(trained));
  ExpectSameVocabulary(trained, ReadCairnVocabulary(path));
}

TEST(BowFilesTest, OrbSlamTextRoundTrip) {
  const Vocabulary trained = TrainedVocabulary();
  const std::string text = FormatOrbSlamText(trained);
  EXPECT_EQ(text.substr(0, text.find('\n')), "4 3 0 0");  // k L scoring(L1) weighting(tf-idf)
  const std::string path = test::ScratchPath("ORBvoc.txt");
  WriteFile(path, text);
  EXPECT_EQ(DetectVocabularyFormat(path), VocabularyFormat::kOrbSlamText);
  ExpectSameVocabulary(trained, ReadOrbSlamText(path, "orb"));
}

TEST(BowFilesTest, OrbSlamTextByHand) {
  // Root with two leaves of 2-byte descriptors; words in file order.
  const std::string path = test::ScratchPath("hand.txt");
  WriteFile(path, "2 1 0 0\n0 1 0 0 0.5\n0 1 255 255 1.25\n");
  const Vocabulary v = ReadOrbSlamText(path, "orb");
  EXPECT_EQ(v.num_words(), 2u);
  EXPECT_EQ(v.descriptor().width, 2);
  EXPECT_FLOAT_EQ(v.word_weight(0), 0.5f);
  EXPECT_FLOAT_EQ(v.word_weight(1), 1.25f);
  const cv::Mat near_ones = (cv::Mat_<std::uint8_t>(1, 2) << 250, 240);
  EXPECT_EQ(v.Quantize(near_ones, 0, 0), 1u);
}

TEST(BowFilesTest, ReadsDbow2Yaml) {
  CAIRN_REQUIRE_DATA(path, "dbow_vocabularies_small/kimera_small_voc.yml.gz");
  EXPECT_EQ(DetectVocabularyFormat(path), VocabularyFormat::kDbowYaml);
  const Vocabulary v = ReadVocabulary(path);
  // SOURCE.md: DBoW2, k = 9, L = 3, L1, TF-IDF, 32-byte ORB; the file lists 781 nodes and 692
  // words.
  EXPECT_EQ(v.branching(), 9);
  EXPECT_EQ(v.levels(), 3);
  EXPECT_EQ(v.weighting(), WordWeighting::kTfIdf);
  EXPECT_EQ(v.descriptor(), (DescriptorSpec{frontend::DescriptorMetric::kHamming, 32, "orb"}));
  EXPECT_EQ(v.num_nodes(), 782u);
  EXPECT_EQ(v.num_words(), 692u);
  EXPECT_EQ(v.num_children(0), 9);
  // Its first node: nodeId 1, a child of the root, "212 176 157 ...".
  EXPECT_EQ(v.binary_centroid(1)[0], 212);
  EXPECT_EQ(v.binary_centroid(1)[2], 157);
  // 389 of the file's weights are log(4) (4 training images, word in 1 of them).
  int log4 = 0;
  for (frontend::WordId w = 0; w < v.num_words(); ++w) {
    if (std::abs(v.word_weight(w) - std::log(4.0f)) < 1e-6f) ++log4;
  }
  EXPECT_EQ(log4, 389);
  // A transform: L1-normalised words of the vocabulary.
  const frontend::PlaceDescription d = v.Describe(test::RandomBinary(500, 32, 5), 1);
  EXPECT_NO_THROW(d.Check());
  EXPECT_FALSE(d.empty());
  EXPECT_LT(d.words.back().word, 692u);
}

TEST(BowFilesTest, ReadsDbow3YamlWithTypedDescriptors) {
  CAIRN_REQUIRE_DATA(path, "dbow_vocabularies_small/slambook2_ch11_vocabulary.yml.gz");
  const Vocabulary v = ReadVocabulary(path);
  // SOURCE.md: DBoW3, k = 10, L = 5; "0 32" prefixes (CV_8U, 32 columns); 6162 nodes listed, 4983
  // words.
  EXPECT_EQ(v.branching(), 10);
  EXPECT_EQ(v.levels(), 5);
  EXPECT_EQ(v.descriptor().width, 32);
  EXPECT_EQ(v.num_nodes(), 6163u);
  EXPECT_EQ(v.num_words(), 4983u);
  EXPECT_EQ(v.binary_centroid(1)[0], 27);  // nodeId 1: "0 32 27 159 ..."
  const frontend::PlaceDescription a = v.Describe(test::RandomBinary(500, 32, 6), 2);
  EXPECT_NO_THROW(a.Check());
  EXPECT_NEAR(frontend::L1Score(a, a), 1.0, 1e-5);
  // Written in Cairn's format and read back: the same vocabulary.
  const std::string copy = test::ScratchPath("slambook.cvoc");
  WriteFile(copy, SerializeVocabulary(v));
  ExpectSameVocabulary(v, ReadVocabulary(copy));
}

TEST(BowFilesTest, MissingTruncatedAndCorruptFilesNameTheFile) {
  const std::string missing = test::ScratchPath("does_not_exist.cvoc");
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(missing); }),
              HasSubstr(missing + ": cannot open the vocabulary"));
  EXPECT_THAT(ParseErrorOf([&] { ReadDbowYaml(missing); }), HasSubstr(missing));
  const std::string bytes = SerializeVocabulary(TrainedVocabulary());

  const std::string truncated = test::ScratchPath("truncated.cvoc");
  WriteFile(truncated, bytes.substr(0, bytes.size() / 2));
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(truncated); }),
              HasSubstr(truncated + ": truncated"));
  WriteFile(truncated, bytes.substr(0, 20));
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(truncated); }), HasSubstr("truncated"));

  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  const std::string corrupt = test::ScratchPath("corrupt.cvoc");
  WriteFile(corrupt, flipped);
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(corrupt); }),
              HasSubstr(corrupt + ": checksum mismatch"));

  WriteFile(corrupt, bytes + "x");
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(corrupt); }), HasSubstr("1 bytes after the end"));

  std::string newer = bytes;
  newer[8] = 2;  // version 2
  WriteFile(corrupt, newer);
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(corrupt); }), HasSubstr("version 2"));

  EXPECT_THAT(ParseErrorOf([&] { ReadCairnVocabulary(truncated); }), HasSubstr(truncated));
  const std::string empty = test::ScratchPath("empty.txt");
  WriteFile(empty, "");
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(empty); }), HasSubstr(empty));
}

TEST(BowFilesTest, MalformedTextAndYamlFilesNameTheFileAndLine) {
  const std::string path = test::ScratchPath("bad.txt");
  WriteFile(path, "10 6 0 0\n0 1 1 2 3 0.5\n0 1 1 2 0.5\n");  // line 3 has one byte too few
  EXPECT_THAT(ParseErrorOf([&] { ReadOrbSlamText(path); }), HasSubstr(path + ":3: expected"));
  WriteFile(path, "10 6 1 0\n0 1 1 2 3 0.5\n");  // L2 scoring
  EXPECT_THAT(ParseErrorOf([&] { ReadOrbSlamText(path); }), HasSubstr(path + ":1: scoring type 1"));
  WriteFile(path, "two 6 0 0\n");
  EXPECT_THAT(ParseErrorOf([&] { ReadOrbSlamText(path); }), HasSubstr(path + ":1:"));
  WriteFile(path, "2 1 0 0\n5 1 1 0.5\n");  // unknown parent 5
  EXPECT_THAT(ParseErrorOf([&] { ReadOrbSlamText(path); }), HasSubstr("unknown parent 5"));

  const std::string yaml = test::ScratchPath("bad.yml");
  WriteFile(yaml, "%YAML:1.0\n---\nsomething: 1\n");
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(yaml); }),
              HasSubstr(yaml + ": no 'vocabulary' mapping"));
  WriteFile(yaml,
            "%YAML:1.0\n---\nvocabulary:\n   k: 2\n   L: 1\n   scoringType: 0\n"
            "   weightingType: 0\n   nodes:\n      - { nodeId:1, parentId:0, weight:1.,\n"
            "          descriptor:\"1 2 300 \" }\n   words:\n      - { wordId:0, nodeId:1 }\n");
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(yaml); }),
              HasSubstr("nodes[0]: descriptor byte 300"));
  WriteFile(yaml, "%YAML:1.0\nvocabulary: [unclosed\n");
  EXPECT_THAT(ParseErrorOf([&] { ReadVocabulary(yaml); }), HasSubstr(yaml));
}

TEST(BowFilesTest, MismatchedDescriptorIsAnError) {
  const std::string path = test::ScratchPath("orb.cvoc");
  WriteFile(path, SerializeVocabulary(TrainedVocabulary()));
  const Vocabulary v = ReadVocabulary(path);
  EXPECT_NO_THROW(
      CheckVocabularyDescriptor(v, {frontend::DescriptorMetric::kHamming, 32, "orb"}, path));
  EXPECT_THAT(
      ParseErrorOf([&] {
        CheckVocabularyDescriptor(v, {frontend::DescriptorMetric::kL2, 256, "superpoint"}, path);
      }),
      HasSubstr(path + ": vocabulary of orb, hamming, 32 bytes descriptors, expected "
                       "superpoint, l2, 256 floats"));
  EXPECT_THAT(
      ParseErrorOf([&] {
        CheckVocabularyDescriptor(v, {frontend::DescriptorMetric::kHamming, 32, "sp_bin"}, path);
      }),
      HasSubstr("expected sp_bin"));
}

}  // namespace
}  // namespace cairn::plugins::bow
