// Replay mode of the fuzz targets: every seed (generated, fuzz_entry_points.h Seeds) and every
// committed corpus file (fuzz/corpus/<entry point>/, e.g. inputs a fuzzer once crashed on) goes
// through the same entry points as the libFuzzer targets, in the ordinary build. A crash fails
// the test binary; each input must either be accepted or rejected with a message, and the valid
// seeds must be accepted (so a broken fixture cannot hide the parser).
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "fuzz_entry_points.h"

namespace cairn::fuzz {
namespace {

namespace fs = std::filesystem;

class FuzzReplayTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("cairn_fuzz_replay_" + GetParam() + "_" +
             std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
    fs::remove_all(root_);
    CreateFixture(root_.string());
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  fs::path root_;
};

TEST_P(FuzzReplayTest, SeedsAreAcceptedOrRejectedWithAMessage) {
  const EntryPoint& entry = FindEntryPoint(EntryPoints(), GetParam());
  const auto seeds = Seeds(entry, (root_ / "scratch").string());
  ASSERT_GE(seeds.size(), 4u);
  int rejected = 0;
  for (const auto& [name, bytes] : seeds) {
    SCOPED_TRACE(name);
    const Outcome o = RunOne(entry, bytes, root_.string());
    if (name.rfind("valid_", 0) == 0) {
      EXPECT_TRUE(o.accepted) << o.error;
    } else if (!o.accepted) {
      ++rejected;
      EXPECT_FALSE(o.error.empty());
    }
  }
  // The empty file at least is bad input for every reader but the trajectories and the config.
  EXPECT_GE(rejected, 1);
}

TEST_P(FuzzReplayTest, CommittedCorpusReplays) {
  const EntryPoint& entry = FindEntryPoint(EntryPoints(), GetParam());
  const fs::path corpus = fs::path(CAIRN_FUZZ_CORPUS_DIR) / entry.name;
  std::error_code ec;
  if (!fs::is_directory(corpus, ec)) GTEST_SKIP() << "no committed corpus in " << corpus;
  int files = 0;
  for (const fs::directory_entry& f : fs::directory_iterator(corpus)) {
    if (!f.is_regular_file()) continue;
    SCOPED_TRACE(f.path().string());
    std::ifstream in(f.path(), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    const Outcome o = RunOne(entry, bytes.str(), root_.string());
    if (!o.accepted) EXPECT_FALSE(o.error.empty());
    ++files;
  }
  EXPECT_GT(files, 0);
}

std::vector<std::string> Names() {
  std::vector<std::string> names;
  for (const EntryPoint& e : EntryPoints()) names.emplace_back(e.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(AllReaders, FuzzReplayTest, ::testing::ValuesIn(Names()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace cairn::fuzz
