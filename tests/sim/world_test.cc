#include "cairn/sim/world.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cairn/sim/texture.h"

namespace cairn::sim {
namespace {

using factors::SE3d;
using ::testing::AllOf;
using ::testing::HasSubstr;

void ExpectPoseEq(const SE3d& a, const SE3d& b) {
  EXPECT_LT((a.translation() - b.translation()).norm(), 1e-15);
  EXPECT_LT(a.rotation().quaternion().angularDistance(b.rotation().quaternion()), 1e-14);
}

void ExpectTextureEq(const Texture& a, const Texture& b) {
  EXPECT_EQ(a.pattern, b.pattern);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.scale, b.scale);
  EXPECT_EQ(a.resolution, b.resolution);
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.contrast, b.contrast);
  EXPECT_EQ(a.image, b.image);
}

void ExpectBoxEq(const Box& a, const Box& b) {
  ExpectPoseEq(a.world_from_object, b.world_from_object);
  EXPECT_EQ(a.size, b.size);
  for (int f = 0; f < 6; ++f) ExpectTextureEq(a.face_textures[f], b.face_textures[f]);
}

void ExpectWorldEq(const World& a, const World& b) {
  EXPECT_EQ(a.ambient, b.ambient);
  EXPECT_EQ(a.background, b.background);
  ASSERT_EQ(a.lights.size(), b.lights.size());
  for (std::size_t i = 0; i < a.lights.size(); ++i) {
    EXPECT_EQ(a.lights[i].position, b.lights[i].position);
    EXPECT_EQ(a.lights[i].intensity, b.lights[i].intensity);
  }
  ASSERT_EQ(a.planes.size(), b.planes.size());
  for (std::size_t i = 0; i < a.planes.size(); ++i) {
    ExpectPoseEq(a.planes[i].world_from_object, b.planes[i].world_from_object);
    EXPECT_EQ(a.planes[i].size, b.planes[i].size);
    ExpectTextureEq(a.planes[i].texture, b.planes[i].texture);
  }
  ASSERT_EQ(a.boxes.size(), b.boxes.size());
  for (std::size_t i = 0; i < a.boxes.size(); ++i) ExpectBoxEq(a.boxes[i], b.boxes[i]);
  ASSERT_EQ(a.moving_objects.size(), b.moving_objects.size());
  for (std::size_t i = 0; i < a.moving_objects.size(); ++i) {
    const MovingObject& x = a.moving_objects[i];
    const MovingObject& y = b.moving_objects[i];
    ExpectBoxEq(x.box, y.box);
    EXPECT_EQ(x.path.type, y.path.type);
    EXPECT_EQ(x.path.times, y.path.times);
    EXPECT_EQ(x.path.ping_pong, y.path.ping_pong);
    EXPECT_EQ(x.path.centre, y.path.centre);
    EXPECT_EQ(x.path.radius, y.path.radius);
    EXPECT_EQ(x.path.angular_velocity, y.path.angular_velocity);
    EXPECT_EQ(x.path.phase, y.path.phase);
    ASSERT_EQ(x.path.poses.size(), y.path.poses.size());
    for (std::size_t k = 0; k < x.path.poses.size(); ++k) {
      ExpectPoseEq(x.path.poses[k], y.path.poses[k]);
    }
    for (const double t : {-3.0, 0.0, 0.7, 5.5})
      ExpectPoseEq(x.WorldFromObject(t), y.WorldFromObject(t));
  }
}

std::filesystem::path TempDir(const std::string& name) {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("cairn_sim_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

World RichWorld() {
  World world = DefaultWorld(11);
  AddRandomMovingObjects(4, 5, &world);
  MovingObject still;
  still.box.size = {0.2, 0.3, 0.4};
  still.box.face_textures[2].pattern = TexturePattern::kChecker;
  still.box.face_textures[2].scale = 0.05;
  still.path.type = ObjectPath::Type::kStatic;
  still.path.pose = SE3d(Eigen::Quaterniond(0.3, 0.1, -0.5, 0.8).normalized(), {0.1, 0.2, 0.3});
  world.moving_objects.push_back(still);
  world.planes[0].texture.image = "/absolute/poster.png";
  world.background = 0.25;
  return world;
}

TEST(WorldYaml, RoundTripKeepsEveryField) {
  const World world = RichWorld();
  const std::string yaml = WorldToYaml(world);
  const World back = ParseWorldYaml(yaml);
  ExpectWorldEq(world, back);
  EXPECT_EQ(WorldToYaml(back), yaml);  // a fixed point
  // Through a file.
  const std::filesystem::path dir = TempDir("world_yaml_round_trip");
  SaveWorldYaml(world, (dir / "world.yaml").string());
  ExpectWorldEq(world, LoadWorldYaml((dir / "world.yaml").string()));
}

TEST(WorldYaml, HandWrittenFileWithDefaultsAndRelativeImages) {
  const std::filesystem::path dir = TempDir("world_yaml_hand");
  cv::imwrite((dir / "poster.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(200)));
  std::ofstream(dir / "world.yaml") << R"(# a small world
ambient: 0.6
lights:
  - {position: [0, 0, 3], intensity: 0.3}
planes:
  - pose: {translation: [1, 2, 0.5], rpy_deg: [90, 0, 30]}
    size: [2, 1]
    texture: {image: poster.png}
boxes:
  - size: [1, 2, 3]
    texture: {pattern: rectangles, seed: 7, scale: 0.25}
moving_objects:
  - size: [0.5, 0.5, 0.5]
    faces: [{pattern: uniform, value: 0.1}, {}, {}, {}, {}, {pattern: checker, scale: 0.1}]
    path:
      type: waypoints
      ping_pong: true
      waypoints:
        - {t: 0, translation: [0, 0, 1]}
        - {t: 2, translation: [2, 0, 1], rpy_deg: [0, 0, 90]}
)";
  const World world = LoadWorldYaml((dir / "world.yaml").string());
  EXPECT_EQ(world.ambient, 0.6);
  ASSERT_EQ(world.planes.size(), 1u);
  EXPECT_EQ(world.planes[0].texture.image, (dir / "poster.png").string());
  const Eigen::Matrix3d R = world.planes[0].world_from_object.rotation().Matrix();
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_LT((R - expected).norm(), 1e-12);
  ASSERT_EQ(world.boxes.size(), 1u);
  EXPECT_EQ(world.boxes[0].face_textures[3].pattern, TexturePattern::kRectangles);
  EXPECT_EQ(world.boxes[0].face_textures[3].seed, 7u + 3u);  // seed + face index
  ASSERT_EQ(world.moving_objects.size(), 1u);
  const MovingObject& object = world.moving_objects[0];
  EXPECT_EQ(object.box.face_textures[0].pattern, TexturePattern::kUniform);
  EXPECT_EQ(object.box.face_textures[1].pattern, TexturePattern::kMixed);  // default
  // Ping-pong: at t = 1 half way, at t = 3 half way back, at t = 4 at the start.
  EXPECT_NEAR((object.WorldFromObject(1.0).translation() - Eigen::Vector3d(1, 0, 1)).norm(), 0,
              1e-12);
  EXPECT_NEAR((object.WorldFromObject(3.0).translation() - Eigen::Vector3d(1, 0, 1)).norm(), 0,
              1e-12);
  EXPECT_NEAR((object.WorldFromObject(4.0).translation() - Eigen::Vector3d(0, 0, 1)).norm(), 0,
              1e-12);
  EXPECT_NEAR(object.WorldFromObject(1.0).rotation().quaternion().angularDistance(
                  Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()))),
              0.0, 1e-12);
}

void ExpectParseError(const std::string& yaml, const std::vector<std::string>& fragments) {
  SCOPED_TRACE(yaml);
  try {
    ParseWorldYaml(yaml, "bad.yaml");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    for (const std::string& f : fragments) EXPECT_THAT(e.what(), HasSubstr(f));
  }
}

TEST(WorldYaml, BadInputNamesFileLineAndKey) {
  ExpectParseError("boxes: [ {size: [1, 2, 3]\n", {"bad.yaml:", "YAML syntax error"});
  ExpectParseError("ambient: 0.5\nboxes:\n  - size: [1, 2]\n",
                   {"bad.yaml:3:", "boxes[0].size", "3 numbers"});
  ExpectParseError("boxes:\n  - size: [1, 1, 1]\n    colour: red\n",
                   {"bad.yaml:3:", "boxes[0].colour", "unknown key"});
  ExpectParseError("planes:\n  - size: [1, 1]\n    texture: {pattern: stripes}\n",
                   {"bad.yaml:3:", "planes[0].texture.pattern", "stripes", "mixed"});
  ExpectParseError("planes:\n  - size: [1, -1]\n", {"bad.yaml:2:", "planes[0].size", "positive"});
  ExpectParseError("ambient: bright\n", {"bad.yaml:1:", "ambient", "expected a number"});
  ExpectParseError("lights:\n  - {intensity: 1}\n",
                   {"bad.yaml:2:", "lights[0].position", "missing"});
  ExpectParseError(
      "moving_objects:\n  - size: [1, 1, 1]\n    path:\n      type: waypoints\n      waypoints:\n"
      "        - {t: 1}\n        - {t: 1}\n",
      {"bad.yaml:7:", "moving_objects[0].path.waypoints[1].t", "increase"});
  ExpectParseError("moving_objects:\n  - size: [1, 1, 1]\n", {"moving_objects[0].path", "missing"});
  ExpectParseError("planes:\n  - size: [1, 1]\n    texture: {scale: 0}\n",
                   {"bad.yaml:3:", "planes[0].texture.scale"});
  ExpectParseError("- 1\n- 2\n", {"bad.yaml:1:", "top level"});
  try {
    LoadWorldYaml("/nonexistent/cairn_world.yaml");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/cairn_world.yaml"));
  }
}

TEST(World, CheckNamesTheBadField) {
  World world = DefaultWorld();
  world.boxes[2].size.z() = 0.0;
  try {
    world.Check();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("boxes[2].size"));
  }
  world = DefaultWorld();
  world.lights[1].intensity = -1.0;
  EXPECT_THROW(world.Check(), std::invalid_argument);
  world = DefaultWorld();
  AddRandomMovingObjects(1, 0, &world);
  world.moving_objects[0].path.type = ObjectPath::Type::kWaypoints;
  world.moving_objects[0].path.times = {0.0, 1.0};
  world.moving_objects[0].path.poses = {SE3d()};
  EXPECT_THROW(world.Check(), std::invalid_argument);
}

TEST(World, PathsInterpolateAndCircle) {
  ObjectPath path;
  path.type = ObjectPath::Type::kWaypoints;
  path.times = {1.0, 2.0, 4.0};
  path.poses = {
      SE3d(Eigen::Quaterniond::Identity(), {0, 0, 0}),
      SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX())), {1, 0, 0}),
      SE3d(Eigen::Quaterniond::Identity(), {1, 2, 0})};
  EXPECT_NEAR((path.WorldFromPath(0.0).translation()).norm(), 0.0, 1e-15);  // held before
  EXPECT_NEAR((path.WorldFromPath(1.5).translation() - Eigen::Vector3d(0.5, 0, 0)).norm(), 0,
              1e-12);
  EXPECT_NEAR(path.WorldFromPath(1.5).rotation().quaternion().angularDistance(
                  Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()))),
              0.0, 1e-12);
  EXPECT_NEAR((path.WorldFromPath(3.0).translation() - Eigen::Vector3d(1, 1, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((path.WorldFromPath(9.0).translation() - Eigen::Vector3d(1, 2, 0)).norm(), 0, 1e-12);
  path.ping_pong = true;  // period 6
  EXPECT_NEAR((path.WorldFromPath(5.0).translation() - Eigen::Vector3d(1, 1, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((path.WorldFromPath(7.5).translation() - Eigen::Vector3d(0.5, 0, 0)).norm(), 0,
              1e-12);
  EXPECT_NEAR((path.WorldFromPath(-4.5).translation() - Eigen::Vector3d(0.5, 0, 0)).norm(), 0,
              1e-12);

  ObjectPath circle;
  circle.type = ObjectPath::Type::kCircle;
  circle.centre = {1, 2, 1.5};
  circle.radius = 0.8;
  circle.angular_velocity = 0.5;
  circle.phase = 0.3;
  for (const double t : {0.0, 1.0, 7.0}) {
    const SE3d pose = circle.WorldFromPath(t);
    const Eigen::Vector3d r = pose.translation() - circle.centre;
    EXPECT_NEAR(r.norm(), 0.8, 1e-12);
    EXPECT_NEAR(r.z(), 0.0, 1e-12);
    EXPECT_NEAR(std::atan2(r.y(), r.x()), std::remainder(0.3 + 0.5 * t, 2 * M_PI), 1e-12);
    // x along the motion, z up.
    const Eigen::Vector3d v =
        (circle.WorldFromPath(t + 1e-6).translation() - pose.translation()) / 1e-6;
    EXPECT_NEAR(pose.rotation().Matrix().col(0).dot(v.normalized()), 1.0, 1e-6);
    EXPECT_NEAR(pose.rotation().Matrix().col(2).z(), 1.0, 1e-12);
  }
}

TEST(World, DefaultWorldLeavesTheEurocFlightVolumeFree) {
  const World world = DefaultWorld();
  world.Check();
  ASSERT_GE(world.boxes.size(), 8u);
  // The room (first box) contains the EuRoC Vicon-room trajectories' bounding box with a margin.
  const Box& room = world.boxes[0];
  const Eigen::Vector3d lo = room.world_from_object.translation() - room.size / 2;
  const Eigen::Vector3d hi = room.world_from_object.translation() + room.size / 2;
  EXPECT_NEAR(room.size.x(), 8.0, 1e-12);
  EXPECT_NEAR(room.size.y(), 8.0, 1e-12);
  EXPECT_NEAR(room.size.z(), 4.0, 1e-12);
  EXPECT_LT(lo.x(), -3.8 - 0.5);
  EXPECT_GT(hi.x(), 2.3 + 0.5);
  EXPECT_LT(lo.y(), -2.5 - 0.5);
  EXPECT_GT(hi.y(), 3.5 + 0.5);
  EXPECT_NEAR(lo.z(), 0.0, 1e-12);
  // No furniture corner inside the flight volume [-3.8, 2.3] x [-2.5, 3.5] x [0.6, 2.9], which
  // (for these boxes, on the floor and yawed only) means its footprint or height keeps out.
  for (std::size_t i = 1; i < world.boxes.size(); ++i) {
    const Box& box = world.boxes[i];
    bool intrudes = false;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d c(k & 1 ? 0.5 : -0.5, k & 2 ? 0.5 : -0.5, k & 4 ? 0.5 : -0.5);
      const Eigen::Vector3d p = box.world_from_object * Eigen::Vector3d(c.cwiseProduct(box.size));
      intrudes |= p.x() > -3.8 && p.x() < 2.3 && p.y() > -2.5 && p.y() < 3.5 && p.z() > 0.6;
    }
    EXPECT_FALSE(intrudes) << "boxes[" << i << "]";
  }
  // Deterministic for a seed, different for another.
  EXPECT_EQ(WorldToYaml(DefaultWorld(4)), WorldToYaml(DefaultWorld(4)));
  EXPECT_NE(WorldToYaml(DefaultWorld(4)), WorldToYaml(DefaultWorld(5)));
}

TEST(World, DefaultWorldAroundHoldsAMachineHallTrajectory) {
  // The first 60 s of EuRoC MH_01_easy stay in this box, which leaves the default room (x > 3.5).
  const Eigen::AlignedBox3d volume(Eigen::Vector3d(-0.36, -2.05, 0.57),
                                   Eigen::Vector3d(5.0, 3.52, 1.17));
  const World world = DefaultWorldAround(volume, 3);
  world.Check();
  const Box& room = world.boxes[0];
  const Eigen::Vector3d lo = room.world_from_object.translation() - room.size / 2;
  const Eigen::Vector3d hi = room.world_from_object.translation() + room.size / 2;
  EXPECT_NEAR(lo.z(), 0.0, 1e-12);
  EXPECT_TRUE((lo.array() <= Eigen::Array3d(-4.5, -3.5, 0.0)).all());
  EXPECT_TRUE((hi.array() >= volume.max().array() + 1.0).all());
  EXPECT_TRUE((lo.head<2>().array() <= volume.min().head<2>().array() - 1.0).all());
  // Every furniture corner keeps 0.25 m from the volume.
  const Eigen::AlignedBox3d padded(volume.min() - Eigen::Vector3d::Constant(0.25),
                                   volume.max() + Eigen::Vector3d::Constant(0.25));
  ASSERT_GE(world.boxes.size(), 9u);
  for (std::size_t i = 1; i < world.boxes.size(); ++i) {
    const Box& box = world.boxes[i];
    Eigen::AlignedBox3d bounds;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d c(k & 1 ? 0.5 : -0.5, k & 2 ? 0.5 : -0.5, k & 4 ? 0.5 : -0.5);
      bounds.extend(box.world_from_object * Eigen::Vector3d(c.cwiseProduct(box.size)));
    }
    EXPECT_FALSE(bounds.intersects(padded)) << "boxes[" << i << "]";
  }
  // A volume the default room already holds gives the default layout in that room.
  const World inside = DefaultWorldAround(
      Eigen::AlignedBox3d(Eigen::Vector3d(-3.0, -2.0, 1.5), Eigen::Vector3d(2.0, 3.0, 2.5)), 3);
  EXPECT_EQ(WorldToYaml(inside), WorldToYaml(DefaultWorld(3)));
  EXPECT_THROW(DefaultWorldAround(Eigen::AlignedBox3d(), 3), std::invalid_argument);
  EXPECT_THROW(
      DefaultWorldAround(Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 1, 1))),
      std::invalid_argument);
}

TEST(Texture, ProceduralTexturesAreSeededAndCornerRich) {
  Texture texture;
  texture.scale = 0.5;
  const cv::Mat a = GenerateTexture(texture, 2.0, 1.0);
  ASSERT_EQ(a.type(), CV_8UC1);
  EXPECT_EQ(a.cols, 400);
  EXPECT_EQ(a.rows, 200);
  EXPECT_EQ(cv::norm(a, GenerateTexture(texture, 2.0, 1.0), cv::NORM_INF), 0.0);
  texture.seed = 1;
  EXPECT_GT(cv::norm(a, GenerateTexture(texture, 2.0, 1.0), cv::NORM_L1), 0.0);
  for (const TexturePattern pattern : {TexturePattern::kMixed, TexturePattern::kRectangles}) {
    texture.pattern = pattern;
    const cv::Mat image = GenerateTexture(texture, 2.0, 1.0);
    std::vector<cv::KeyPoint> keypoints;
    cv::FAST(image, keypoints, 20);
    EXPECT_GT(keypoints.size(), 250u) << TexturePatternToString(pattern);
    // Non-repetitive: the two halves differ.
    EXPECT_GT(
        cv::norm(image(cv::Rect(0, 0, 200, 200)), image(cv::Rect(200, 0, 200, 200)), cv::NORM_L1) /
            (200.0 * 200.0),
        20.0);
  }
  texture.pattern = TexturePattern::kChecker;
  texture.scale = 0.25;
  const cv::Mat checker = GenerateTexture(texture, 1.0, 1.0);
  EXPECT_EQ(checker.at<std::uint8_t>(10, 10), 0);
  EXPECT_EQ(checker.at<std::uint8_t>(10, 60), 255);
  EXPECT_EQ(checker.at<std::uint8_t>(60, 60), 0);
  for (const char* name : {"rectangles", "blobs", "noise", "mixed", "checker", "uniform"}) {
    EXPECT_EQ(TexturePatternToString(TexturePatternFromString(name)), name);
  }
  EXPECT_THROW(TexturePatternFromString("plaid"), std::invalid_argument);
}

TEST(Texture, MipMapLevelsAverageAndSampleBilinearly) {
  cv::Mat level0(8, 16, CV_8UC1);
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 16; ++c)
      level0.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(c < 8 ? 0 : 240);
  }
  const MipMap mip(level0);
  ASSERT_EQ(mip.num_levels(), 5);  // 16x8, 8x4, 4x2, 2x1, 1x1
  EXPECT_EQ(mip.level(1).cols, 8);
  EXPECT_EQ(mip.level(4).cols, 1);
  EXPECT_EQ(mip.level(4).at<std::uint8_t>(0, 0), 120);
  // Level 0 bilinear: texel centres at (c + 0.5) / 16; the step is half way between 7 and 8.
  EXPECT_NEAR(mip.Sample(7.5f / 16, 0.5f, 1.0f), 0.0f, 1e-6f);
  EXPECT_NEAR(mip.Sample(8.0f / 16, 0.5f, 1.0f), 120.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(mip.Sample(0.0f, 0.5f, 1.0f), 0.0f, 1e-6f);  // clamped at the border
  // A footprint of 16 texels reads the 1x1 level.
  EXPECT_NEAR(mip.Sample(0.1f, 0.5f, 16.0f), 120.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(mip.Sample(0.1f, 0.5f, 1000.0f), 120.0f / 255.0f, 1e-6f);
  // Between levels: a blend of the two.
  const float a = mip.SampleLevel(1, 0.45f, 0.5f);
  const float b = mip.SampleLevel(2, 0.45f, 0.5f);
  const float m = mip.Sample(0.45f, 0.5f, 2.8284271f);  // log2 = 1.5
  EXPECT_NEAR(m, 0.5f * (a + b), 0.01f);
}

}  // namespace
}  // namespace cairn::sim
