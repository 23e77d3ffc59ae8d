// Reproduces evo's published figures for KITTI 00 (evo test/data/res_files, see
// shared/data/evo_test_trajectories/SOURCE.md and reference_results/*/stats.json) to 1e-4
// relative, and checks the TUM / EuRoC files of the same folder for which evo ships no figures.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "cairn/eval/metrics.h"
#include "cairn/io/trajectory_io.h"
#include "common/test_data.h"

namespace cairn::eval {
namespace {

constexpr double kRelTol = 1e-4;
const std::string kDir = "evo_test_trajectories/";

// evo's stats.json values.
struct EvoStats {
  double rmse, mean, median, std, min, max, sse;
};

void ExpectMatchesEvo(const Statistics& s, const EvoStats& evo) {
  EXPECT_NEAR(s.rmse, evo.rmse, kRelTol * evo.rmse);
  EXPECT_NEAR(s.mean, evo.mean, kRelTol * evo.mean);
  EXPECT_NEAR(s.median, evo.median, kRelTol * evo.median);
  EXPECT_NEAR(s.std, evo.std, kRelTol * evo.std);
  EXPECT_NEAR(s.min, evo.min, kRelTol * evo.min);
  EXPECT_NEAR(s.max, evo.max, kRelTol * evo.max);
  EXPECT_NEAR(s.sse, evo.sse, kRelTol * evo.sse);
}

// evo reference_results/orb_ape/stats.json: "APE w.r.t. translation part (m) (with SE(3) Umeyama
// alignment)", KITTI_00_gt.txt vs KITTI_00_ORB.txt.
constexpr EvoStats kOrbApe{1.3034497145650266, 1.1569971285389768,  1.065624769555848,
                           0.6002822693968323, 0.06931322021483087, 3.587949120678954,
                           7715.073440292808};
// reference_results/sptam_ape/stats.json.
constexpr EvoStats kSptamApe{3.738487907582613,  3.4909766330848684, 3.6425846417432637,
                             1.3376748418045645, 0.694787347406252,  7.7689774065713175,
                             63466.34122337722};
// reference_results/orb_rpe/stats.json: "RPE w.r.t. translation part (m) for delta = 10.0 (m)
// using consecutive pairs (not aligned)".
constexpr EvoStats kOrbRpe{0.22626134329310163, 0.16901737200653275,  0.13848432516645606,
                           0.1504238127053164,  0.025322719660754993, 1.2722090778658726,
                           18.07155100048597};
// reference_results/sptam_rpe/stats.json.
constexpr EvoStats kSptamRpe{0.27607109043606004, 0.22284797909537604, 0.1783338691210611,
                             0.16295405851853487, 0.01875232105572263, 1.2065944255781629,
                             27.05641267596711};

TEST(EvoReference, Kitti00ApeOrbSlam) {
  CAIRN_REQUIRE_DATA(gt, kDir + "KITTI_00_gt.txt");
  CAIRN_REQUIRE_DATA(est, kDir + "KITTI_00_ORB.txt");
  // KITTI files carry no times: both use the pose index, so association is one to one.
  const MetricResult r = ComputeApe(io::ReadKittiTrajectory(gt), io::ReadKittiTrajectory(est));
  EXPECT_EQ(r.matched_poses, 4541u);
  ExpectMatchesEvo(r.statistics, kOrbApe);
}

TEST(EvoReference, Kitti00ApeSptam) {
  CAIRN_REQUIRE_DATA(gt, kDir + "KITTI_00_gt.txt");
  CAIRN_REQUIRE_DATA(est, kDir + "KITTI_00_SPTAM.txt");
  const MetricResult r = ComputeApe(io::ReadKittiTrajectory(gt), io::ReadKittiTrajectory(est));
  EXPECT_EQ(r.matched_poses, 4541u);
  ExpectMatchesEvo(r.statistics, kSptamApe);
}

RpeOptions Rpe10m() {
  RpeOptions options;
  options.delta = 10.0;
  options.delta_unit = DeltaUnit::kMeters;
  return options;
}

TEST(EvoReference, Kitti00Rpe10mOrbSlam) {
  CAIRN_REQUIRE_DATA(gt, kDir + "KITTI_00_gt.txt");
  CAIRN_REQUIRE_DATA(est, kDir + "KITTI_00_ORB.txt");
  const io::Trajectory ref = io::ReadKittiTrajectory(gt);
  const io::Trajectory estimate = io::ReadKittiTrajectory(est);
  const MetricResult r = ComputeRpe(ref, estimate, Rpe10m());
  EXPECT_EQ(r.errors.size(), 353u);  // Pairs on the estimate's path (SOURCE.md).
  ExpectMatchesEvo(r.statistics, kOrbRpe);
  // Pairs on the ground truth's path give a different figure (SOURCE.md: 0.218141, 356 pairs).
  RpeOptions from_ref = Rpe10m();
  from_ref.pairs_from_reference = true;
  const MetricResult g = ComputeRpe(ref, estimate, from_ref);
  EXPECT_EQ(g.errors.size(), 356u);
  EXPECT_NEAR(g.statistics.rmse, 0.218141, 1e-6);
}

TEST(EvoReference, Kitti00Rpe10mSptam) {
  CAIRN_REQUIRE_DATA(gt, kDir + "KITTI_00_gt.txt");
  CAIRN_REQUIRE_DATA(est, kDir + "KITTI_00_SPTAM.txt");
  const MetricResult r =
      ComputeRpe(io::ReadKittiTrajectory(gt), io::ReadKittiTrajectory(est), Rpe10m());
  EXPECT_EQ(r.errors.size(), 355u);
  ExpectMatchesEvo(r.statistics, kSptamRpe);
}

TEST(EvoReference, Kitti00WithTheTimesFileGivesTheSameApe) {
  CAIRN_REQUIRE_DATA(gt, kDir + "KITTI_00_gt.txt");
  CAIRN_REQUIRE_DATA(times, kDir + "KITTI_00_gt_times.txt");
  CAIRN_REQUIRE_DATA(est, kDir + "KITTI_00_ORB.txt");
  const MetricResult r =
      ComputeApe(io::ReadKittiTrajectory(gt, times), io::ReadKittiTrajectory(est, times));
  ExpectMatchesEvo(r.statistics, kOrbApe);
}

// ---- TUM RGB-D and EuRoC files --------------------------------------------------------------
// evo ships no figures for these. The values below come from an independent pure-Python
// re-implementation of evo's definitions (association, Umeyama/Horn alignment, APE, RPE with
// pairs on the estimate's path, numpy statistics) that reproduces the four KITTI figures above
// to all printed digits; they are cross-checks, not evo output. Files with duplicated times are
// read with allow_duplicate_timestamps (evo keeps such poses).
io::ReadOptions KeepDuplicates() {
  io::ReadOptions options;
  options.allow_duplicate_timestamps = true;
  return options;
}

struct TumCase {
  const char* gt;
  const char* est;
  AlignmentType alignment;
  PoseRelation relation;
  std::size_t matched;
  double scale;  // Sim(3) only, else 1.
  EvoStats stats;
};

class TumApe : public ::testing::TestWithParam<TumCase> {};

io::Trajectory ReadAny(const std::string& path) {
  const bool csv = path.size() > 4 && path.substr(path.size() - 4) == ".csv";
  return csv ? io::ReadEurocTrajectory(path, KeepDuplicates())
             : io::ReadTumTrajectory(path, KeepDuplicates());
}

TEST_P(TumApe, MatchesTheReimplementation) {
  const TumCase& c = GetParam();
  CAIRN_REQUIRE_DATA(gt, kDir + c.gt);
  CAIRN_REQUIRE_DATA(est, kDir + c.est);
  ApeOptions options;
  options.alignment.type = c.alignment;
  options.relation = c.relation;
  const MetricResult r = ComputeApe(ReadAny(gt), ReadAny(est), options);
  EXPECT_EQ(r.matched_poses, c.matched);
  EXPECT_NEAR(r.alignment.scale, c.scale, kRelTol * c.scale);
  ExpectMatchesEvo(r.statistics, c.stats);
}

INSTANTIATE_TEST_SUITE_P(
    EvoTestData, TumApe,
    ::testing::Values(TumCase{"freiburg1_xyz-groundtruth.txt",
                              "freiburg1_xyz-rgbdslam.txt",
                              AlignmentType::kSE3,
                              PoseRelation::kTranslationPart,
                              785,
                              1.0,
                              {0.01347008885, 0.01202449871, 0.01118318678, 0.006070809206,
                               0.0009550461813, 0.0347595459, 0.1424329855}},
                      TumCase{"freiburg1_xyz-groundtruth.txt",
                              "freiburg1_xyz-rgbdslam.txt",
                              AlignmentType::kSE3,
                              PoseRelation::kRotationAngleDeg,
                              785,
                              1.0,
                              {2.057699602, 2.024695482, 2.000841087, 0.3670638332, 0.7419583982,
                               3.639590831, 3323.790207}},
                      TumCase{"freiburg1_xyz-groundtruth.txt",
                              "freiburg1_xyz-rgbdslam_drift.txt",
                              AlignmentType::kSE3,
                              PoseRelation::kTranslationPart,
                              785,
                              1.0,
                              {0.01347011895, 0.01202451606, 0.01118313796, 0.006070841625,
                               0.0009555203012, 0.03475989717, 0.1424336221}},
                      TumCase{"freiburg1_xyz-groundtruth.txt",
                              "freiburg1_xyz-ORB_kf_mono.txt",
                              AlignmentType::kSim3,
                              PoseRelation::kTranslationPart,
                              32,
                              1.105622364,
                              {0.009754581899, 0.008218698589, 0.00790907026, 0.005254032882,
                               0.001876848097, 0.02792400173, 0.003044859777}},
                      TumCase{"fr2_desk_groundtruth.txt",
                              "fr2_desk_ORB.txt",
                              AlignmentType::kSE3,
                              PoseRelation::kTranslationPart,
                              2174,
                              1.0,
                              {0.008118977562, 0.00749177687, 0.007414629829, 0.003129069507,
                               0.0003496361984, 0.02429959369, 0.1433052899}},
                      TumCase{"fr2_desk_groundtruth.txt",
                              "fr2_desk_ORB_kf_mono.txt",
                              AlignmentType::kSim3,
                              PoseRelation::kTranslationPart,
                              118,
                              2.228021754,
                              {0.007729264783, 0.007103615952, 0.007099822211, 0.003046337884,
                               0.001216359698, 0.0156885576, 0.007049501023}},
                      TumCase{"V102_groundtruth.csv",
                              "V102.txt",
                              AlignmentType::kSE3,
                              PoseRelation::kTranslationPart,
                              798,
                              1.0,
                              {0.09172711521, 0.08152162195, 0.07791194902, 0.04204864825,
                               0.002619987097, 0.2558167338, 6.714263204}},
                      TumCase{"V102_groundtruth.csv",
                              "V102.txt",
                              AlignmentType::kPosYaw,
                              PoseRelation::kTranslationPart,
                              798,
                              1.0,
                              {0.09184279053, 0.08175068309, 0.0776937035, 0.04185599104,
                               0.006795930848, 0.2574973251, 6.731208341}}));

struct TumRpeCase {
  const char* gt;
  const char* est;
  double delta;
  DeltaUnit unit;
  PoseRelation relation;
  std::size_t pairs;
  EvoStats stats;
};

class TumRpe : public ::testing::TestWithParam<TumRpeCase> {};

TEST_P(TumRpe, MatchesTheReimplementation) {
  const TumRpeCase& c = GetParam();
  CAIRN_REQUIRE_DATA(gt, kDir + c.gt);
  CAIRN_REQUIRE_DATA(est, kDir + c.est);
  RpeOptions options;
  options.delta = c.delta;
  options.delta_unit = c.unit;
  options.relation = c.relation;
  const MetricResult r = ComputeRpe(ReadAny(gt), ReadAny(est), options);
  EXPECT_EQ(r.errors.size(), c.pairs);
  ExpectMatchesEvo(r.statistics, c.stats);
}

INSTANTIATE_TEST_SUITE_P(
    EvoTestData, TumRpe,
    ::testing::Values(TumRpeCase{"freiburg1_xyz-groundtruth.txt",
                                 "freiburg1_xyz-rgbdslam.txt",
                                 1,
                                 DeltaUnit::kFrames,
                                 PoseRelation::kTranslationPart,
                                 784,
                                 {0.005764370849, 0.00481560947, 0.004138857799, 0.003168260834,
                                  0.0001710611535, 0.02086581453, 0.02605072949}},
                      TumRpeCase{"freiburg1_xyz-groundtruth.txt",
                                 "freiburg1_xyz-rgbdslam.txt",
                                 1,
                                 DeltaUnit::kFrames,
                                 PoseRelation::kRotationAngleDeg,
                                 784,
                                 {0.353613161, 0.3003065811, 0.2621389997, 0.1867035752,
                                  0.01693714352, 1.633296062, 98.03313785}},
                      TumRpeCase{"freiburg1_xyz-groundtruth.txt",
                                 "freiburg1_xyz-rgbdslam_drift.txt",
                                 1,
                                 DeltaUnit::kFrames,
                                 PoseRelation::kTranslationPart,
                                 784,
                                 {0.005764378833, 0.004815612032, 0.004138810593, 0.003168271467,
                                  0.0001712580426, 0.02086516593, 0.02605080165}},
                      TumRpeCase{"fr2_desk_groundtruth.txt",
                                 "fr2_desk_ORB.txt",
                                 1.0,
                                 DeltaUnit::kMeters,
                                 PoseRelation::kTranslationPart,
                                 18,
                                 {0.01165347531, 0.01055666379, 0.009852635996, 0.004935619159,
                                  0.003107052792, 0.02193402237, 0.002444462762}},
                      TumRpeCase{"V102_groundtruth.csv",
                                 "V102.txt",
                                 1.0,
                                 DeltaUnit::kMeters,
                                 PoseRelation::kTranslationPart,
                                 71,
                                 {0.05323434231, 0.04463068788, 0.03576119443, 0.02901718284,
                                  0.009379413105, 0.1406374371, 0.2012065593}}));

}  // namespace
}  // namespace cairn::eval
