// The simulated world: textured planes and boxes, moving boxes on scripted paths, lights.
//
// Frames and units: metres, seconds; world_from_object maps object-frame points to the world frame
// (z up in the default world). Primitives:
//   Plane  the rectangle |x| <= size.x / 2, |y| <= size.y / 2, z = 0 of its object frame, seen from
//          both sides; texture fraction s = (x + size.x / 2) / size.x, t = (size.y / 2 - y) /
//          size.y (an image appears upright and unmirrored seen from +z with y up).
//   Box    |x| <= size.x / 2, |y| <= size.y / 2, |z| <= size.z / 2 of its object frame (object
//   origin
//          at the box centre). Seen from outside its outer faces are drawn; a camera inside a box
//          sees the inside of its faces (the default room is a box). Face order (Box::kFace*):
//          -x, +x, -y, +y, -z, +z. Face texture axes: on the x faces s runs along +y and t along
//          -z, on the y faces s along +x and t along -z, on the z faces s along +x and t along -y
//          (so images on walls are upright).
// Shading (renderer.h): grey = texture * (ambient + sum over lights of intensity * max(0, n . l)),
// n the face normal turned towards the viewer, l the unit vector from the point to the light.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cairn/factors/se3.h"
#include "cairn/sim/texture.h"

namespace cairn::sim {

struct Plane {
  // Pose of the plane frame (the plane is its z = 0 rectangle).
  factors::SE3d world_from_object;
  // Side lengths along the object x and y axes, metres (> 0).
  Eigen::Vector2d size = Eigen::Vector2d(1.0, 1.0);
  Texture texture;
};

struct Box {
  static constexpr int kFaceMinusX = 0;
  static constexpr int kFacePlusX = 1;
  static constexpr int kFaceMinusY = 2;
  static constexpr int kFacePlusY = 3;
  static constexpr int kFaceMinusZ = 4;
  static constexpr int kFacePlusZ = 5;

  // Pose of the box frame (origin at the box centre, axes along its edges).
  factors::SE3d world_from_object;
  // Edge lengths along the object axes, metres (> 0).
  Eigen::Vector3d size = Eigen::Vector3d(1.0, 1.0, 1.0);
  // One texture per face, in face order.
  std::array<Texture, 6> face_textures;

  // The same texture on every face, with seed + face index as the face's seed (different texels).
  void SetAllFaces(const Texture& texture);
};

// A scripted path world_from_path(t).
//   static      always `pose`.
//   waypoints   piecewise linear in translation and geodesic (slerp) in rotation between
//               (times[i], poses[i]), times strictly increasing; before times.front() and after
//               times.back() it holds the end poses, unless ping_pong, where it goes back and forth
//               with period 2 (times.back() - times.front()).
//   circle      a horizontal circle (about the world z axis through `centre`) of `radius` at
//               `angular_velocity` rad/s from angle `phase` at t = 0; the path's x axis points
//               along the direction of motion and z stays up.
struct ObjectPath {
  enum class Type { kStatic, kWaypoints, kCircle };
  Type type = Type::kStatic;
  factors::SE3d pose;                                // static
  std::vector<double> times;                         // waypoints
  std::vector<factors::SE3d> poses;                  // waypoints
  bool ping_pong = false;                            // waypoints
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // circle
  double radius = 1.0;                               // circle, metres
  double angular_velocity = 0.5;                     // circle, rad/s
  double phase = 0.0;                                // circle, rad

  factors::SE3d WorldFromPath(double t) const;
  // Throws std::invalid_argument naming the bad field.
  void Check(const std::string& what = "path") const;
};

// "static", "waypoints", "circle".
std::string ObjectPathTypeToString(ObjectPath::Type type);
ObjectPath::Type ObjectPathTypeFromString(const std::string& name);

// A textured box moving along a path: world_from_box(t) = path.WorldFromPath(t) *
// box.world_from_object (box.world_from_object is the box's pose in the path frame, usually the
// identity). Pixels that see it are marked in RenderedFrame::dynamic_mask.
struct MovingObject {
  Box box;
  ObjectPath path;

  factors::SE3d WorldFromObject(double t) const {
    return path.WorldFromPath(t) * box.world_from_object;
  }
};

// A point light (no shadows, no fall-off).
struct Light {
  Eigen::Vector3d position = Eigen::Vector3d(0.0, 0.0, 3.0);  // world, metres
  double intensity = 0.5;                                     // >= 0
};

struct World {
  std::vector<Plane> planes;
  std::vector<Box> boxes;
  std::vector<MovingObject> moving_objects;
  std::vector<Light> lights;
  // Ambient term of the shading, >= 0.
  double ambient = 0.45;
  // Grey level in [0, 1] of rays that hit nothing.
  double background = 0.0;

  // Throws std::invalid_argument naming the bad field (e.g. "boxes[2].size").
  void Check() const;
};

// About the EuRoC Vicon room: boxes[0] is an 8 x 8 x 4 m room covering x in [-4.5, 3.5],
// y in [-3.5, 4.5], z in [0, 4] (floor at z = 0), which contains the EuRoC V1/V2 ground-truth
// trajectories (x [-3.8, 2.3], y [-2.5, 3.5], z [0.6, 2.9]) with >= 0.5 m to spare; eleven
// furniture-like boxes (cabinets, shelves, a table, a pillar along the walls, outside that flight
// volume; low crates below 0.5 m inside it), three posters and three ceiling lights, all with
// corner-rich procedural textures. Deterministic for a seed.
World DefaultWorld(std::uint64_t seed = 0);

// DefaultWorld laid out in a room that holds `flight_volume` (world frame, metres) with `margin`
// metres to spare on every side but the floor (z = 0, which must be below the volume): the room
// is the union of the default room and the padded volume, every position of the default layout
// is stretched affinely with it (sizes stay), and the low crates are cut to 0.35 m below the
// volume (left out when under 0.1 m). `cairn sim --trajectory` uses it, so that trajectories
// outside the Vicon room (EuRoC Machine Hall) never fly through a wall.
World DefaultWorldAround(const Eigen::AlignedBox3d& flight_volume, std::uint64_t seed = 0,
                         double margin = 1.0);

// Adds `count` moving boxes (0.3 - 0.8 m) on circles and ping-pong waypoint paths inside the room
// of DefaultWorld (z between 0.2 and 2.5 m), deterministic for `seed`.
void AddRandomMovingObjects(int count, std::uint64_t seed, World* world);

// YAML (yaml-cpp); the format is in docs/sim.md. Errors throw std::runtime_error naming the file,
// the line and the key. Image paths are resolved relative to the YAML file's folder.
World LoadWorldYaml(const std::string& path);
World ParseWorldYaml(const std::string& text, const std::string& source_name = "<string>",
                     const std::string& base_dir = "");
void SaveWorldYaml(const World& world, const std::string& path);
std::string WorldToYaml(const World& world);

}  // namespace cairn::sim
