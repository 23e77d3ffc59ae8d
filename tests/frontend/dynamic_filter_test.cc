// DynamicFeatureFilter (SAM-SLAM §III) with known answers: each equation by hand (eq. 10 mean
// flow, eq. 11-12 epipolar line and distance, eq. 13-15 depth error), then the tests on synthetic
// correspondences of a camera with known motion (points moving off their epipolar plane caught by
// the epipolar test, a point moving along its epipolar line caught only by the RGB-D depth test,
// a stationary camera's movers caught by the flow test), then LK on images with known shifts.
#include "cairn/frontend/dynamic_filter.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

namespace cairn::frontend {
namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr double kFocal = 500.0;

factors::Camera Pinhole() {
  return factors::Camera::Create(factors::CameraModelType::kPinhole, kWidth, kHeight,
                                 {kFocal, kFocal, 319.5, 239.5});
}

Eigen::Vector2d Pixel(const Eigen::Vector3d& p) {
  return {kFocal * p.x() / p.z() + 319.5, kFocal * p.y() / p.z() + 239.5};
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// ---- the equations by hand ---------------------------------------------------------------------

TEST(DynamicFilterEquations, MeanFlowIsTheAverageMagnitudeOfTrackedTracks) {  // eq. 10
  std::vector<FeatureTrack> tracks(3);
  tracks[0].previous = {0, 0};
  tracks[0].current = {3, 4};  // 5
  tracks[1].previous = {10, 10};
  tracks[1].current = {10, 11};  // 1
  tracks[2].previous = {0, 0};
  tracks[2].current = {100, 0};
  tracks[2].tracked = false;  // ignored
  EXPECT_DOUBLE_EQ(MeanFlow(tracks), 3.0);
  EXPECT_DOUBLE_EQ(MeanFlow({}), 0.0);
}

TEST(DynamicFilterEquations, EpipolarLineAndDistanceOfASidewaysTranslation) {  // eq. 11-12
  // E = [t]x R with t = (1, 0, 0), R = I: the epipolar line of (u, v) is y = v.
  const Eigen::Matrix3d E = Skew(Eigen::Vector3d(1, 0, 0));
  const Eigen::Vector2d x1(0.2, -0.1);
  const Eigen::Vector3d line = EpipolarLine(E, x1);
  EXPECT_NEAR(line.x(), 0.0, 1e-15);
  EXPECT_NEAR(line.y(), -1.0, 1e-15);
  EXPECT_NEAR(line.z(), -0.1, 1e-15);
  EXPECT_NEAR(EpipolarDistance(E, x1, {0.5, -0.1}), 0.0, 1e-15);
  EXPECT_NEAR(EpipolarDistance(E, x1, {-0.7, 0.2}), 0.3, 1e-15);
  EXPECT_TRUE(std::isinf(EpipolarDistance(Eigen::Matrix3d::Zero(), x1, x1)));
}

TEST(DynamicFilterEquations, EpipolarDistanceIsZeroForAStaticPointOfAGeneralMotion) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.3, 1.0, -0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.2, -0.05, 0.3);
  const Eigen::Matrix3d E = Skew(t) * R;  // x_cur^T E x_prev = 0
  const Eigen::Vector3d P(0.4, -0.3, 3.0);
  const Eigen::Vector3d Q = R * P + t;
  EXPECT_NEAR(EpipolarDistance(E, P.hnormalized(), Q.hnormalized()), 0.0, 1e-12);
  // Moved 0.1 m along the epipolar plane's normal: off the line.
  const Eigen::Vector3d n = (R * P).cross(t).normalized();
  EXPECT_GT(EpipolarDistance(E, P.hnormalized(), (Q + 0.1 * n).hnormalized()) * kFocal, 5.0);
}

TEST(DynamicFilterEquations, PredictedDepthAndDepthErrorRatio) {  // eq. 13-15
  // Camera moved 0.5 m forward: a static point at z = 3 is at z = 2.5.
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d t(0, 0, -0.5);
  EXPECT_DOUBLE_EQ(PredictedDepth(R, t, {0.1, 0.2}, 3.0), 2.5);
  EXPECT_NEAR(DepthErrorRatio(2.4, 2.5), 24.0, 1e-9);
  EXPECT_TRUE(std::isinf(DepthErrorRatio(2.5, 2.5)));
  EXPECT_DOUBLE_EQ(DepthErrorRatio(2.0, 3.0), 2.0);
}

TEST(DynamicFilterOptions, CheckNamesTheBadField) {
  DynamicFilterOptions o;
  EXPECT_NO_THROW(o.Check());
  o.lk_window = 10;
  EXPECT_THROW(
      {
        try {
          o.Check();
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("dynamic.lk_window"), std::string::npos);
          throw;
        }
      },
      std::invalid_argument);
  o = DynamicFilterOptions();
  o.depth_ratio_threshold = 1.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = DynamicFilterOptions();
  o.epipolar_threshold = 0.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

// ---- synthetic correspondences -----------------------------------------------------------------

struct Scene {
  std::vector<FeatureTrack> tracks;
  std::vector<bool> moving;
};

// Static points in front of a camera moving by cur_from_prev = (R, t), seen with 0.1 px noise,
// plus `num_movers` points moved 0.1 m off their epipolar plane between the frames.
Scene MakeScene(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, int num_static, int num_movers,
                bool with_depth, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-2.0, 2.0), uy(-1.5, 1.5), uz(2.5, 7.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  Scene s;
  while (static_cast<int>(s.tracks.size()) < num_static + num_movers) {
    const bool mover = static_cast<int>(s.tracks.size()) >= num_static;
    const Eigen::Vector3d P(ux(rng), uy(rng), uz(rng));
    Eigen::Vector3d Q = R * P + t;
    if (mover) Q += 0.1 * (R * P).cross(t).normalized();
    FeatureTrack track;
    track.previous = Pixel(P) + Eigen::Vector2d(noise(rng), noise(rng));
    track.current = Pixel(Q) + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d border(20, 20);
    if ((track.previous.array() < border.array()).any() ||
        (track.current.array() < border.array()).any() || track.previous.x() > kWidth - 20 ||
        track.current.x() > kWidth - 20 || track.previous.y() > kHeight - 20 ||
        track.current.y() > kHeight - 20) {
      continue;
    }
    if (with_depth) {
      track.previous_depth = P.z();
      track.current_depth = Q.z();
    }
    s.tracks.push_back(track);
    s.moving.push_back(mover);
  }
  return s;
}

const Eigen::Matrix3d kR =
    Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
const Eigen::Vector3d kT(0.08, 0.01, -0.05);

TEST(DynamicFilterClassify, EpipolarTestRejectsPointsMovingOffTheirEpipolarPlane) {
  const Scene s = MakeScene(kR, kT, 300, 40, /*with_depth=*/false, 1);
  const DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
  const DynamicFilterResult r = filter.Classify(s.tracks);
  ASSERT_TRUE(r.has_epipolar);
  EXPECT_FALSE(r.has_pose);  // no depth
  EXPECT_FALSE(r.stationary);
  int movers_caught = 0, static_rejected = 0;
  for (std::size_t i = 0; i < s.tracks.size(); ++i) {
    if (s.moving[i]) movers_caught += r.dynamic(static_cast<int>(i)) ? 1 : 0;
    if (!s.moving[i]) static_rejected += r.dynamic(static_cast<int>(i)) ? 1 : 0;
  }
  EXPECT_EQ(movers_caught, 40);
  EXPECT_LE(static_rejected, 3);  // 0.1 px noise against a 1 px threshold
  EXPECT_EQ(r.num_tracked, 340);
  EXPECT_EQ(r.num_rejected(), movers_caught + static_rejected);
  EXPECT_GT(r.num_epipolar, 30);
}

TEST(DynamicFilterClassify, APointMovingAlongItsEpipolarLineIsCaughtOnlyByTheDepthTest) {
  for (const bool with_depth : {false, true}) {
    SCOPED_TRACE(with_depth ? "RGB-D" : "no depth");
    Scene s = MakeScene(kR, kT, 200, 0, with_depth, 2);
    // P moves 30 % further along its ray from the previous camera: the same previous pixel, a
    // current pixel on the epipolar line of the previous one.
    const Eigen::Vector3d P(0.3, 0.2, 4.0);
    const Eigen::Vector3d moved = 1.3 * P;
    FeatureTrack track;
    track.previous = Pixel(P);
    track.current = Pixel(kR * moved + kT);
    if (with_depth) {
      track.previous_depth = P.z();
      track.current_depth = (kR * moved + kT).z();
    }
    s.tracks.push_back(track);
    const DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
    const DynamicFilterResult r = filter.Classify(s.tracks);
    ASSERT_TRUE(r.has_epipolar);
    const int last = static_cast<int>(s.tracks.size()) - 1;
    // Invisible to the epipolar test.
    const Eigen::Vector2d x1 = P.hnormalized(), x2 = (kR * moved + kT).hnormalized();
    EXPECT_LT(EpipolarDistance(Skew(kT) * kR, x1, x2), 1e-12);
    if (with_depth) {
      ASSERT_TRUE(r.has_pose);
      EXPECT_NEAR((r.translation - kT).norm(), 0.0, 0.01);
      EXPECT_EQ(r.reason[static_cast<std::size_t>(last)], DynamicReason::kDepth);
      EXPECT_LE(r.num_depth, 3);  // the mover and at most noise
    } else {
      EXPECT_EQ(r.reason[static_cast<std::size_t>(last)], DynamicReason::kStatic);
    }
  }
}

TEST(DynamicFilterClassify, StationaryCameraRejectsByFlow) {
  Scene s = MakeScene(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 200, 0, false, 3);
  std::vector<bool> moving(s.tracks.size(), false);
  for (int k = 0; k < 30; ++k) {  // movers: 3 px of flow
    FeatureTrack track;
    track.previous = {100.0 + 10 * k, 200.0};
    track.current = track.previous + Eigen::Vector2d(3.0, 0.0);
    s.tracks.push_back(track);
    moving.push_back(true);
  }
  const DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
  const DynamicFilterResult r = filter.Classify(s.tracks);
  EXPECT_TRUE(r.stationary);
  EXPECT_FALSE(r.has_epipolar);  // no baseline
  for (std::size_t i = 0; i < s.tracks.size(); ++i) {
    EXPECT_EQ(r.dynamic(static_cast<int>(i)), moving[i]) << "track " << i;
  }
  EXPECT_EQ(r.num_flow, 30);
}

TEST(DynamicFilterClassify, FlowTestRejectsTracksFarAboveTheMeanFlow) {
  Scene s = MakeScene(kR, kT, 200, 0, false, 4);
  const double v = MeanFlow(s.tracks);
  FeatureTrack fast;
  fast.previous = {300, 200};
  fast.current = fast.previous + Eigen::Vector2d(8.0 * v, 0.0);
  s.tracks.push_back(fast);
  const DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
  const DynamicFilterResult r = filter.Classify(s.tracks);
  EXPECT_EQ(r.reason.back(), DynamicReason::kFlow);
  EXPECT_NEAR(r.flow_threshold, MeanFlow(s.tracks), 1e-12);
}

// Step 6: a static-looking track amid rejected ones is rejected by region; off by default.
TEST(DynamicFilterClassify, RegionConsistencyRejectsTracksAmidRejectedOnes) {
  Scene s = MakeScene(kR, kT, 300, 0, false, 6);
  // A cluster of 12 points moving off their epipolar planes, and a static point amid them.
  const Eigen::Vector3d centre(1.4, -0.7, 3.0);
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector3d P = centre + 0.05 * Eigen::Vector3d(std::cos(k), std::sin(k), 0.0);
    const Eigen::Vector3d Q = kR * P + kT + 0.1 * (kR * P).cross(kT).normalized();
    FeatureTrack t;
    t.previous = Pixel(P);
    t.current = Pixel(Q);
    s.tracks.push_back(t);
  }
  // A static point at the cluster's centre (its current pixel ~16 px from the movers').
  FeatureTrack amid;
  amid.previous = Pixel(centre);
  amid.current = Pixel(kR * centre + kT);
  s.tracks.push_back(amid);
  const DynamicFeatureFilter off(DynamicFilterOptions(), Pinhole());
  const DynamicFilterResult r_off = off.Classify(s.tracks);
  EXPECT_EQ(r_off.reason.back(), DynamicReason::kStatic);
  EXPECT_EQ(r_off.num_region, 0);
  DynamicFilterOptions o;
  o.region_radius = 40.0;
  const DynamicFeatureFilter on(o, Pinhole());
  const DynamicFilterResult r = on.Classify(s.tracks);
  EXPECT_EQ(r.reason.back(), DynamicReason::kRegion);
  EXPECT_LE(r.num_region, 3);  // the static points far from the cluster stay
}

TEST(DynamicFilterClassify, TooFewTracksRunNoGeometricTest) {
  const Scene s = MakeScene(kR, kT, 10, 2, true, 5);
  const DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
  const DynamicFilterResult r = filter.Classify(s.tracks);
  EXPECT_FALSE(r.has_epipolar);
  EXPECT_FALSE(r.has_pose);
  const DynamicFilterResult empty = filter.Classify({});
  EXPECT_EQ(empty.num_tracked, 0);
  EXPECT_EQ(empty.num_rejected(), 0);
}

// ---- images (LK)
// ---------------------------------------------------------------------------------

cv::Mat Texture(int width, int height, int seed) {
  cv::Mat noise(height, width, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat smooth;
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 2.0);
  cv::normalize(smooth, smooth, 0, 255, cv::NORM_MINMAX);
  return smooth;
}

std::vector<Keypoint> Corners(const cv::Mat& gray) {
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(gray, corners, 600, 0.01, 8);
  std::vector<Keypoint> keypoints;
  for (const cv::Point2f& c : corners) {
    Keypoint kp;
    kp.x = c.x;
    kp.y = c.y;
    keypoints.push_back(kp);
  }
  return keypoints;
}

TEST(DynamicFilterImages, LucasKanadeRecoversAKnownShift) {
  const cv::Mat wide = Texture(kWidth + 10, kHeight + 10, 11);
  const cv::Mat previous = wide(cv::Rect(5, 5, kWidth, kHeight)).clone();
  // The scene moves by (+2, +1) px: the current image is the previous one shifted.
  const cv::Mat current = wide(cv::Rect(3, 4, kWidth, kHeight)).clone();
  DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
  const DynamicFilterResult first = filter.Filter(previous, Corners(previous));
  EXPECT_EQ(first.num_tracked, 0);  // nothing to track from
  const std::vector<Keypoint> keypoints = Corners(current);
  const DynamicFilterResult r = filter.Filter(current, keypoints);
  ASSERT_GT(r.num_tracked, 0.9 * keypoints.size());
  int exact = 0;  // within 0.1 px (a corner at the border may see the crop's edge)
  for (const FeatureTrack& t : r.tracks) {
    if (!t.tracked) continue;
    const Eigen::Vector2d flow = t.current - t.previous;
    exact += (flow - Eigen::Vector2d(2.0, 1.0)).norm() < 0.1 ? 1 : 0;
  }
  EXPECT_GE(exact, 0.98 * r.num_tracked);
  EXPECT_NEAR(r.flow_threshold, std::sqrt(5.0), 0.05);
  EXPECT_TRUE(r.has_epipolar || r.num_tracked < 15);
  EXPECT_LE(r.num_rejected(), 0.02 * r.num_tracked);
}

TEST(DynamicFilterImages, StaticCameraAndAMovingPatch) {
  const cv::Mat background = Texture(kWidth, kHeight, 12);
  const cv::Mat patch = Texture(120, 120, 13);
  cv::Mat previous = background.clone(), current = background.clone();
  const cv::Rect before(200, 150, 120, 120), after(206, 152, 120, 120);  // moved by (6, 2) px
  patch.copyTo(previous(before));
  patch.copyTo(current(after));
  DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
  filter.Filter(previous, Corners(previous));
  const std::vector<Keypoint> keypoints = Corners(current);
  const DynamicFilterResult r = filter.Filter(current, keypoints);
  EXPECT_TRUE(r.stationary);
  int inside = 0, inside_rejected = 0, outside_rejected = 0;
  const cv::Rect core(after.x + 10, after.y + 10, after.width - 20, after.height - 20);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    const bool in_core = core.contains(keypoints[i].pt());
    const bool near_patch =
        cv::Rect(after.x - 20, after.y - 20, after.width + 40, after.height + 40)
            .contains(keypoints[i].pt());
    if (in_core) {
      ++inside;
      inside_rejected += r.dynamic(static_cast<int>(i)) ? 1 : 0;
    } else if (!near_patch) {
      outside_rejected += r.dynamic(static_cast<int>(i)) ? 1 : 0;
    }
  }
  ASSERT_GT(inside, 10);
  EXPECT_GE(inside_rejected, inside - 1);
  EXPECT_EQ(outside_rejected, 0);
}

// Step 5: a patch that moved (rejected by flow) and then stops stays rejected for
// propagation_frames frames along its tracks; with propagation off it is static at once.
TEST(DynamicFilterImages, ARejectionPropagatesAlongItsTracks) {
  const cv::Mat background = Texture(kWidth, kHeight, 15);
  const cv::Mat patch = Texture(120, 120, 16);
  cv::Mat a = background.clone(), b = background.clone();
  patch.copyTo(a(cv::Rect(200, 150, 120, 120)));
  const cv::Rect moved(207, 150, 120, 120);
  patch.copyTo(b(moved));
  const cv::Rect core(moved.x + 12, moved.y + 12, moved.width - 24, moved.height - 24);
  for (const int frames : {0, 2}) {
    SCOPED_TRACE(frames);
    DynamicFilterOptions o;
    o.propagation_frames = frames;
    DynamicFeatureFilter filter(o, Pinhole());
    filter.Filter(a, Corners(a));
    const std::vector<Keypoint> kb = Corners(b);
    const DynamicFilterResult rb = filter.Filter(b, kb);  // the patch moves: flow
    int moving = 0;
    for (std::size_t i = 0; i < kb.size(); ++i) {
      if (core.contains(kb[i].pt())) moving += rb.dynamic(static_cast<int>(i)) ? 1 : 0;
    }
    ASSERT_GT(moving, 10);
    // It stands still now: frame c = b, d = b.
    for (int step = 1; step <= 2; ++step) {
      const DynamicFilterResult r = filter.Filter(b, kb);
      int propagated = 0;
      for (std::size_t i = 0; i < kb.size(); ++i) {
        if (!core.contains(kb[i].pt())) continue;
        propagated += r.reason[i] == DynamicReason::kPropagated ? 1 : 0;
      }
      if (step < frames + 1) {
        EXPECT_GE(propagated, moving - 2) << "step " << step;
      } else {
        EXPECT_EQ(propagated, 0) << "step " << step;
      }
      EXPECT_EQ(r.num_propagated, r.num_rejected());  // no test fires on a still image
    }
  }
}

TEST(DynamicFilterImages, BadInputThrowsAndResetForgets) {
  DynamicFeatureFilter filter(DynamicFilterOptions(), Pinhole());
  EXPECT_THROW(filter.Filter(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), {}), std::invalid_argument);
  const cv::Mat image = Texture(kWidth, kHeight, 14);
  EXPECT_THROW(filter.Filter(image, {}, cv::Mat(10, 10, CV_32FC1)), std::invalid_argument);
  filter.Filter(image, Corners(image));
  filter.Reset();
  EXPECT_EQ(filter.Filter(image, Corners(image)).num_tracked, 0);
}

}  // namespace
}  // namespace cairn::frontend
