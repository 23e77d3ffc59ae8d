#include "cairn/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/factors/camera.h"
#include "cairn/sim/world.h"

namespace cairn::sim {
namespace {

using factors::Camera;
using factors::CameraModelType;
using factors::SE3d;

// A strongly distorted radial-tangential camera (EuRoC-like coefficients, small image).
Camera RadtanCamera() {
  return Camera::Create(
      CameraModelType::kRadialTangential, 200, 160,
      {160.0, 158.0, 99.3, 80.6, -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}
Camera PinholeCamera() {
  return Camera::Create(CameraModelType::kPinhole, 160, 120, {140.0, 140.0, 79.5, 59.5});
}
Camera EquidistantCamera() {
  return Camera::Create(CameraModelType::kEquidistant, 160, 160,
                        {95.0, 95.0, 79.7, 80.2, -0.012, 0.004, -0.002, 0.0003});
}

SE3d Pose(const Eigen::Vector3d& axis_angle, const Eigen::Vector3d& t) {
  const double angle = axis_angle.norm();
  const Eigen::Quaterniond q =
      angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis_angle / angle))
                : Eigen::Quaterniond::Identity();
  return SE3d(q, t);
}

Texture Uniform(double value) {
  Texture t;
  t.pattern = TexturePattern::kUniform;
  t.value = value;
  return t;
}

// Flat lighting: the image is exactly the texture.
World FlatWorld() {
  World world;
  world.ambient = 1.0;
  world.background = 0.0;
  return world;
}

// The default world with coarse textures (fast to build).
World CoarseDefaultWorld(std::uint64_t seed = 0) {
  World world = DefaultWorld(seed);
  for (Plane& plane : world.planes) plane.texture.resolution = 40.0;
  for (Box& box : world.boxes) {
    for (Texture& t : box.face_textures) t.resolution = 40.0;
  }
  return world;
}

RenderOptions NoiseFree() {
  RenderOptions options;
  options.noise_sigma = 0.0;
  options.shot_noise = 0.0;
  options.num_threads = 2;
  return options;
}

std::string WriteCheckerImage() {
  // 64 x 64, 4 x 4 squares of 16 texels, black at (0, 0): X-corners at texels 16, 32, 48. Over
  // 0.6 m a texel (9.4 mm) is larger than a pixel's footprint in these tests, so the texture is
  // magnified (level 0, bilinear): the corner position is not blurred by minification.
  cv::Mat image(64, 64, CV_8UC1);
  for (int r = 0; r < 64; ++r) {
    for (int c = 0; c < 64; ++c) image.at<std::uint8_t>(r, c) = ((r / 16 + c / 16) % 2) ? 255 : 0;
  }
  std::string path =
      (std::filesystem::temp_directory_path() / "cairn_sim_renderer_test_checker.png").string();
  cv::imwrite(path, image);
  return path;
}

// The rendered X-corners of a known checkerboard (a 0.6 m plane, squares of 0.15 m) land where the
// camera model projects them (cv::cornerSubPix, unbiased on saddle points).
void ExpectCornersAtProjection(const Camera& camera, const SE3d& world_from_plane,
                               const SE3d& world_from_cam, int spp) {
  SCOPED_TRACE("model " + factors::CameraModelTypeToString(camera.model_type()) + ", spp " +
               std::to_string(spp));
  World world = FlatWorld();
  Plane plane;
  plane.world_from_object = world_from_plane;
  plane.size = {0.6, 0.6};
  plane.texture.image = WriteCheckerImage();
  world.planes.push_back(plane);
  RenderOptions options = NoiseFree();
  options.samples_per_pixel = spp;
  const Renderer renderer(world, options);
  const RenderedFrame frame = renderer.Render(camera, world_from_cam, 0.0);
  double max_error = 0.0;
  for (int i = -1; i <= 1; ++i) {
    for (int j = -1; j <= 1; ++j) {
      const Eigen::Vector3d corner(0.15 * i, 0.15 * j, 0.0);
      const Eigen::Vector3d in_cam = world_from_cam.Inverse() * (world_from_plane * corner);
      Eigen::Vector2d uv;
      ASSERT_TRUE(camera.Project(in_cam, &uv));
      ASSERT_TRUE(camera.IsInImage(uv, 10.0)) << uv.transpose();
      // Start more than half a pixel away.
      std::vector<cv::Point2f> found = {cv::Point2f(static_cast<float>(std::round(uv.x()) + 0.6),
                                                    static_cast<float>(std::round(uv.y()) - 0.6))};
      cv::cornerSubPix(
          frame.image, found, cv::Size(5, 5), cv::Size(-1, -1),
          cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-5));
      const double error = std::hypot(found[0].x - uv.x(), found[0].y - uv.y());
      max_error = std::max(max_error, error);
      EXPECT_LE(error, 0.1) << "corner " << corner.transpose() << " projects to " << uv.transpose()
                            << ", rendered at " << found[0];
    }
  }
  ::testing::Test::RecordProperty(
      "max_corner_error_px_" + factors::CameraModelTypeToString(camera.model_type()),
      std::to_string(max_error));
}

TEST(Renderer, CornerOfKnownPlaneLandsAtProjectionRadtan) {
  // Tilted plane off the optical axis, where the distortion is large (about 10 px).
  const SE3d world_from_plane = Pose({0.2, -0.35, 0.1}, {0.18, 0.12, 1.0});
  ExpectCornersAtProjection(RadtanCamera(), world_from_plane, SE3d(), 4);
  ExpectCornersAtProjection(RadtanCamera(), world_from_plane, SE3d(), 1);
  // A camera pose other than the identity.
  const SE3d world_from_cam = Pose({0.05, 0.1, -0.2}, {0.3, -0.2, 0.5});
  ExpectCornersAtProjection(RadtanCamera(), world_from_cam * world_from_plane, world_from_cam, 4);
}

TEST(Renderer, CornerOfKnownPlaneLandsAtProjectionPinholeAndEquidistant) {
  ExpectCornersAtProjection(PinholeCamera(), Pose({0.1, 0.3, 0.0}, {-0.1, 0.05, 1.1}), SE3d(), 4);
  ExpectCornersAtProjection(EquidistantCamera(), Pose({-0.2, 0.15, 0.0}, {0.2, -0.15, 0.6}), SE3d(),
                            4);
}

TEST(Renderer, DepthEqualsAnalyticPlaneDepth) {
  const Camera camera = RadtanCamera();
  World world = FlatWorld();
  Plane plane;
  plane.world_from_object = Pose({0.3, -0.2, 0.0}, {0.1, 0.0, 2.0});
  plane.size = {20.0, 20.0};
  plane.texture = Uniform(0.5);
  world.planes.push_back(plane);
  RenderOptions options = NoiseFree();
  options.depth = true;
  const SE3d world_from_cam = Pose({0.0, 0.1, 0.05}, {0.05, -0.1, 0.2});
  const RenderedFrame frame = Renderer(world, options).Render(camera, world_from_cam, 0.0);
  ASSERT_EQ(frame.depth.type(), CV_32FC1);
  const SE3d cam_from_plane = world_from_cam.Inverse() * plane.world_from_object;
  const Eigen::Vector3d n = cam_from_plane.rotation().Matrix().col(2);
  const double offset = n.dot(cam_from_plane.translation());
  int checked = 0;
  for (int r = 0; r < camera.height(); ++r) {
    for (int c = 0; c < camera.width(); ++c) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(camera.Unproject(Eigen::Vector2d(c, r), &ray));
      const double t = offset / n.dot(ray);
      ASSERT_GT(t, 0.0);
      const double depth = t * ray.z();
      EXPECT_NEAR(frame.depth.at<float>(r, c), depth, 2e-6 * depth + 1e-6)
          << "pixel " << c << ", " << r;
      ++checked;
    }
  }
  EXPECT_EQ(checked, camera.width() * camera.height());
  // Nothing hit: depth 0, background grey.
  const RenderedFrame empty = Renderer(FlatWorld(), options).Render(camera, SE3d(), 0.0);
  EXPECT_EQ(cv::countNonZero(empty.depth), 0);
  EXPECT_EQ(cv::countNonZero(empty.image), 0);
}

TEST(Renderer, DynamicMaskCoversExactlyTheProjectedBox) {
  const Camera camera = PinholeCamera();
  World world = FlatWorld();
  Plane wall;
  wall.world_from_object = SE3d(Eigen::Quaterniond::Identity(), {0.0, 0.0, 5.0});
  wall.size = {20.0, 20.0};
  wall.texture = Uniform(0.8);
  world.planes.push_back(wall);
  MovingObject object;
  object.box.size = {0.4, 0.3, 0.5};
  object.box.SetAllFaces(Uniform(0.2));
  object.path.type = ObjectPath::Type::kWaypoints;
  object.path.times = {0.0, 2.0};
  object.path.poses = {Pose({0.3, 0.5, 0.1}, {-0.4, 0.1, 2.0}),
                       Pose({-0.2, 0.9, 0.4}, {0.5, -0.1, 2.5})};
  world.moving_objects.push_back(object);
  const Renderer renderer(world, NoiseFree());
  const SE3d world_from_cam;
  for (const double time : {0.3, 1.1, 1.7}) {
    SCOPED_TRACE("time " + std::to_string(time));
    const RenderedFrame frame = renderer.Render(camera, world_from_cam, time);
    const SE3d cam_from_box =
        world_from_cam.Inverse() * world.moving_objects[0].WorldFromObject(time);
    std::vector<cv::Point2f> projected;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner(k & 1 ? 0.2 : -0.2, k & 2 ? 0.15 : -0.15, k & 4 ? 0.25 : -0.25);
      Eigen::Vector2d uv;
      ASSERT_TRUE(camera.Project(cam_from_box * corner, &uv));
      projected.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
    }
    std::vector<cv::Point2f> hull;
    cv::convexHull(projected, hull);
    int inside = 0;
    for (int r = 0; r < camera.height(); ++r) {
      for (int c = 0; c < camera.width(); ++c) {
        const double d = cv::pointPolygonTest(hull, cv::Point2f(c, r), true);
        const int mask = frame.dynamic_mask.at<std::uint8_t>(r, c);
        if (d > 1e-3) {
          EXPECT_EQ(mask, 255) << "pixel " << c << ", " << r << " inside by " << d;
          ++inside;
        } else if (d < -1e-3) {
          EXPECT_EQ(mask, 0) << "pixel " << c << ", " << r << " outside by " << -d;
        }
      }
    }
    EXPECT_GT(inside, 200);
  }
}

TEST(Renderer, SameSeedGivesIdenticalBytes) {
  World world = CoarseDefaultWorld(3);
  AddRandomMovingObjects(3, 7, &world);
  RenderOptions options;
  options.motion_blur = true;
  options.motion_blur_subframes = 3;
  options.depth = true;
  options.noise_sigma = 2.0;
  options.seed = 42;
  const Camera camera = RadtanCamera();
  auto trajectory = [](double t) { return Pose({0.0, 0.2 * t, 0.0}, {0.3 * t, 0.5, 1.5}); };
  options.num_threads = 1;
  const RenderedFrame a = Renderer(world, options).Render(camera, trajectory, 0.5);
  options.num_threads = 2;
  const Renderer renderer(world, options);
  const RenderedFrame b = renderer.Render(camera, trajectory, 0.5);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.dynamic_mask, b.dynamic_mask, cv::NORM_INF), 0.0);
  // Another seed changes the noise; another time changes it too.
  options.seed = 43;
  const RenderedFrame c = Renderer(world, options).Render(camera, trajectory, 0.5);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_L1), 0.0);
  const RenderedFrame d = renderer.Render(
      camera, [&](double) { return trajectory(0.5); }, 0.5);
  EXPECT_GT(cv::norm(b.image, d.image, cv::NORM_L1), 0.0);  // no blur from the camera motion
}

TEST(Renderer, NoiseLowLightAndGain) {
  World world = FlatWorld();
  Plane plane;
  plane.world_from_object = SE3d(Eigen::Quaterniond::Identity(), {0.0, 0.0, 1.0});
  plane.size = {10.0, 10.0};
  plane.texture = Uniform(0.5);
  world.planes.push_back(plane);
  const Camera camera = PinholeCamera();
  RenderOptions options = NoiseFree();
  options.noise_sigma = 4.0;
  options.seed = 5;
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(Renderer(world, options).Render(camera, SE3d(), 0.0).image, mean, stddev);
  EXPECT_NEAR(mean[0], 128.0, 0.3);  // the texel holds round(0.5 * 255)
  EXPECT_NEAR(stddev[0], std::sqrt(4.0 * 4.0 + 1.0 / 12.0), 0.25);  // + quantisation
  options.noise_sigma = 0.0;
  options.low_light = 0.25;
  options.gain = 2.0;
  cv::meanStdDev(Renderer(world, options).Render(camera, SE3d(), 0.0).image, mean, stddev);
  EXPECT_NEAR(mean[0], 128.0 * 0.25 * 2.0, 0.51);
  options.shot_noise = 1.0;
  cv::meanStdDev(Renderer(world, options).Render(camera, SE3d(), 0.0).image, mean, stddev);
  EXPECT_NEAR(stddev[0], 2.0 * std::sqrt(128.0 * 0.25), 0.4);
}

TEST(Renderer, AntiAliasingSmoothsSilhouettesOnly) {
  World world = FlatWorld();
  Plane wall;
  wall.world_from_object = SE3d(Eigen::Quaterniond::Identity(), {0.0, 0.0, 3.0});
  wall.size = {20.0, 20.0};
  wall.texture = Uniform(1.0);
  world.planes.push_back(wall);
  Box box;
  box.world_from_object = Pose({0.2, 0.3, 0.4}, {0.0, 0.0, 1.5});
  box.size = {0.5, 0.5, 0.5};
  box.SetAllFaces(Uniform(0.0));
  world.boxes.push_back(box);
  const Camera camera = PinholeCamera();
  auto count_intermediate = [&](int spp, bool adaptive) {
    RenderOptions options = NoiseFree();
    options.samples_per_pixel = spp;
    options.adaptive = adaptive;
    const cv::Mat image = Renderer(world, options).Render(camera, SE3d(), 0.0).image;
    cv::Mat mid;
    cv::inRange(image, cv::Scalar(1), cv::Scalar(254), mid);
    return std::make_pair(cv::countNonZero(mid), image);
  };
  const auto [none, sharp] = count_intermediate(1, false);
  const auto [adaptive, smooth] = count_intermediate(4, true);
  const auto [full, smooth_full] = count_intermediate(4, false);
  const auto [sixteen, smooth16] = count_intermediate(16, true);
  EXPECT_EQ(none, 0);
  EXPECT_GT(adaptive, 40);                                      // the box outline
  EXPECT_EQ(cv::norm(smooth, smooth_full, cv::NORM_INF), 0.0);  // uniform textures
  EXPECT_GT(sixteen, adaptive / 2);
  EXPECT_EQ(cv::mean(sharp)[0] > 0, true);
}

TEST(Renderer, MotionBlurAveragesSubframes) {
  World world = CoarseDefaultWorld();
  const Camera camera = PinholeCamera();
  RenderOptions options = NoiseFree();
  const SE3d pose = Pose({0.0, 1.2, 0.0}, {0.0, 0.5, 1.5});
  const RenderedFrame sharp = Renderer(world, options).Render(camera, pose, 1.0);
  options.motion_blur = true;
  options.motion_blur_subframes = 4;
  const Renderer blur(world, options);
  // A static camera: the same image up to rounding.
  EXPECT_LE(cv::norm(sharp.image, blur.Render(camera, pose, 1.0).image, cv::NORM_INF), 1.0);
  // A rotating camera: blurred (less high-frequency energy).
  auto spin = [&](double t) {
    return pose * Pose({0.0, 2.0 * (t - 1.0), 0.0}, Eigen::Vector3d::Zero());
  };
  const RenderedFrame blurred = blur.Render(camera, spin, 1.0);
  cv::Mat lap_sharp;
  cv::Mat lap_blur;
  cv::Laplacian(sharp.image, lap_sharp, CV_32F);
  cv::Laplacian(blurred.image, lap_blur, CV_32F);
  EXPECT_LT(cv::norm(lap_blur), 0.7 * cv::norm(lap_sharp));
}

TEST(Renderer, DefaultWorldIsCornerRichEverywhere) {
  const Camera camera =
      Camera::Create(CameraModelType::kPinhole, 376, 240, {229.0, 229.0, 187.5, 119.5});
  const Renderer renderer(DefaultWorld(), RenderOptions());
  // Body x up, optical axis horizontal, from the middle of the room in four directions.
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE("direction " + std::to_string(k));
    const double yaw = k * M_PI / 2 + 0.3;
    Eigen::Matrix3d R;
    R.col(2) = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0.0);
    R.col(1) = -Eigen::Vector3d::UnitZ();
    R.col(0) = R.col(1).cross(R.col(2));
    const SE3d world_from_cam(Eigen::Quaterniond(R), {-0.5, 0.5, 1.5});
    const RenderedFrame frame = renderer.Render(camera, world_from_cam, 0.0);
    std::vector<cv::KeyPoint> keypoints;
    cv::FAST(frame.image, keypoints, 20);
    EXPECT_GT(keypoints.size(), 1000u);
    // Spread: every cell of a 4 x 4 grid has corners.
    int cells[16] = {0};
    for (const cv::KeyPoint& kp : keypoints) {
      ++cells[std::min(3, static_cast<int>(kp.pt.y * 4 / 240)) * 4 +
              std::min(3, static_cast<int>(kp.pt.x * 4 / 376))];
    }
    for (int c = 0; c < 16; ++c) EXPECT_GT(cells[c], 10) << "cell " << c;
    // The room encloses the camera: no background.
    EXPECT_EQ(cv::countNonZero(frame.image == 0) < 50, true);
  }
}

TEST(Renderer, BadOptionsAndTexturesThrow) {
  RenderOptions options;
  options.samples_per_pixel = 3;
  EXPECT_THROW(Renderer(World(), options), std::invalid_argument);
  options = RenderOptions();
  options.low_light = 0.0;
  EXPECT_THROW(Renderer(World(), options), std::invalid_argument);
  World world;
  Plane plane;
  plane.texture.image = "/nonexistent/cairn_texture.png";
  world.planes.push_back(plane);
  try {
    Renderer renderer(world, RenderOptions());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cairn_texture.png"), std::string::npos);
  }
}

}  // namespace
}  // namespace cairn::sim
