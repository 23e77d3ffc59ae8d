#include "cairn/plugins/bow/vocabulary_io.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"
#include "cairn/core/parse_error.h"
#include "cairn/core/strings.h"
#include "vocabulary_internal.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the Cairn vocabulary file is little-endian and copied as is: a big-endian host "
              "needs byte swaps in vocabulary_io.cc");

namespace cairn::plugins::bow {

using frontend::DescriptorMetric;

namespace {

constexpr core::EnumNames<VocabularyFormat, 4> kFormatNames(
    "vocabulary format", {{{VocabularyFormat::kAuto, "auto"},
                           {VocabularyFormat::kCairn, "cairn"},
                           {VocabularyFormat::kDbowYaml, "dbow_yaml"},
                           {VocabularyFormat::kOrbSlamText, "orbslam_text"}}});

constexpr char kMagic[8] = {'C', 'A', 'I', 'R', 'N', 'V', 'O', 'C'};
constexpr std::size_t kMaxTypeLength = 255;
// magic, version, 4 flag bytes, width, k, L, nodes, words, type length.
constexpr std::size_t kFixedHeaderBytes = 8 + 4 + 4 + 6 * 4;

std::uint32_t Crc32(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  constexpr std::size_t kChunk = std::size_t{1} << 30;
  for (std::size_t offset = 0; offset < bytes.size(); offset += kChunk) {
    const std::size_t n = std::min(kChunk, bytes.size() - offset);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + offset), static_cast<uInt>(n));
  }
  return static_cast<std::uint32_t>(crc);
}

template <typename T>
void Put(std::string* out, const T& value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}
template <typename T>
void PutArray(std::string* out, const std::vector<T>& values) {
  out->append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// Sequential reads of a byte string whose size has been checked.
class Cursor {
 public:
  explicit Cursor(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  T Get() {
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  template <typename T>
  std::vector<T> GetArray(std::size_t n) {
    std::vector<T> values(n);
    std::memcpy(values.data(), bytes_.data() + offset_, n * sizeof(T));
    offset_ += n * sizeof(T);
    return values;
  }
  std::string GetString(std::size_t n) {
    std::string s(bytes_.substr(offset_, n));
    offset_ += n;
    return s;
  }

 private:
  std::string_view bytes_;
  std::size_t offset_ = 0;
};

struct CairnHeader {
  std::uint32_t version = 0;
  std::uint8_t metric = 0, weighting = 0, scoring = 0, reserved = 0;
  std::uint32_t width = 0, branching = 0, levels = 0, nodes = 0, words = 0, type_length = 0;
};

// The header of `bytes` (magic, version and fields checked).
CairnHeader ParseHeader(std::string_view bytes, const std::string& file) {
  auto fail = [&](const std::string& what) { throw core::ParseError(file, 0, what); };
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    fail("not a Cairn vocabulary file (no CAIRNVOC magic)");
  }
  if (bytes.size() < kFixedHeaderBytes) {
    fail(core::StrCat("truncated: ", bytes.size(), " bytes, shorter than the header"));
  }
  Cursor cursor(bytes.substr(sizeof(kMagic)));
  CairnHeader h;
  h.version = cursor.Get<std::uint32_t>();
  if (h.version != kVocabularyFileVersion) {
    fail(core::StrCat("version ", h.version, " is not supported (this reader: version ",
                      kVocabularyFileVersion, ")"));
  }
  h.metric = cursor.Get<std::uint8_t>();
  h.weighting = cursor.Get<std::uint8_t>();
  h.scoring = cursor.Get<std::uint8_t>();
  h.reserved = cursor.Get<std::uint8_t>();
  h.width = cursor.Get<std::uint32_t>();
  h.branching = cursor.Get<std::uint32_t>();
  h.levels = cursor.Get<std::uint32_t>();
  h.nodes = cursor.Get<std::uint32_t>();
  h.words = cursor.Get<std::uint32_t>();
  h.type_length = cursor.Get<std::uint32_t>();
  if (h.metric > 1) fail(core::StrCat("unknown descriptor metric code ", int(h.metric)));
  if (h.weighting > 3) fail(core::StrCat("unknown weighting code ", int(h.weighting)));
  if (h.scoring != 0) fail(core::StrCat("scoring code ", int(h.scoring), " (only 0 = L1)"));
  if (h.type_length > kMaxTypeLength) fail(core::StrCat("type name of ", h.type_length, " bytes"));
  return h;
}

}  // namespace

const core::EnumNames<VocabularyFormat, 4>& VocabularyFormatNames() { return kFormatNames; }
const char* ToString(VocabularyFormat format) { return kFormatNames.ToString(format); }
VocabularyFormat VocabularyFormatFromString(const std::string& name) {
  return kFormatNames.FromString(name);
}

std::string SerializeVocabulary(const Vocabulary& vocabulary) {
  const VocabularyData& d = vocabulary.data();
  core::Require(d.descriptor.type.size() <= kMaxTypeLength,
                "SerializeVocabulary: descriptor type "
                "name longer than ",
                kMaxTypeLength, " characters");
  std::string out;
  out.reserve(kFixedHeaderBytes + d.descriptor.type.size() + d.parent.size() * 8 +
              d.word_weight.size() * 4 + d.binary.size() + d.real.size() * 4 + 4);
  out.append(kMagic, sizeof(kMagic));
  Put(&out, kVocabularyFileVersion);
  Put(&out, static_cast<std::uint8_t>(d.descriptor.metric == DescriptorMetric::kHamming ? 0 : 1));
  Put(&out, static_cast<std::uint8_t>(d.weighting));
  Put(&out, std::uint8_t{0});  // L1 scoring
  Put(&out, std::uint8_t{0});
  for (std::size_t v :
       {std::size_t(d.descriptor.width), std::size_t(d.branching), std::size_t(d.levels),
        d.parent.size(), d.word_weight.size(), d.descriptor.type.size()}) {
    Put(&out, static_cast<std::uint32_t>(v));
  }
  out += d.descriptor.type;
  PutArray(&out, d.parent);
  PutArray(&out, d.word);
  PutArray(&out, d.word_weight);
  if (d.descriptor.metric == DescriptorMetric::kHamming) {
    PutArray(&out, d.binary);
  } else {
    PutArray(&out, d.real);
  }
  Put(&out, Crc32(out));
  return out;
}

Vocabulary ParseVocabulary(std::string_view bytes, const std::string& file) {
  const CairnHeader h = ParseHeader(bytes, file);
  const bool binary = h.metric == 0;
  const std::size_t element = binary ? 1 : sizeof(float);
  const std::size_t expected = kFixedHeaderBytes + h.type_length + std::size_t{h.nodes} * 8 +
                               std::size_t{h.words} * 4 + std::size_t{h.nodes} * h.width * element +
                               4;
  if (bytes.size() < expected) {
    throw core::ParseError(file, 0,
                           core::StrCat("truncated: ", bytes.size(), " bytes, the header (",
                                        h.nodes, " nodes, ", h.words, " words) needs ", expected));
  }
  if (bytes.size() > expected) {
    throw core::ParseError(file, 0,
                           core::StrCat(bytes.size() - expected,
                                        " bytes after the end "
                                        "of the vocabulary (",
                                        expected, " bytes)"));
  }
  std::uint32_t stored = 0;
  std::memcpy(&stored, bytes.data() + expected - 4, 4);
  const std::uint32_t computed = Crc32(bytes.substr(0, expected - 4));
  if (stored != computed) {
    throw core::ParseError(file, 0,
                           core::StrCat("checksum mismatch (stored ", stored, ", computed ",
                                        computed, "): the file is corrupt"));
  }
  Cursor cursor(bytes.substr(kFixedHeaderBytes));
  VocabularyData d;
  d.descriptor.metric = binary ? DescriptorMetric::kHamming : DescriptorMetric::kL2;
  d.descriptor.width = static_cast<int>(h.width);
  d.descriptor.type = cursor.GetString(h.type_length);
  d.branching = static_cast<int>(h.branching);
  d.levels = static_cast<int>(h.levels);
  d.weighting = static_cast<WordWeighting>(h.weighting);
  d.parent = cursor.GetArray<std::uint32_t>(h.nodes);
  d.word = cursor.GetArray<std::int32_t>(h.nodes);
  d.word_weight = cursor.GetArray<float>(h.words);
  if (binary) {
    d.binary = cursor.GetArray<std::uint8_t>(std::size_t{h.nodes} * h.width);
  } else {
    d.real = cursor.GetArray<float>(std::size_t{h.nodes} * h.width);
  }
  try {
    return Vocabulary(std::move(d));
  } catch (const std::invalid_argument& e) {
    throw core::ParseError(file, 0, e.what());
  }
}

Vocabulary ReadCairnVocabulary(const std::string& path) {
  return ParseVocabulary(internal::ReadFileBytes(path), path);
}

VocabularyFormat DetectVocabularyFormat(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    throw core::ParseError(path, 0,
                           core::StrCat("cannot open the vocabulary (", std::strerror(errno), ")"));
  }
  char head[8] = {};
  const std::size_t n = std::fread(head, 1, sizeof(head), f);
  std::fclose(f);
  if (n == sizeof(kMagic) && std::memcmp(head, kMagic, sizeof(kMagic)) == 0) {
    return VocabularyFormat::kCairn;
  }
  const bool gzip = n >= 2 && static_cast<unsigned char>(head[0]) == 0x1f &&
                    static_cast<unsigned char>(head[1]) == 0x8b;
  if (gzip || (n >= 5 && std::memcmp(head, "%YAML", 5) == 0)) return VocabularyFormat::kDbowYaml;
  return VocabularyFormat::kOrbSlamText;
}

Vocabulary ReadVocabulary(const std::string& path, VocabularyFormat format,
                          const std::string& descriptor_type) {
  if (format == VocabularyFormat::kAuto) format = DetectVocabularyFormat(path);
  switch (format) {
    case VocabularyFormat::kCairn:
      return ReadCairnVocabulary(path);
    case VocabularyFormat::kDbowYaml:
      return ReadDbowYaml(path, descriptor_type);
    case VocabularyFormat::kOrbSlamText:
    case VocabularyFormat::kAuto:
      break;
  }
  return ReadOrbSlamText(path, descriptor_type);
}

void CheckVocabularyDescriptor(const Vocabulary& vocabulary, const DescriptorSpec& expected,
                               const std::string& file) {
  const DescriptorSpec& have = vocabulary.descriptor();
  const bool types_agree = have.type.empty() || expected.type.empty() || have.type == expected.type;
  if (have.metric != expected.metric || have.width != expected.width || !types_agree) {
    throw core::ParseError(file, 0,
                           core::StrCat("vocabulary of ", have.ToString(),
                                        " descriptors, expected ", expected.ToString()));
  }
}

}  // namespace cairn::plugins::bow
