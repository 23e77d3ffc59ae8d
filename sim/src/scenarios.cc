#include "cairn/sim/scenarios.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"
#include "scenario_builder.h"

namespace cairn::sim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using internal::MakeTexture;
using internal::SeedSequence;

constexpr double kPi = 3.14159265358979323846;
// Longest side of a wall panel or a floor tile (keeps texels at 200 per metre under the 4096-texel
// cap of texture.h, and the renderer's bounding spheres tight).
constexpr double kMaxPanel = 4.0;
// Depth of the pillars along the outer walls and of the crates along the block [m].
constexpr double kPillarDepth = 0.5;
constexpr double kCrateDepth = 0.5;
// Clearance the walks keep from every wall and piece of furniture [m].
constexpr double kClearance = 0.5;
// Depth of the aliasing rooms' cabinets and crates [m].
constexpr double kCabinetDepth = 0.45;

constexpr core::EnumNames<ScenarioType, 5> kScenarioNames(
    "scenario", {{{ScenarioType::kDefault, "default"},
                  {ScenarioType::kLongLoop, "long_loop"},
                  {ScenarioType::kAliasing, "aliasing"},
                  {ScenarioType::kWalkingStatic, "walking_static"},
                  {ScenarioType::kEscort, "escort"}}});

// Boxes every ~spacing metres along the four sides of the rectangle |x| <= hx, |y| <= hy, keeping
// `corner_gap` from the corners, standing `inset` metres inside (inset > 0) or outside (< 0) it
// with their x axis along the side.
void AddBoxesAlongRectangle(double hx, double hy, double spacing, double corner_gap, double inset,
                            const Vector3d& size, const Texture& texture, SeedSequence* seeds,
                            World* world) {
  const Vector2d corners[4] = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
  for (int side = 0; side < 4; ++side) {
    const Vector2d from = corners[side];
    const Vector2d to = corners[(side + 1) % 4];
    const double length = (to - from).norm();
    const Vector2d along = (to - from) / length;
    const Vector2d inward(-along.y(), along.x());  // Counter-clockwise: left is inside.
    const double usable = length - 2.0 * corner_gap;
    if (usable <= 0.0) continue;
    const int n = std::max(1, static_cast<int>(std::floor(usable / spacing)));
    for (int i = 0; i < n; ++i) {
      const double d = corner_gap + (i + 0.5) * usable / n;
      Texture t = texture;
      t.seed = seeds->Next();
      internal::AddStandingBox(from + d * along + inset * inward, std::atan2(along.y(), along.x()),
                               size, t, world);
    }
  }
}

}  // namespace

std::string ToString(ScenarioType type) { return kScenarioNames.ToString(type); }

ScenarioType ScenarioTypeFromString(const std::string& name) {
  return kScenarioNames.FromString(name);
}

std::string ScenarioHelp() {
  return "default: the EuRoC-like room, procedural 40 s flight; "
         "long_loop: a 32 x 22 m corridor circuit walked twice (207 m, 140 s), revisits on the "
         "second lap; "
         "aliasing: 8 identical rooms in a row walked through once (no revisit); "
         "walking_static: a camera standing still for 30 s while walkers cross its view; "
         "escort: the procedural flight with a box moving with the camera (degenerate dynamic "
         "case)";
}

factors::SE3d WalkingStaticPose() {
  // Columns: body x (up) = world z, body y (right) = world -y, body z (forward) = world x.
  Eigen::Matrix3d R;
  R << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  return factors::SE3d(factors::SO3d(Eigen::Quaterniond(R)), Vector3d(-2.5, 0.5, 1.4));
}

factors::SE3d EscortCamFromBox() {
  return factors::SE3d(factors::SO3d(), Vector3d(0.25, 0.15, 1.3));
}

Eigen::Vector3d EscortBoxSize() { return {0.45, 0.45, 0.45}; }

void WalkOptions::Check() const {
  const core::Checker check("WalkOptions");
  for (const auto& [name, value] : {std::pair<const char*, double>{"speed", speed},
                                    {"height", height},
                                    {"lateral_wavelength", lateral_wavelength},
                                    {"bob_wavelength", bob_wavelength},
                                    {"yaw_wavelength", yaw_wavelength},
                                    {"knot_spacing", knot_spacing}}) {
    core::RequirePositive("WalkOptions", name, value);
  }
  for (const auto& [name, value] : {std::pair<const char*, double>{"ramp_time", ramp_time},
                                    {"lateral", lateral},
                                    {"bob", bob},
                                    {"yaw_wobble_deg", yaw_wobble_deg},
                                    {"duration", duration}}) {
    check(std::isfinite(value) && value >= 0.0, name, " must be finite and >= 0, got ", value);
  }
  check(std::abs(pitch_deg) < 45.0, "pitch_deg must be in (-45, 45), got ", pitch_deg);
}

void LongLoopOptions::Check() const {
  const core::Checker check("LongLoopOptions");
  for (const auto& [name, value] : {std::pair<const char*, double>{"length_x", length_x},
                                    {"length_y", length_y},
                                    {"corner_radius", corner_radius},
                                    {"corridor_width", corridor_width},
                                    {"wall_height", wall_height},
                                    {"laps", laps}}) {
    core::RequirePositive("LongLoopOptions", name, value);
  }
  walk.Check();
  check(2.0 * corner_radius < std::min(length_x, length_y),
        "corner_radius must be below half of length_x and length_y, got ", corner_radius);
  const double half = 0.5 * corridor_width;
  check(half - kPillarDepth - walk.lateral >= kClearance, "corridor_width (", corridor_width,
        " m) leaves less than ", kClearance, " m between the walk and the pillars");
  const double corner = corner_radius - std::sqrt(2.0) * std::max(0.0, corner_radius - half);
  check(corner - walk.lateral >= kClearance, "corner_radius (", corner_radius,
        " m) takes the walk within ", kClearance, " m of the central block's corners");
  check(wall_height > walk.height + walk.bob + 0.3, "wall_height must exceed walk.height + 0.3");
}

double LongLoopOptions::Perimeter() const {
  return 2.0 * (length_x + length_y) - (8.0 - 2.0 * kPi) * corner_radius;
}

World LongLoopWorld(const LongLoopOptions& options) {
  options.Check();
  World world;
  SeedSequence seeds(options.seed ^ 0x4C4F4F50ull);
  const double half = 0.5 * options.corridor_width;
  const double xo = 0.5 * options.length_x + half, yo = 0.5 * options.length_y + half;
  const double xi = 0.5 * options.length_x - half, yi = 0.5 * options.length_y - half;
  const double h = options.wall_height;
  const Texture wall = MakeTexture(TexturePattern::kMixed, 0, 0.5);
  // Outer walls face in, the block's walls face out (counter-clockwise corners).
  const Vector2d outer[4] = {{-xo, -yo}, {xo, -yo}, {xo, yo}, {-xo, yo}};
  const Vector2d inner[4] = {{-xi, -yi}, {xi, -yi}, {xi, yi}, {-xi, yi}};
  for (int side = 0; side < 4; ++side) {
    const Vector2d along_outer = (outer[(side + 1) % 4] - outer[side]).normalized();
    internal::AddWall(outer[side], outer[(side + 1) % 4], 0.0, h,
                      Vector2d(-along_outer.y(), along_outer.x()), wall, kMaxPanel, &seeds, &world);
    const Vector2d along_inner = (inner[(side + 1) % 4] - inner[side]).normalized();
    internal::AddWall(inner[side], inner[(side + 1) % 4], 0.0, h,
                      Vector2d(along_inner.y(), -along_inner.x()), wall, kMaxPanel, &seeds, &world);
  }
  const Eigen::AlignedBox2d block(Vector2d(-xi, -yi), Vector2d(xi, yi));
  internal::AddTiles({-xo, -yo}, {xo, yo}, 0.0, block,
                     MakeTexture(TexturePattern::kMixed, 0, 0.4, 0.8), kMaxPanel, &seeds, &world);
  internal::AddTiles({-xo, -yo}, {xo, yo}, h, block,
                     MakeTexture(TexturePattern::kRectangles, 0, 0.6, 0.7), kMaxPanel, &seeds,
                     &world);
  // Pillars against the outer walls, crates against the block.
  AddBoxesAlongRectangle(xo, yo, 9.0, 1.5, 0.5 * kPillarDepth, {0.6, kPillarDepth, h},
                         MakeTexture(TexturePattern::kRectangles, 0, 0.25), &seeds, &world);
  AddBoxesAlongRectangle(xi, yi, 11.0, 2.5, -0.5 * kCrateDepth, {0.9, kCrateDepth, 1.0},
                         MakeTexture(TexturePattern::kMixed, 0, 0.3), &seeds, &world);
  // Ceiling lights over the corridor: at the corners and the middles of the sides.
  const double mx = 0.5 * options.length_x, my = 0.5 * options.length_y;
  for (const Vector2d& p :
       {Vector2d(-mx, -my), Vector2d(mx, -my), Vector2d(mx, my), Vector2d(-mx, my),
        Vector2d(0, -my), Vector2d(mx, 0), Vector2d(0, my), Vector2d(-mx, 0)}) {
    world.lights.push_back(Light{Vector3d(p.x(), p.y(), h - 0.2), 0.08});
  }
  world.ambient = 0.5;
  world.background = 0.0;
  return world;
}

SE3Spline LongLoopTrajectory(const LongLoopOptions& options) {
  options.Check();
  const double a = 0.5 * options.length_x, b = 0.5 * options.length_y;
  const double r = options.corner_radius;
  internal::PlanarPath path(Vector2d(0.0, -b), 0.0, /*closed=*/true);
  path.Straight(a - r);
  path.Arc(r, 0.5 * kPi);
  path.Straight(2.0 * (b - r));
  path.Arc(r, 0.5 * kPi);
  path.Straight(2.0 * (a - r));
  path.Arc(r, 0.5 * kPi);
  path.Straight(2.0 * (b - r));
  path.Arc(r, 0.5 * kPi);
  path.Straight(a - r);
  return internal::WalkAlong(path, options.laps * path.length(), options.walk);
}

void AliasingOptions::Check() const {
  const core::Checker check("AliasingOptions");
  check(num_rooms >= 2, "num_rooms must be >= 2, got ", num_rooms);
  for (const auto& [name, value] : {std::pair<const char*, double>{"room_length", room_length},
                                    {"room_width", room_width},
                                    {"wall_height", wall_height},
                                    {"door_width", door_width},
                                    {"door_height", door_height}}) {
    core::RequirePositive("AliasingOptions", name, value);
  }
  walk.Check();
  check(room_length > 2.0, "room_length must be > 2 m, got ", room_length);
  check(0.5 * room_width - kCabinetDepth - walk.lateral >= kClearance, "room_width (", room_width,
        " m) leaves less than ", kClearance, " m between the walk and the cabinets");
  check(0.5 * door_width >= walk.lateral + 0.2, "door_width must be >= 2 (walk.lateral + 0.2)");
  check(door_width < room_width - 0.4, "door_width must be < room_width - 0.4");
  check(door_height > walk.height + walk.bob + 0.3, "door_height must exceed walk.height + 0.3");
  check(wall_height > door_height, "wall_height must exceed door_height");
}

World AliasingWorld(const AliasingOptions& options) {
  options.Check();
  World world;
  SeedSequence seeds(options.seed ^ 0x414C4941ull);
  const double l = options.room_length, hw = 0.5 * options.room_width, h = options.wall_height;
  const double hd = 0.5 * options.door_width, dh = options.door_height;
  // One texture per role, shared by every room.
  const Texture left = MakeTexture(TexturePattern::kMixed, seeds.Next(), 0.5);
  const Texture right = MakeTexture(TexturePattern::kMixed, seeds.Next(), 0.5);
  const Texture floor = MakeTexture(TexturePattern::kMixed, seeds.Next(), 0.4, 0.8);
  const Texture ceiling = MakeTexture(TexturePattern::kRectangles, seeds.Next(), 0.6, 0.7);
  const Texture door_left = MakeTexture(TexturePattern::kRectangles, seeds.Next(), 0.3);
  const Texture door_right = MakeTexture(TexturePattern::kRectangles, seeds.Next(), 0.3);
  const Texture lintel = MakeTexture(TexturePattern::kMixed, seeds.Next(), 0.3);
  const Texture end_wall = MakeTexture(TexturePattern::kMixed, seeds.Next(), 0.5);
  const Texture cabinet = MakeTexture(TexturePattern::kRectangles, seeds.Next(), 0.25);
  const Texture crate = MakeTexture(TexturePattern::kMixed, seeds.Next(), 0.3);
  const Vector2d facing_back(-1.0, 0.0);  // Partitions face the walk coming along +x.
  // Rooms 0 .. num_rooms (one more than the walk enters, so that every room it is in sees the
  // same next room through its doorway).
  const int rooms = options.num_rooms + 1;
  for (int i = 0; i < rooms; ++i) {
    const double x0 = i * l, x1 = (i + 1) * l;
    internal::AddWall({x0, hw}, {x1, hw}, 0.0, h, {0.0, -1.0}, left, l, nullptr, &world);
    internal::AddWall({x1, -hw}, {x0, -hw}, 0.0, h, {0.0, 1.0}, right, l, nullptr, &world);
    internal::AddTiles({x0, -hw}, {x1, hw}, 0.0, {}, floor, l, nullptr, &world);
    internal::AddTiles({x0, -hw}, {x1, hw}, h, {}, ceiling, l, nullptr, &world);
    internal::AddStandingBox({x0 + 0.25 * l, hw - 0.5 * kCabinetDepth}, 0.0,
                             {1.0, kCabinetDepth, 1.8}, cabinet, &world);
    internal::AddStandingBox({x0 + 0.65 * l, -hw + 0.5 * kCabinetDepth}, 0.0,
                             {0.7, kCabinetDepth, 0.8}, crate, &world);
    if (i == 0) {
      internal::AddWall({x0, hw}, {x0, -hw}, 0.0, h, {1.0, 0.0}, end_wall, kMaxPanel, nullptr,
                        &world);
      continue;
    }
    // The partition at x0 with its doorway on the centreline.
    internal::AddWall({x0, -hw}, {x0, -hd}, 0.0, h, facing_back, door_right, kMaxPanel, nullptr,
                      &world);
    internal::AddWall({x0, hd}, {x0, hw}, 0.0, h, facing_back, door_left, kMaxPanel, nullptr,
                      &world);
    internal::AddWall({x0, -hd}, {x0, hd}, dh, h, facing_back, lintel, kMaxPanel, nullptr, &world);
  }
  internal::AddWall({rooms * l, -hw}, {rooms * l, hw}, 0.0, h, facing_back, end_wall, kMaxPanel,
                    nullptr, &world);
  world.ambient = 0.9;  // Flat lighting: no light makes one room differ from the next.
  world.background = 0.0;
  return world;
}

SE3Spline AliasingTrajectory(const AliasingOptions& options) {
  options.Check();
  const double l = options.room_length;
  // From the middle of the first room to the middle of the last: the sway and the wobble
  // (wavelength l) are zero in every doorway.
  internal::PlanarPath path(Vector2d(0.5 * l, 0.0), 0.0, /*closed=*/false);
  path.Straight((options.num_rooms - 1) * l);
  WalkOptions walk = options.walk;
  walk.lateral_wavelength = l;
  walk.yaw_wavelength = l;
  return internal::WalkAlong(path, path.length(), walk);
}

}  // namespace cairn::sim
