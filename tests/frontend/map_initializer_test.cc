// Two-view initialisation on synthetic scenes: a general 3D scene (essential model) and a planar
// one (homography model) recover the relative pose up to scale, with median depth 1.
#include "cairn/frontend/map_initializer.h"

#include <algorithm>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/factors/camera.h"

namespace cairn::frontend {
namespace {

struct Scene {
  std::vector<Eigen::Vector2d> uv1, uv2;
  factors::SE3d cam1_from_cam2;
};

// Points in front of camera 1 (z in [2, 6] or on the plane z = 4), camera 2 moved sideways.
Scene MakeScene(bool planar, std::uint32_t seed, const factors::Camera& camera) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-2.0, 2.0), z(2.0, 6.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  Scene s;
  s.cam1_from_cam2 = factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.02, -0.08, 0.01)),
                                   Eigen::Vector3d(0.5, 0.05, 0.1));
  const factors::SE3d cam2_from_cam1 = s.cam1_from_cam2.Inverse();
  while (s.uv1.size() < 300) {
    const Eigen::Vector3d p(xy(rng), xy(rng), planar ? 4.0 : z(rng));
    Eigen::Vector2d a, b;
    if (!camera.Project(p, &a) || !camera.Project(cam2_from_cam1 * p, &b)) continue;
    if (!camera.IsInImage(a) || !camera.IsInImage(b)) continue;
    s.uv1.emplace_back(a + Eigen::Vector2d(noise(rng), noise(rng)));
    s.uv2.emplace_back(b + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  // 10 % outliers.
  std::uniform_real_distribution<double> u(0.0, 639.0), v(0.0, 479.0);
  for (int i = 0; i < 30; ++i) s.uv2[i * 10] = Eigen::Vector2d(u(rng), v(rng));
  return s;
}

void ExpectPose(const TwoViewResult& r, const Scene& s) {
  ASSERT_TRUE(r.success);
  const double rotation_error =
      (r.cam1_from_cam2.rotation().Inverse() * s.cam1_from_cam2.rotation()).Log().norm();
  EXPECT_LT(rotation_error, 0.01);
  const double cos_t =
      r.cam1_from_cam2.translation().normalized().dot(s.cam1_from_cam2.translation().normalized());
  EXPECT_GT(cos_t, 0.995);
  std::vector<double> depths;
  for (const auto& p : r.points_in_cam1) {
    if (p) depths.push_back(p->z());
  }
  ASSERT_GE(depths.size(), 200u);
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  EXPECT_NEAR(depths[depths.size() / 2], 1.0, 1e-9);
}

const factors::Camera kCamera =
    factors::Camera::Create(factors::CameraModelType::kPinhole, 640, 480, {500, 500, 319.5, 239.5});

TEST(MapInitializerTest, GeneralSceneUsesTheEssentialModel) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const Scene s = MakeScene(false, seed, kCamera);
    const TwoViewResult r = InitializeTwoView(kCamera, s.uv1, s.uv2);
    EXPECT_FALSE(r.homography);
    ExpectPose(r, s);
  }
}

TEST(MapInitializerTest, PlanarSceneUsesTheHomography) {
  for (std::uint32_t seed : {4u, 5u}) {
    SCOPED_TRACE(seed);
    const Scene s = MakeScene(true, seed, kCamera);
    const TwoViewResult r = InitializeTwoView(kCamera, s.uv1, s.uv2);
    EXPECT_TRUE(r.homography);
    ExpectPose(r, s);
  }
}

TEST(MapInitializerTest, NoParallaxFails) {
  Scene s = MakeScene(false, 7, kCamera);
  s.uv2 = s.uv1;  // no motion at all
  EXPECT_FALSE(InitializeTwoView(kCamera, s.uv1, s.uv2).success);
  EXPECT_THROW(InitializeTwoView(kCamera, s.uv1, {}), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::frontend
