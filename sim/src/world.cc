#include "cairn/sim/world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "cairn/core/enum_names.h"
#include "random.h"

namespace cairn::sim {
namespace {

void CheckPose(const factors::SE3d& pose, const std::string& what) {
  if (!pose.translation().allFinite() || !pose.rotation().quaternion().coeffs().allFinite()) {
    throw std::invalid_argument(what + " must be finite");
  }
}

factors::SE3d Yawed(double yaw, const Eigen::Vector3d& t) {
  return factors::SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())), t);
}

Texture MakeTexture(TexturePattern pattern, std::uint64_t seed, double scale,
                    double contrast = 1.0) {
  Texture t;
  t.pattern = pattern;
  t.seed = seed;
  t.scale = scale;
  t.contrast = contrast;
  return t;
}

}  // namespace

void Box::SetAllFaces(const Texture& texture) {
  for (int f = 0; f < 6; ++f) {
    face_textures[f] = texture;
    face_textures[f].seed = texture.seed + static_cast<std::uint64_t>(f);
  }
}

namespace {
constexpr core::EnumNames<ObjectPath::Type, 3> kPathTypeNames(
    "path type", {{{ObjectPath::Type::kStatic, "static"},
                   {ObjectPath::Type::kWaypoints, "waypoints"},
                   {ObjectPath::Type::kCircle, "circle"}}});
}  // namespace

std::string ObjectPathTypeToString(ObjectPath::Type type) { return kPathTypeNames.ToString(type); }

ObjectPath::Type ObjectPathTypeFromString(const std::string& name) {
  return kPathTypeNames.FromString(name);
}

factors::SE3d ObjectPath::WorldFromPath(double t) const {
  switch (type) {
    case Type::kStatic:
      return pose;
    case Type::kWaypoints: {
      if (times.size() == 1) return poses.front();
      const double t0 = times.front();
      const double t1 = times.back();
      double tt = t;
      if (ping_pong) {
        const double d = t1 - t0;
        double u = std::fmod(t - t0, 2.0 * d);
        if (u < 0.0) u += 2.0 * d;
        tt = t0 + (u <= d ? u : 2.0 * d - u);
      }
      if (tt <= t0) return poses.front();
      if (tt >= t1) return poses.back();
      const std::size_t i = static_cast<std::size_t>(
          std::upper_bound(times.begin(), times.end(), tt) - times.begin());
      const double a = (tt - times[i - 1]) / (times[i] - times[i - 1]);
      const factors::SE3d& p0 = poses[i - 1];
      const factors::SE3d& p1 = poses[i];
      const Eigen::Quaterniond q = p0.rotation().quaternion().slerp(a, p1.rotation().quaternion());
      return factors::SE3d(q, (1.0 - a) * p0.translation() + a * p1.translation());
    }
    case Type::kCircle: {
      const double angle = phase + angular_velocity * t;
      const Eigen::Vector3d p =
          centre + radius * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
      const double heading = angle + (angular_velocity >= 0.0 ? 0.5 * M_PI : -0.5 * M_PI);
      return Yawed(heading, p);
    }
  }
  return pose;
}

void ObjectPath::Check(const std::string& what) const {
  switch (type) {
    case Type::kStatic:
      CheckPose(pose, what + ".pose");
      break;
    case Type::kWaypoints:
      if (times.empty()) throw std::invalid_argument(what + ".waypoints must not be empty");
      if (times.size() != poses.size()) {
        throw std::invalid_argument(what + ".waypoints: times and poses differ in number");
      }
      for (std::size_t i = 0; i < times.size(); ++i) {
        if (!std::isfinite(times[i])) {
          throw std::invalid_argument(what + ".waypoints[" + std::to_string(i) +
                                      "].t must be finite");
        }
        if (i > 0 && !(times[i] > times[i - 1])) {
          throw std::invalid_argument(what + ".waypoints[" + std::to_string(i) +
                                      "].t must be greater than the previous time");
        }
        CheckPose(poses[i], what + ".waypoints[" + std::to_string(i) + "]");
      }
      break;
    case Type::kCircle:
      if (!centre.allFinite()) throw std::invalid_argument(what + ".centre must be finite");
      if (!(radius >= 0.0) || !std::isfinite(radius)) {
        throw std::invalid_argument(what + ".radius must be >= 0 and finite");
      }
      if (!std::isfinite(angular_velocity)) {
        throw std::invalid_argument(what + ".angular_velocity must be finite");
      }
      if (!std::isfinite(phase)) throw std::invalid_argument(what + ".phase must be finite");
      break;
  }
}

namespace {
void CheckBox(const Box& box, const std::string& what) {
  CheckPose(box.world_from_object, what + ".pose");
  if (!(box.size.minCoeff() > 0.0) || !box.size.allFinite()) {
    throw std::invalid_argument(what + ".size must be positive and finite");
  }
  for (int f = 0; f < 6; ++f) {
    box.face_textures[f].Check(what + ".faces[" + std::to_string(f) + "]");
  }
}
}  // namespace

void World::Check() const {
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const std::string what = "planes[" + std::to_string(i) + "]";
    CheckPose(planes[i].world_from_object, what + ".pose");
    if (!(planes[i].size.minCoeff() > 0.0) || !planes[i].size.allFinite()) {
      throw std::invalid_argument(what + ".size must be positive and finite");
    }
    planes[i].texture.Check(what + ".texture");
  }
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    CheckBox(boxes[i], "boxes[" + std::to_string(i) + "]");
  }
  for (std::size_t i = 0; i < moving_objects.size(); ++i) {
    const std::string what = "moving_objects[" + std::to_string(i) + "]";
    CheckBox(moving_objects[i].box, what);
    moving_objects[i].path.Check(what + ".path");
  }
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const std::string what = "lights[" + std::to_string(i) + "]";
    if (!lights[i].position.allFinite())
      throw std::invalid_argument(what + ".position must be finite");
    if (!(lights[i].intensity >= 0.0) || !std::isfinite(lights[i].intensity)) {
      throw std::invalid_argument(what + ".intensity must be >= 0 and finite");
    }
  }
  if (!(ambient >= 0.0) || !std::isfinite(ambient)) {
    throw std::invalid_argument("ambient must be >= 0 and finite");
  }
  if (!(background >= 0.0 && background <= 1.0)) {
    throw std::invalid_argument("background must be in [0, 1]");
  }
}

namespace {

// The default room, x in [-4.5, 3.5], y in [-3.5, 4.5], z in [0, 4]; the EuRoC Vicon-room
// trajectories stay in x [-3.8, 2.3], y [-2.5, 3.5], z [0.6, 2.9].
const Eigen::Vector3d kDefaultRoomMin(-4.5, -3.5, 0.0);
const Eigen::Vector3d kDefaultRoomMax(3.5, 4.5, 4.0);

// The default world laid out in the room [room_min, room_max] (floor at room_min.z() = 0): every
// position of the default layout is mapped affinely from the default room into this one, sizes
// stay. Low crates inside the flight volume are at most `max_crate_height` tall (none if < 0.1 m).
World MakeDefaultWorld(std::uint64_t seed, const Eigen::Vector3d& room_min,
                       const Eigen::Vector3d& room_max, double max_crate_height) {
  World world;
  std::uint64_t next_seed = Mix64(seed);
  auto seed_for = [&next_seed]() {
    next_seed = Mix64(next_seed);
    return next_seed;
  };
  const Eigen::Vector3d stretch =
      (room_max - room_min).cwiseQuotient(kDefaultRoomMax - kDefaultRoomMin);
  auto place = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return room_min + (p - kDefaultRoomMin).cwiseProduct(stretch);
  };
  Box room;
  room.world_from_object =
      factors::SE3d(Eigen::Quaterniond::Identity(), 0.5 * (room_min + room_max));
  room.size = room_max - room_min;
  for (int f = 0; f < 4; ++f) {
    room.face_textures[f] = MakeTexture(TexturePattern::kMixed, seed_for(), 0.6);
  }
  room.face_textures[Box::kFaceMinusZ] = MakeTexture(TexturePattern::kMixed, seed_for(), 0.4);
  room.face_textures[Box::kFacePlusZ] =
      MakeTexture(TexturePattern::kRectangles, seed_for(), 0.8, 0.7);
  world.boxes.push_back(room);

  // Furniture: tall pieces along the walls outside the flight volume, low ones inside it.
  struct Piece {
    Eigen::Vector3d size;
    Eigen::Vector3d centre_xy_yaw;  // x, y, yaw (degrees); the box stands on the floor
    TexturePattern pattern;
    double scale;
    bool low;  // a low crate inside the flight volume
  };
  const Piece pieces[] = {
      {{0.5, 1.2, 2.0}, {3.2, -1.5, 0.0}, TexturePattern::kRectangles, 0.3, false},    // cabinet
      {{0.4, 1.8, 1.6}, {3.25, 1.5, 0.0}, TexturePattern::kMixed, 0.25, false},        // shelf
      {{1.5, 0.5, 1.8}, {-1.0, -3.2, 0.0}, TexturePattern::kRectangles, 0.35, false},  // cabinet
      {{1.2, 0.8, 0.75}, {1.5, -3.0, 0.0}, TexturePattern::kMixed, 0.3, false},        // table
      {{2.0, 0.5, 1.4}, {-2.0, 4.2, 0.0}, TexturePattern::kMixed, 0.4, false},         // sideboard
      {{0.8, 0.6, 1.0}, {1.5, 4.1, 0.0}, TexturePattern::kBlobs, 0.3, false},          // crate
      {{0.35, 1.5, 2.2}, {-4.3, 1.0, 0.0}, TexturePattern::kRectangles, 0.3, false},   // bookshelf
      {{0.6, 0.6, 4.0}, {3.1, 4.1, 0.0}, TexturePattern::kMixed, 0.3, false},          // pillar
      {{0.6, 0.6, 0.4}, {-1.0, 0.5, 20.0}, TexturePattern::kRectangles, 0.2, true},    // low crates
      {{0.9, 0.5, 0.45}, {0.8, 1.8, -35.0}, TexturePattern::kMixed, 0.25, true},
      {{0.5, 0.5, 0.3}, {-2.5, -1.5, 10.0}, TexturePattern::kRectangles, 0.2, true},
  };
  for (const Piece& piece : pieces) {
    Box box;
    box.size = piece.size;
    if (piece.low) box.size.z() = std::min(box.size.z(), max_crate_height);
    const Texture texture = MakeTexture(piece.pattern, seed_for(), piece.scale);
    if (box.size.z() < 0.1) continue;
    const Eigen::Vector3d centre = place({piece.centre_xy_yaw.x(), piece.centre_xy_yaw.y(), 0.0});
    box.world_from_object = Yawed(piece.centre_xy_yaw.z() * M_PI / 180.0,
                                  {centre.x(), centre.y(), room_min.z() + box.size.z() / 2});
    box.SetAllFaces(texture);
    world.boxes.push_back(box);
  }

  // Posters 1 cm in front of the walls (object x to the right and y up seen from the room).
  auto wall_frame = [](const Eigen::Vector3d& x_axis, const Eigen::Vector3d& normal,
                       const Eigen::Vector3d& centre) {
    Eigen::Matrix3d R;
    R.col(0) = x_axis;
    R.col(2) = normal;
    R.col(1) = normal.cross(x_axis);
    return factors::SE3d(Eigen::Quaterniond(R), centre);
  };
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  Plane poster;
  poster.size = {1.2, 0.9};
  Eigen::Vector3d centre = place({3.5, 0.0, 2.0}) - Eigen::Vector3d(0.01, 0, 0);
  poster.world_from_object = wall_frame(up.cross(Eigen::Vector3d(-1, 0, 0)), {-1, 0, 0}, centre);
  poster.texture = MakeTexture(TexturePattern::kRectangles, seed_for(), 0.3);
  world.planes.push_back(poster);
  poster.size = {1.5, 1.0};
  centre = place({-4.5, -1.5, 1.8}) + Eigen::Vector3d(0.01, 0, 0);
  poster.world_from_object = wall_frame(up.cross(Eigen::Vector3d(1, 0, 0)), {1, 0, 0}, centre);
  poster.texture = MakeTexture(TexturePattern::kBlobs, seed_for(), 0.3);
  world.planes.push_back(poster);
  poster.size = {2.0, 1.2};
  centre = place({0.5, 4.5, 2.3}) - Eigen::Vector3d(0, 0.01, 0);
  poster.world_from_object = wall_frame(up.cross(Eigen::Vector3d(0, -1, 0)), {0, -1, 0}, centre);
  poster.texture = MakeTexture(TexturePattern::kMixed, seed_for(), 0.25);
  world.planes.push_back(poster);

  world.lights = {Light{place({-2.5, -1.5, 3.8}), 0.25}, Light{place({1.5, 2.5, 3.8}), 0.25},
                  Light{place({-0.5, 0.5, 3.0}), 0.2}};
  world.ambient = 0.45;
  world.background = 0.0;
  return world;
}

}  // namespace

World DefaultWorld(std::uint64_t seed) {
  return MakeDefaultWorld(seed, kDefaultRoomMin, kDefaultRoomMax, 1.0);
}

World DefaultWorldAround(const Eigen::AlignedBox3d& flight_volume, std::uint64_t seed,
                         double margin) {
  if (flight_volume.isEmpty() || !flight_volume.min().allFinite() ||
      !flight_volume.max().allFinite()) {
    throw std::invalid_argument("DefaultWorldAround: the flight volume must be a finite box");
  }
  if (!(margin > 0.0) || !std::isfinite(margin)) {
    throw std::invalid_argument("DefaultWorldAround: margin must be > 0 and finite");
  }
  if (!(flight_volume.min().z() > 0.0)) {
    throw std::invalid_argument(
        "DefaultWorldAround: the flight volume must be above the floor "
        "(z > 0)");
  }
  const Eigen::Vector3d padding = Eigen::Vector3d::Constant(margin);
  Eigen::Vector3d room_min = kDefaultRoomMin.cwiseMin(flight_volume.min() - padding);
  Eigen::Vector3d room_max = kDefaultRoomMax.cwiseMax(flight_volume.max() + padding);
  room_min.z() = 0.0;
  // Low crates keep 0.35 m below the lowest point of the flight volume.
  return MakeDefaultWorld(seed, room_min, room_max, flight_volume.min().z() - 0.35);
}

void AddRandomMovingObjects(int count, std::uint64_t seed, World* world) {
  if (count < 0) throw std::invalid_argument("moving object count must be >= 0");
  Rng rng(Mix64(seed ^ 0x4D4F56494E47ull));
  for (int i = 0; i < count; ++i) {
    MovingObject object;
    const double side = rng.Uniform(0.3, 0.8);
    object.box.size = {side, rng.Uniform(0.3, 0.8), rng.Uniform(0.3, 0.8)};
    Texture texture = MakeTexture(i % 2 == 0 ? TexturePattern::kRectangles : TexturePattern::kMixed,
                                  rng.Next(), 0.15);
    object.box.SetAllFaces(texture);
    const double z = rng.Uniform(0.2 + object.box.size.z() / 2, 2.5);
    if (i % 2 == 0) {
      object.path.type = ObjectPath::Type::kCircle;
      object.path.centre = {rng.Uniform(-2.0, 1.0), rng.Uniform(-1.0, 2.0), z};
      object.path.radius = rng.Uniform(0.5, 1.5);
      object.path.angular_velocity = rng.Uniform(0.3, 0.8) * (rng.Uniform() < 0.5 ? -1.0 : 1.0);
      object.path.phase = rng.Uniform(0.0, 2.0 * M_PI);
    } else {
      object.path.type = ObjectPath::Type::kWaypoints;
      object.path.ping_pong = true;
      const Eigen::Vector3d a(rng.Uniform(-3.0, 2.0), rng.Uniform(-2.0, 3.0), z);
      const Eigen::Vector3d b(rng.Uniform(-3.0, 2.0), rng.Uniform(-2.0, 3.0), z);
      const double duration = std::max(2.0, (b - a).norm() / rng.Uniform(0.3, 0.8));
      object.path.times = {0.0, duration};
      object.path.poses = {Yawed(rng.Uniform(-M_PI, M_PI), a), Yawed(rng.Uniform(-M_PI, M_PI), b)};
    }
    world->moving_objects.push_back(object);
  }
}

}  // namespace cairn::sim
