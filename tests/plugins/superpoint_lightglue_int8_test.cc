// int8 versions of the superpoint_lightglue test models (scripts/quantize_onnx.py, run by
// tests/plugins/CMakeLists.txt on the seeded models of scripts/export_test_models.py) through the
// real plugin: the interface is unchanged; on the golden input the int8 extractor's keypoints and
// descriptors and the int8 matcher's matches agree with fp32 within justified bounds; the
// quantised identity matcher still matches a permuted noisy copy exactly. And the quantiser's
// errors on bad input (missing file, not a model, output = input, existing output).
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cairn/plugins/superpoint_lightglue/lightglue.h"
#include "cairn/plugins/superpoint_lightglue/onnx_model.h"
#include "cairn/plugins/superpoint_lightglue/superpoint.h"
#include "common/test_data.h"
#include "plugins/permuted_copy.h"

namespace cairn::plugins::superpoint_lightglue {
namespace {

using ::testing::HasSubstr;

const std::string kDir = CAIRN_SL_TEST_MODELS_DIR;

nlohmann::json Manifest() {
  nlohmann::json m;
  std::ifstream in(kDir + "/manifest.json");
  if (in) in >> m;
  return m;
}

std::string Fp32(const std::string& key) { return kDir + "/" + key + ".onnx"; }
std::string Int8(const std::string& key) { return kDir + "/" + key + "_int8.onnx"; }

bool Int8ModelsPresent() {
  for (const char* key :
       {"superpoint_end2end", "superpoint_raw", "lightglue_random", "lightglue_identity"}) {
    if (!std::filesystem::exists(Int8(key))) return false;
  }
  return std::filesystem::exists(kDir + "/manifest.json");
}

#define REQUIRE_INT8_MODELS()                                                                 \
  if (!Int8ModelsPresent()) {                                                                 \
    CAIRN_SKIP_OR_FAIL() << "int8 test models not generated (" << CAIRN_SL_TEST_MODELS_REASON \
                         << "): " << kDir << "/*_int8.onnx missing";                          \
  }                                                                                           \
  if (!OnnxRuntimeAvailable()) {                                                              \
    CAIRN_SKIP_OR_FAIL() << OnnxRuntimeUnavailableMessage();                                  \
  }

template <typename T>
std::vector<T> Tensor(const std::string& name, std::vector<int64_t>* shape = nullptr) {
  const nlohmann::json t = Manifest()["tensors"].at(name);
  if (shape) *shape = t["shape"].get<std::vector<int64_t>>();
  std::ifstream in(kDir + "/" + t["file"].get<std::string>(), std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

cv::Mat GoldenImage01() {
  std::vector<int64_t> shape;
  const std::vector<uint8_t> u8 = Tensor<uint8_t>("sp_image_u8", &shape);
  cv::Mat f(static_cast<int>(shape[0]), static_cast<int>(shape[1]), CV_32F);
  for (int i = 0; i < static_cast<int>(u8.size()); ++i) f.at<float>(i) = u8[i] / 255.0f;
  return f;
}

SuperPointOptions ExtractorOptions(const std::string& path) {
  const nlohmann::json p = Manifest()["parameters"]["superpoint"];
  SuperPointOptions o;
  o.model = path;
  o.input_width = 0;
  o.input_height = 0;
  o.adaptive_threshold = false;
  o.detection_threshold = p["detection_threshold"].get<float>();
  o.nms_radius = p["nms_radius"].get<int>();
  o.remove_borders = p["remove_borders"].get<int>();
  o.max_keypoints = 5000;
  o.threads = 1;
  return o;
}

TEST(Int8Models, KeepTheInterfaceAndAreSmaller) {
  REQUIRE_INT8_MODELS();
  for (const char* key :
       {"superpoint_end2end", "superpoint_raw", "lightglue_random", "lightglue_identity"}) {
    SCOPED_TRACE(key);
    OnnxModel fp32(Fp32(key)), int8(Int8(key));
    ASSERT_EQ(int8.inputs().size(), fp32.inputs().size());
    ASSERT_EQ(int8.outputs().size(), fp32.outputs().size());
    for (std::size_t i = 0; i < fp32.inputs().size(); ++i) {
      EXPECT_EQ(int8.inputs()[i].name, fp32.inputs()[i].name);
      EXPECT_EQ(int8.inputs()[i].type_name, fp32.inputs()[i].type_name);
      EXPECT_EQ(int8.inputs()[i].shape, fp32.inputs()[i].shape);
    }
    for (std::size_t i = 0; i < fp32.outputs().size(); ++i) {
      EXPECT_EQ(int8.outputs()[i].name, fp32.outputs()[i].name);
      EXPECT_EQ(int8.outputs()[i].type_name, fp32.outputs()[i].type_name);
      EXPECT_EQ(int8.outputs()[i].shape, fp32.outputs()[i].shape);
    }
    // The weights are stored as int8 (1 byte instead of 4): the file shrinks.
    EXPECT_LT(std::filesystem::file_size(Int8(key)), 0.6 * std::filesystem::file_size(Fp32(key)));
  }
  // The plugin resolves the same model kinds.
  EXPECT_EQ(SuperPointExtractor(ExtractorOptions(Int8("superpoint_end2end"))).model_kind(),
            SuperPointModelKind::kEndToEnd);
  EXPECT_EQ(SuperPointExtractor(ExtractorOptions(Int8("superpoint_raw"))).model_kind(),
            SuperPointModelKind::kRawHeads);
}

struct Agreement {
  double int8_near_fp32 = 0.0;  // fraction of int8 keypoints with an fp32 keypoint within 1 px
  double fp32_near_int8 = 0.0;  // the converse
  double cosine = 0.0;          // mean descriptor cosine of the int8 keypoints near an fp32 one
};

Agreement Compare(const SuperPointDetections& fp32, const SuperPointDetections& int8) {
  auto nearest = [](const SuperPointDetections& set, cv::Point2f p) {
    int best = -1;
    double best_d2 = 1.0 + 1e-9;
    for (int j = 0; j < set.size(); ++j) {
      const cv::Point2f d = set.keypoints[j] - p;
      const double d2 = d.dot(d);
      if (d2 <= best_d2) best_d2 = d2, best = j;
    }
    return best;
  };
  Agreement a;
  int near = 0;
  for (int i = 0; i < int8.size(); ++i) {
    const int j = nearest(fp32, int8.keypoints[i]);
    if (j < 0) continue;
    ++near;
    a.cosine += int8.descriptors.row(i).dot(fp32.descriptors.row(j));
  }
  a.cosine = near > 0 ? a.cosine / near : 0.0;
  a.int8_near_fp32 = int8.size() > 0 ? static_cast<double>(near) / int8.size() : 0.0;
  int back = 0;
  for (int j = 0; j < fp32.size(); ++j) back += nearest(int8, fp32.keypoints[j]) >= 0;
  a.fp32_near_int8 = fp32.size() > 0 ? static_cast<double>(back) / fp32.size() : 0.0;
  return a;
}

// Bounds: the keypoints are the maxima above a threshold of a score map; quantisation moves the
// scores by about a percent, so candidates near the threshold and NMS ties between neighbours can
// flip (measured on the seeded test model: 96-98% agree, printed below). 0.8 leaves room for
// another seed but fails a broken rewrite (per-channel weight scales in the wrong order: 27%).
// Descriptors: measured cosine 0.9999; 0.995 fails that broken rewrite (0.93).
constexpr double kMinKeypointAgreement = 0.8;
constexpr double kMinDescriptorCosine = 0.995;

TEST(Int8SuperPoint, EndToEndAndRawHeadsAgreeWithFp32OnTheGoldenImage) {
  REQUIRE_INT8_MODELS();
  const cv::Mat image = GoldenImage01();
  for (const char* key : {"superpoint_end2end", "superpoint_raw"}) {
    SCOPED_TRACE(key);
    SuperPointExtractor fp32(ExtractorOptions(Fp32(key))), int8(ExtractorOptions(Int8(key)));
    const SuperPointDetections a = fp32.RunNetwork(image), b = int8.RunNetwork(image);
    ASSERT_GE(a.size(), 20);
    const Agreement g = Compare(a, b);
    std::printf(
        "%s: fp32 %d, int8 %d keypoints; int8 near fp32 %.3f, fp32 near int8 %.3f, "
        "descriptor cosine %.4f\n",
        key, a.size(), b.size(), g.int8_near_fp32, g.fp32_near_int8, g.cosine);
    EXPECT_GE(g.int8_near_fp32, kMinKeypointAgreement);
    EXPECT_GE(g.fp32_near_int8, kMinKeypointAgreement);
    EXPECT_GE(g.cosine, kMinDescriptorCosine);
  }
}

cv::Mat GoldenMat(const std::string& name) {
  std::vector<int64_t> shape;
  const std::vector<float> v = Tensor<float>(name, &shape);
  cv::Mat m(static_cast<int>(shape[1]), static_cast<int>(shape[2]), CV_32F);
  std::memcpy(m.data, v.data(), v.size() * sizeof(float));
  return m;
}

TEST(Int8LightGlue, RandomModelReproducesTheGoldenMatches) {
  REQUIRE_INT8_MODELS();
  LightGlueOptions o;
  o.model = Int8("lightglue_random");
  o.min_score = 0.0f;
  o.threads = 1;
  LightGlueMatcher int8(o);
  const auto raw = int8.RunModel(Tensor<float>("lg_kpts0"), Tensor<float>("lg_kpts1"),
                                 GoldenMat("lg_desc0"), GoldenMat("lg_desc1"));
  const std::vector<int64_t> golden = Tensor<int64_t>("lg_matches0");
  std::set<std::pair<int64_t, int64_t>> found;
  for (const auto& m : raw) found.emplace(m.index0, m.index1);
  int reproduced = 0;
  for (std::size_t i = 0; i < golden.size(); i += 2) {
    reproduced += found.count({golden[i], golden[i + 1]});
  }
  const std::size_t num_golden = golden.size() / 2;  // (index0, index1) pairs
  const double fraction = static_cast<double>(reproduced) / static_cast<double>(num_golden);
  std::printf("lightglue_random: %zu golden (fp32) matches, int8 %zu, reproduced %.3f\n",
              num_golden, raw.size(), fraction);
  // The golden matches are mutual argmaxes with scores above the 0.1 threshold (the
  // exporter checks they are stable under 1e-5 perturbations, not under int8's ~1e-2): a few may
  // flip (measured: none). 0.8 fails a broken rewrite (per-column scales reversed: 15%).
  EXPECT_GE(fraction, 0.8);
  EXPECT_LE(raw.size(), golden.size() / 2 + golden.size() / 10);
}

// The identity model quantises meaningfully: its weights are exact in int8 (zero residual
// branches, final projection 32 * identity: one entry per column, at the int8 maximum), so only
// the dynamic uint8 quantisation of the descriptors (step ~ range / 255, ~1% of an element)
// perturbs the similarities, far less than the gap between a copy (cosine ~0.95) and any other
// feature (~0.06).
TEST(Int8LightGlue, IdentityModelStillMatchesAPermutedNoisyCopyExactly) {
  REQUIRE_INT8_MODELS();
  LightGlueOptions o;
  o.model = Int8("lightglue_identity");
  o.threads = 1;
  LightGlueMatcher matcher(o);
  for (uint32_t seed : {7u, 8u, 9u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const test::PermutedCopy p = test::MakePermutedCopy(seed, 300, 300, 0);
    const std::vector<frontend::FeatureMatch> m = matcher.Match(p.a, p.b, {});
    ASSERT_EQ(m.size(), 300u);
    for (const auto& x : m) {
      EXPECT_EQ(p.source[x.index_b], x.index_a);
      EXPECT_GT(x.score, 0.99f);
    }
  }
}

// ---- the quantiser's errors -------------------------------------------------------------------

struct RunResult {
  int status = -1;
  std::string output;
};

RunResult RunQuantizer(const std::string& args) {
  const std::string cmd =
      std::string(CAIRN_SL_PYTHON) + " " + CAIRN_QUANTIZE_SCRIPT + " " + args + " 2>&1";
  RunResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 512> buf;
  while (fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(QuantizeScript, RefusesBadInputWithAClearMessage) {
  if (std::string(CAIRN_SL_TEST_MODELS_REASON) != "") {
    CAIRN_SKIP_OR_FAIL() << "no python with onnx/numpy: " << CAIRN_SL_TEST_MODELS_REASON;
  }
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "cairn_quantize_errors";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string missing = (dir / "missing.onnx").string();
  const std::string text = (dir / "not_a_model.onnx").string();
  const std::string out = (dir / "out.onnx").string();
  std::ofstream(text) << "this is not an ONNX model\n";

  RunResult r = RunQuantizer(missing + " " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(missing + ": no such file"));

  r = RunQuantizer(text + " " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(text + ": not an ONNX model"));
  EXPECT_FALSE(std::filesystem::exists(out));

  // Never the input file, even with --force; the input is left untouched.
  const std::string model = (dir / "model.onnx").string();
  std::filesystem::copy_file(Fp32("lightglue_identity"), model);
  const auto size = std::filesystem::file_size(model);
  r = RunQuantizer(model + " " + model + " --force");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("the output is the input file"));
  EXPECT_EQ(std::filesystem::file_size(model), size);

  // An existing output needs --force.
  std::ofstream(out) << "keep me\n";
  r = RunQuantizer(model + " " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(out + ": exists; pass --force"));
  EXPECT_EQ(std::filesystem::file_size(out), 8u);
  r = RunQuantizer(model + " " + out + " --force --quiet");
  EXPECT_EQ(r.status, 0) << r.output;
  if (OnnxRuntimeAvailable()) {
    EXPECT_EQ(OnnxModel(out).inputs().size(), 4u);
  }

  // A model with nothing to quantise (an already quantised one) is refused, naming it.
  r = RunQuantizer(out + " " + (dir / "twice.onnx").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(out + ": already quantised"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cairn::plugins::superpoint_lightglue
