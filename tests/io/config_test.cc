#include "cairn/io/config.h"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/core/enum_names.h"
#include "io/io_test_util.h"

namespace cairn::io {
namespace {

using test::ExpectError;
using test::ReadText;
using test::TempDir;
using test::WriteText;
using ::testing::HasSubstr;

// A local stand-in for another module's Options (io never includes those modules).
enum class Mode { kFast, kAccurate };
constexpr core::EnumNames<Mode, 2> kModeNames("mode", {{{Mode::kFast, "fast"},
                                                        {Mode::kAccurate, "accurate"}}});
std::string ToString(Mode m) { return kModeNames.ToString(m); }
Mode ModeFromString(const std::string& name) { return kModeNames.FromString(name); }

struct SolverOptions {
  int max_iterations = 10;           // Iterations per solve.
  double tolerance = 1e-6;           // Relative cost decrease to stop.
  bool verbose = false;              // Log progress.
  Mode mode = Mode::kFast;           // Speed/accuracy trade-off.
  std::vector<double> weights{1.0};  // Per-term weights.
  void Check() const {
    if (max_iterations <= 0) {
      throw std::invalid_argument("SolverOptions::max_iterations must be positive");
    }
  }
};

struct Camera {
  std::string name;
  std::vector<int> size;
};

struct AppOptions {
  SolverOptions solver;
  std::string dataset = "none";
  std::int64_t seed = 7;
  std::vector<Camera> cameras;
  void Check() const { solver.Check(); }
};

// The binding functions the system/examples layer would write.
void BindSolver(const ConfigNode& node, SolverOptions* o) {
  node.Get("max_iterations", &o->max_iterations);
  node.Get("tolerance", &o->tolerance);
  node.Get("verbose", &o->verbose);
  node.GetEnum("mode", &o->mode, &ModeFromString);
  node.Get("weights", &o->weights);
}

void BindApp(const ConfigNode& node, AppOptions* o) {
  if (const auto solver = node.Child("solver")) BindSolver(*solver, &o->solver);
  node.GetRequired("dataset", &o->dataset);
  node.Get("seed", &o->seed);
  if (const auto cameras = node.Child("cameras")) {
    for (const ConfigNode& c : cameras->Elements()) {
      Camera camera;
      c.GetRequired("name", &camera.name);
      c.Get("size", &camera.size);
      o->cameras.push_back(camera);
    }
  }
}

AppOptions LoadApp(const std::string& path) {
  return LoadOptions<AppOptions>(ConfigNode::Load(path), BindApp);
}

// Runs `f`, expecting a ParseError whose message is exactly `message`.
TEST(ConfigTest, LoadsValuesAndKeepsDefaults) {
  TempDir dir;
  const std::string path = dir / "app.yaml";
  WriteText(path,
            "# comment\n"
            "solver:\n"
            "  max_iterations: 25\n"
            "  mode: accurate\n"
            "  weights: [0.5, 2, 1e-3]\n"
            "dataset: /data/V1_01_easy\n"
            "cameras:\n"
            "  - name: cam0\n"
            "    size: [752, 480]\n"
            "  - {name: cam1}\n");
  const AppOptions o = LoadApp(path);
  EXPECT_EQ(o.solver.max_iterations, 25);
  EXPECT_EQ(o.solver.tolerance, 1e-6);  // Default kept.
  EXPECT_FALSE(o.solver.verbose);
  EXPECT_EQ(o.solver.mode, Mode::kAccurate);
  EXPECT_EQ(ToString(o.solver.mode), "accurate");
  EXPECT_EQ(o.solver.weights, (std::vector<double>{0.5, 2.0, 1e-3}));
  EXPECT_EQ(o.dataset, "/data/V1_01_easy");
  EXPECT_EQ(o.seed, 7);
  ASSERT_EQ(o.cameras.size(), 2u);
  EXPECT_EQ(o.cameras[0].size, (std::vector<int>{752, 480}));
  EXPECT_EQ(o.cameras[1].name, "cam1");
  EXPECT_TRUE(o.cameras[1].size.empty());
}

TEST(ConfigTest, ScalarTypes) {
  const ConfigNode n = ConfigNode::Parse(
      "a: yes\nb: False\nc: -12\nd: 9000000000\ne: \"text\"\nf: +2.5\ng: ~\nh:\n");
  bool a = false, b = true;
  int c = 0;
  std::int64_t d = 0;
  std::string e;
  double f = 0.0, g = 3.0, h = 4.0;
  EXPECT_TRUE(n.Get("a", &a));
  EXPECT_TRUE(n.Get("b", &b));
  EXPECT_TRUE(n.Get("c", &c));
  EXPECT_TRUE(n.Get("d", &d));
  EXPECT_TRUE(n.Get("e", &e));
  EXPECT_TRUE(n.Get("f", &f));
  EXPECT_FALSE(n.Get("g", &g));  // Null: default kept.
  EXPECT_FALSE(n.Get("h", &h));
  EXPECT_FALSE(n.Get("missing", &h));
  EXPECT_TRUE(a);
  EXPECT_FALSE(b);
  EXPECT_EQ(c, -12);
  EXPECT_EQ(d, 9000000000LL);
  EXPECT_EQ(e, "text");
  EXPECT_EQ(f, 2.5);
  EXPECT_EQ(g, 3.0);
  EXPECT_EQ(h, 4.0);
  n.CheckAllKeysUsed();  // Every key was read.
}

TEST(ConfigTest, WrongTypesNameFileLineAndKey) {
  TempDir dir;
  const std::string path = dir / "bad.yaml";
  WriteText(path, "dataset: x\nsolver:\n  max_iterations: ten\n");
  ExpectError([&] { LoadApp(path); },
              path + ":3: solver.max_iterations: expected an integer, found 'ten'");
  WriteText(path, "dataset: x\nsolver:\n  tolerance: 1e-3\n  max_iterations: 1.5\n");
  ExpectError([&] { LoadApp(path); },
              path + ":4: solver.max_iterations: expected an integer, found '1.5'");
  WriteText(path, "dataset: x\nsolver: {tolerance: .nan}\n");
  ExpectError([&] { LoadApp(path); },
              path + ":2: solver.tolerance: expected a finite number, found '.nan'");
  WriteText(path, "dataset: x\nsolver:\n  verbose: maybe\n");
  ExpectError([&] { LoadApp(path); },
              path + ":3: solver.verbose: expected true or false, found 'maybe'");
  WriteText(path, "dataset: x\nsolver:\n  weights: [1, 2,\n    x]\n");
  ExpectError([&] { LoadApp(path); },
              path + ":4: solver.weights[2]: expected a finite number, found 'x'");
  WriteText(path, "dataset: x\nsolver: 3\n");
  ExpectError([&] { LoadApp(path); },
              path + ":2: solver: expected a map (to look up 'max_iterations'), found '3'");
  WriteText(path, "dataset: [a, b]\n");
  ExpectError([&] { LoadApp(path); }, path + ":1: dataset: expected a string, found a sequence");
  WriteText(path, "dataset: x\nseed: 99999999999999999999\n");
  ExpectError([&] { LoadApp(path); },
              path + ":2: seed: expected an integer, found '99999999999999999999'");
}

TEST(ConfigTest, UnknownKeysAreErrors) {
  TempDir dir;
  const std::string path = dir / "typo.yaml";
  WriteText(path, "dataset: x\nsolver:\n  max_iterations: 3\n  max_iteration: 4\n");
  ExpectError([&] { LoadApp(path); },
              path +
                  ":4: unknown key 'solver.max_iteration' (known here: max_iterations, mode, "
                  "tolerance, verbose, weights)");
  WriteText(path, "dataset: x\nsolvr:\n  max_iterations: 3\n");
  ExpectError([&] { LoadApp(path); },
              path + ":2: unknown key 'solvr' (known here: cameras, dataset, seed, solver)");
  WriteText(path, "dataset: x\ncameras:\n  - name: a\n  - name: b\n    sise: [1, 2]\n");
  ExpectError([&] { LoadApp(path); },
              path + ":5: unknown key 'cameras[1].sise' (known here: name, size)");
}

TEST(ConfigTest, CheckFailuresAndMissingKeys) {
  TempDir dir;
  const std::string path = dir / "check.yaml";
  WriteText(path, "dataset: x\nsolver:\n  max_iterations: 0\n");
  // Check() runs on the whole AppOptions, reported at the root.
  ExpectError([&] { LoadApp(path); }, path + ":1: SolverOptions::max_iterations must be positive");
  // Loading the sub-struct on its own reports at the field's key, with its key path (FailCheck).
  const ConfigNode root = ConfigNode::Load(path);
  ExpectError([&] { LoadOptions<SolverOptions>(root.RequiredChild("solver"), BindSolver); },
              path + ":3: solver.max_iterations: must be positive");
  WriteText(path, "solver:\n  max_iterations: 2\n");
  ExpectError([&] { LoadApp(path); }, path + ":1: required key 'dataset' is missing");
  WriteText(path, "dataset: x\nsolver:\n  mode: slow\n");
  ExpectError([&] { LoadApp(path); },
              path + ":3: solver.mode: unknown mode 'slow' (known: fast, accurate)");
}

TEST(ConfigTest, DuplicateKeysAreErrorsAtTheSecondOne) {
  TempDir dir;
  const std::string path = dir / "app.yaml";
  // At the top level (yaml-cpp alone would keep max_iterations: 25 silently).
  WriteText(path, "dataset: x\nsolver:\n  max_iterations: 25\n  mode: fast\ndataset: y\n");
  ExpectError([&] { LoadApp(path); }, path + ":5: duplicate key 'dataset' (first at line 1)");
  // Nested, in a sequence element, in a flow map.
  WriteText(path, "dataset: x\nsolver:\n  max_iterations: 25\n\n  max_iterations: 30\n");
  ExpectError([&] { LoadApp(path); },
              path + ":5: duplicate key 'max_iterations' (first at line 3)");
  WriteText(path, "dataset: x\ncameras:\n  - name: cam0\n  - name: cam1\n    name: cam2\n");
  ExpectError([&] { LoadApp(path); }, path + ":5: duplicate key 'name' (first at line 4)");
  WriteText(path, "dataset: x\ncameras: [{name: a, size: [1, 2], name: b}]\n");
  ExpectError([&] { ConfigNode::Parse(ReadText(path), path); },
              path + ":2: duplicate key 'name' (first at line 2)");
  // The same key in different maps, and a map reused through an alias, are fine.
  WriteText(path,
            "dataset: x\ncameras:\n  - &cam {name: cam0, size: [1, 2]}\n  - *cam\n"
            "  - name: cam1\n");
  const AppOptions o = LoadApp(path);
  ASSERT_EQ(o.cameras.size(), 3u);
  EXPECT_EQ(o.cameras[1].name, "cam0");
  EXPECT_EQ(o.cameras[2].name, "cam1");
}

TEST(ConfigTest, FileProblems) {
  TempDir dir;
  const std::string missing = dir / "missing.yaml";
  try {
    ConfigNode::Load(missing);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(missing + ": cannot open for reading"));
    EXPECT_EQ(e.line(), 0u);
  }
  const std::string syntax = dir / "syntax.yaml";
  WriteText(syntax, "a: 1\nb: [1, 2\nc: 3\n");
  try {
    ConfigNode::Load(syntax);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(syntax + ":"));
    EXPECT_THAT(e.what(), HasSubstr("YAML syntax error"));
    EXPECT_GE(e.line(), 2u);
  }
  // The OpenCV "%YAML:1.0" directive is accepted and line numbers stay those of the file.
  const std::string opencv = dir / "opencv.yaml";
  WriteText(opencv, "%YAML:1.0\nrate_hz: 20\nname: [x]\n");
  const ConfigNode n = ConfigNode::Load(opencv);
  int rate = 0;
  EXPECT_TRUE(n.Get("rate_hz", &rate));
  EXPECT_EQ(rate, 20);
  std::string name;
  ExpectError([&] { n.Get("name", &name); },
              opencv + ":3: name: expected a string, found a sequence");
}

}  // namespace
}  // namespace cairn::io
