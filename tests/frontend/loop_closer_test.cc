// LoopCloser on small scenes with known answers: detection (covisibility groups, temporal
// consistency) with hand-made bag-of-words descriptions in the bow plugin's inverted index, and
// verification of a known loop between two synthetic keyframes.
#include "cairn/frontend/loop_closer.h"

#include <cmath>
#include <memory>
#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/factors/camera.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/bow/bow_database.h"

namespace cairn::frontend {
namespace {

using factors::SE3d;
using factors::Sim3d;
using factors::SO3d;

// A recognizer over hand-made descriptions: the bow plugin's inverted index, L1 scores.
class HandMadeRecognizer final : public PlaceRecognizer {
 public:
  PlaceDescription Describe(const FeatureSet& features) const override {
    PlaceDescription d;
    d.num_features = features.size();
    return d;
  }
  void CheckDescriptor(const std::string&, DescriptorMetric, int) const override {}
  double Score(const PlaceDescription& a, const PlaceDescription& b) const override {
    return L1Score(a, b);
  }
  void Add(backend::KeyframeId id, PlaceDescription d) override { db_.Add(id, std::move(d)); }
  bool Erase(backend::KeyframeId id) override { return db_.Erase(id); }
  std::vector<PlaceCandidate> Query(const PlaceDescription& q,
                                    const PlaceQueryOptions& o) const override {
    return db_.Query(q, o);
  }
  std::shared_ptr<const PlaceDescription> Find(backend::KeyframeId id) const override {
    return db_.Find(id);
  }
  std::size_t size() const override { return db_.size(); }
  std::string name() const override { return "hand_made"; }

 private:
  plugins::bow::BowDatabase db_{1000};
};

// Place p is seen as words {p, p + 1}, half the weight each: neighbouring places share a word.
PlaceDescription PlaceWords(int place) {
  PlaceDescription d;
  d.words = {{static_cast<WordId>(place), 0.5f}, {static_cast<WordId>(place + 1), 0.5f}};
  d.num_features = 2;
  return d;
}

factors::CameraRig PinholeRig() {
  factors::CameraRig rig;
  rig.AddCamera("cam0",
                factors::Camera::Create(factors::CameraModelType::kPinhole, 640, 480,
                                        {450, 450, 319.5, 239.5}),
                SE3d());
  return rig;
}

std::unique_ptr<Matcher> OrbMatcher() {
  return BuiltinPlugins().CreateMatcher("orb", PluginOptions());
}

// Keyframes 0 .. n-1 in a chain: keyframe i observes landmarks of i-2 .. i (covisible with its
// two neighbours on each side).
backend::Map ChainMap(int n) {
  backend::Map map;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 5; ++k) {
      backend::Landmark l;
      l.id = i * 5 + k;
      l.point_in_world = Eigen::Vector3d(i, k, 5);
      map.AddLandmark(l);
    }
    backend::Keyframe kf;
    kf.id = i;
    for (int j = std::max(0, i - 2); j <= i; ++j) {
      for (int k = 0; k < 5; ++k) {
        backend::Observation o;
        o.keyframe_id = i;
        o.landmark_id = j * 5 + k;
        kf.observations.push_back(o);
      }
    }
    map.AddKeyframe(kf);
  }
  return map;
}

struct DetectionScene {
  backend::Map map = ChainMap(40);
  HandMadeRecognizer recognizer;
  KeyframeFeatureStore store;
  factors::CameraRig rig = PinholeRig();
  std::unique_ptr<LoopCloser> closer;

  DetectionScene() {
    closer = std::make_unique<LoopCloser>(LoopClosingOptions(), true, rig, &recognizer, &store,
                                          &map, OrbMatcher(), nullptr);
    for (int i = 0; i < 30; ++i) recognizer.Add(i, PlaceWords(i));  // the first lap
  }
  // Keyframe `id` sees place `place`: its consistent candidates, then it joins the database.
  std::vector<backend::KeyframeId> Visit(backend::KeyframeId id, int place) {
    const PlaceDescription d = PlaceWords(place);
    std::vector<backend::KeyframeId> out = closer->DetectCandidates(id, d);
    recognizer.Add(id, d);
    return out;
  }
};

TEST(LoopDetection, NeedsThreeConsecutiveConsistentKeyframes) {
  DetectionScene s;
  // Keyframes 30, 31, 32 revisit places 3, 4, 5: candidates 3, 4, 5, whose covisibility groups
  // overlap; the third in a row is consistent.
  EXPECT_TRUE(s.Visit(30, 3).empty());
  EXPECT_TRUE(s.Visit(31, 4).empty());
  EXPECT_EQ(s.Visit(32, 5), std::vector<backend::KeyframeId>{5});
  EXPECT_EQ(s.Visit(33, 6), std::vector<backend::KeyframeId>{6});
}

TEST(LoopDetection, AnAliasedHitBreaksTheChain) {
  DetectionScene s;
  EXPECT_TRUE(s.Visit(30, 3).empty());
  EXPECT_TRUE(s.Visit(31, 4).empty());
  EXPECT_TRUE(s.Visit(32, 20).empty());  // one look-alike of place 20: a group of its own
  EXPECT_TRUE(s.Visit(33, 6).empty());   // the chain of 3, 4 starts again
  EXPECT_TRUE(s.Visit(34, 7).empty());
  EXPECT_EQ(s.Visit(35, 8), std::vector<backend::KeyframeId>{8});
}

TEST(LoopDetection, CovisibleAndRecentKeyframesAreNeverCandidates) {
  DetectionScene s;
  // Keyframe 30 sees the place of keyframe 25 (recent: within min_keyframe_gap) and of 28, 29
  // (covisible): nothing, however often.
  for (backend::KeyframeId id : {30, 31, 32, 33}) {
    EXPECT_TRUE(s.Visit(id, static_cast<int>(id) - 5).empty()) << "keyframe " << id;
  }
}

// Two keyframes seeing the same 150 points, the second one's map drifted by D: verification must
// measure the true relative pose and pair every landmark of the second with the first's.
TEST(LoopVerification, MeasuresAKnownLoopAndPairsTheDuplicates) {
  const factors::CameraRig rig = PinholeRig();
  const factors::Camera& camera = rig.camera(0);
  const SE3d world_from_c(SO3d::Exp(Eigen::Vector3d(0, 0.05, 0)), Eigen::Vector3d(0, 0, 0));
  const SE3d world_from_q(SO3d::Exp(Eigen::Vector3d(0.02, -0.06, 0.01)),
                          Eigen::Vector3d(0.3, -0.1, 0.2));
  const SE3d drift(SO3d::Exp(Eigen::Vector3d(0, 0, 0.3)), Eigen::Vector3d(2.0, -1.0, 0.5));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  backend::Map map;
  KeyframeFeatureStore store;
  FeatureSet fc, fq;
  for (FeatureSet* f : {&fc, &fq}) {
    f->descriptor_type = "orb";
    f->image_size = cv::Size(640, 480);
  }
  backend::Keyframe kc, kq;
  kc.id = 0;
  kq.id = 20;
  kc.SetWorldFromBody(world_from_c);
  kq.SetWorldFromBody(drift * world_from_q);
  std::vector<cv::Mat> rows;
  for (int i = 0; i < 150; ++i) {
    const Eigen::Vector3d p = world_from_c * Eigen::Vector3d(2 * u(rng), 1.5 * u(rng), 5 + u(rng));
    Eigen::Vector2d uc, uq;
    ASSERT_TRUE(camera.Project(world_from_c.Inverse() * p, &uc));
    ASSERT_TRUE(camera.Project(world_from_q.Inverse() * p, &uq));
    cv::Mat d(1, 32, CV_8U);
    cv::randu(d, 0, 256);
    for (auto [f, uv, kf, lid, point] :
         {std::tuple{&fc, uc, &kc, backend::LandmarkId(i), p},
          std::tuple{&fq, uq, &kq, backend::LandmarkId(1000 + i), drift * p}}) {
      Keypoint k;
      k.x = static_cast<float>(uv.x());
      k.y = static_cast<float>(uv.y());
      f->keypoints.push_back(k);
      f->descriptors.push_back(d);
      backend::Landmark l;
      l.id = lid;
      l.point_in_world = point;
      map.AddLandmark(l);
      backend::Observation o;
      o.keyframe_id = kf->id;
      o.landmark_id = lid;
      o.uv = uv;
      o.feature_index = f->size() - 1;
      kf->observations.push_back(o);
    }
  }
  map.AddKeyframe(kc);
  map.AddKeyframe(kq);
  store.Add(0, std::make_shared<const FeatureSet>(fc));
  store.Add(20, std::make_shared<const FeatureSet>(fq));
  HandMadeRecognizer recognizer;
  LoopCloser closer(LoopClosingOptions(), true, rig, &recognizer, &store, &map, OrbMatcher(),
                    nullptr);
  LoopEvent event;
  const std::optional<LoopClosure> closure = closer.Verify(20, 0, &event);
  ASSERT_TRUE(closure.has_value()) << event.stage << ": " << event.reason;
  EXPECT_EQ(event.matches, 150);
  EXPECT_EQ(event.loop_matches, 150);
  const Sim3d truth(world_from_c.Inverse() * world_from_q);
  const Sim3d& measured = closure->constraint.match_S_query;
  EXPECT_LT((measured.translation() - truth.translation()).norm(), 1e-3);
  EXPECT_LT((measured.rotation().Inverse() * truth.rotation()).Log().norm(), 1e-4);
  EXPECT_DOUBLE_EQ(measured.scale(), 1.0);
  ASSERT_EQ(closure->fuse.size(), 150u);
  for (const auto& [keep, remove] : closure->fuse) EXPECT_EQ(remove, keep + 1000);

  // An unrelated keyframe (shuffled descriptors) is rejected at matching, with a reason.
  FeatureSet other = fq;
  cv::randu(other.descriptors, 0, 256);
  store.Add(20, std::make_shared<const FeatureSet>(other));
  LoopEvent rejected;
  EXPECT_FALSE(closer.Verify(20, 0, &rejected).has_value());
  EXPECT_EQ(rejected.stage, "matching");
  EXPECT_FALSE(rejected.reason.empty());
}

}  // namespace
}  // namespace cairn::frontend
