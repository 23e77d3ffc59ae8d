// Built-in test scenarios of `cairn sim --scenario`: a world and a trajectory made for one
// question about a SLAM system.
//
//   default    DefaultWorld (the EuRoC-like room) and MakeProceduralTrajectory (40 s).
//   long_loop  a closed corridor circuit walked `laps` times (two by default, 207 m in 140 s):
//              where visual odometry drifts and loop closure must find every revisit.
//   aliasing   a row of identical rooms walked through once, never revisiting a place: every loop
//              a system accepts there is false.
//   walking_static  DefaultWorld seen by a camera standing still (TUM's fr3/walking_static) for
//              30 s, with walkers (dynamic_objects.h) crossing its view: the moving objects are
//              all the image motion there is.
//   escort     DefaultWorld, the default procedural flight, and a box moving with the camera
//              (dynamic_objects.h AddEscort at EscortCamFromBox()): the degenerate dynamic case,
//              an object whose image does not move.
//
// Frames and units as in world.h and se3_spline.h: world z up, floor at z = 0, metres, seconds;
// the trajectories are world_from_body with the EuRoC body frame (+x up, +z forward = the
// cameras' optical axes, +y to the right), so that the default EuRoC rig looks along the walk.
//
// Walks. Both trajectories follow a planar centreline c(s) (arc length s, tangent heading psi(s))
// at walking speed v, starting and ending at rest: the arc length is
//   s(t) = v/2 (t - T/pi sin(pi t / T))              for t in [0, T]   (T = ramp_time),
//   s(t) = v T / 2 + v (t - T)                       until the ramp down (the mirror image),
// so the duration is L / v + T for a path of length L. The body is at
//   c(s) + lateral(s) n(s) + (height + bob(s)) z,    n the left normal of the centreline,
// with heading psi(s) + yaw_wobble(s), pitch `pitch` (negative: looking down) and no roll;
// lateral, bob and yaw_wobble are sinusoids of the arc length (their amplitudes and wavelengths
// are the options) whose amplitudes rise smoothly from 0 over the first 5 m and fall back to 0
// over the last 5 m (a closed walk ends exactly where and as it started). The spline's control
// points sample this walk every knot_spacing seconds.
#pragma once

#include <cstdint>
#include <string>

#include "cairn/factors/se3.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/world.h"

namespace cairn::sim {

enum class ScenarioType { kDefault, kLongLoop, kAliasing, kWalkingStatic, kEscort };

// "default", "long_loop", "aliasing", "walking_static", "escort".
std::string ToString(ScenarioType type);
// Inverse of ToString; throws std::invalid_argument listing the known names.
ScenarioType ScenarioTypeFromString(const std::string& name);
// "default: ...; long_loop: ...; aliasing: ..." (one line per scenario, for --help).
std::string ScenarioHelp();

// The walk of both corridor scenarios (see the header comment).
struct WalkOptions {
  double speed = 1.5;                // v [m/s], > 0.
  double ramp_time = 2.0;            // T [s] of the speed ramps at the start and the end, >= 0.
  double height = 1.5;               // Body height above the floor [m], > 0.
  double pitch_deg = -6.0;           // Constant pitch [deg], in (-45, 45).
  double lateral = 0.3;              // Amplitude of the side-to-side sway [m], >= 0.
  double lateral_wavelength = 13.0;  // [m], > 0.
  double bob = 0.02;                 // Amplitude of the vertical bob [m], >= 0.
  double bob_wavelength = 1.5;       // [m], > 0.
  double yaw_wobble_deg = 4.0;       // Amplitude of the heading wobble [deg], >= 0.
  double yaw_wavelength = 9.7;       // [m], > 0.
  double knot_spacing = 0.1;         // Spline control-point spacing [s], > 0.
  // Seconds to keep from the start (> 0), or 0 for the whole walk.
  double duration = 0.0;
  // Throws std::invalid_argument naming the bad field ("WalkOptions.speed ...").
  void Check() const;
};

// A rectangular corridor circuit round a central block: the corridor's centreline is a rectangle
// of length_x x length_y metres centred on the origin with corners rounded to corner_radius
// (perimeter 2 (length_x + length_y) - (8 - 2 pi) corner_radius: 103.7 m by default), walked
// counter-clockwise from (0, -length_y / 2) heading +x. Walls corridor_width / 2 either side of
// the centreline (outer walls and the central block's walls), wall_height tall, a floor and a
// ceiling, all cut into panels of at most 4 m, each with its own corner-rich texture (no two
// alike, no blank surface); textured pillars stand against the outer walls every ~9 m and crates
// against the block every ~11 m. The camera passes every place of the first lap again on the next
// with the same heading (to within twice the yaw wobble) and within 2 * lateral metres.
struct LongLoopOptions {
  double length_x = 32.0;       // Centreline rectangle [m], > 2 corner_radius.
  double length_y = 22.0;       // [m], > 2 corner_radius.
  double corner_radius = 2.5;   // [m], > 0.
  double corridor_width = 4.0;  // [m]; the walk keeps >= 0.5 m from every wall (checked).
  double wall_height = 3.0;     // [m], > walk.height.
  double laps = 2.0;            // Times round the circuit, > 0 (1.5: a lap and a half).
  WalkOptions walk;
  std::uint64_t seed = 0;  // Seed of the textures.
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
  // The centreline's perimeter [m] (one lap).
  double Perimeter() const;
};

World LongLoopWorld(const LongLoopOptions& options = LongLoopOptions());
SE3Spline LongLoopTrajectory(const LongLoopOptions& options = LongLoopOptions());

// Perceptual aliasing: num_rooms identical rooms (room_length x room_width x wall_height) in a
// row along +x from x = 0, joined by identical partitions with a centred doorway (door_width x
// door_height); every room has the same wall, floor and ceiling textures (the same seeds) and the
// same furniture at the same place, and flat lighting (ambient only), so a view from one room is
// the view from any other up to sensor noise. The walk goes once along the centreline y = 0 from
// x = 1 to x = num_rooms * room_length - 1, with the sway and the heading wobble repeating every
// room (the walk's lateral and yaw wavelengths are replaced by room_length: the same pose
// relative to the room in every room, on the centreline in the doorways). It never comes back: no
// pose is within room_length / 2 of a pose more than a few seconds earlier.
struct AliasingOptions {
  int num_rooms = 8;         // >= 2.
  double room_length = 6.0;  // Along x [m], > 2.
  double room_width = 4.0;   // [m]; the walk keeps >= 0.5 m from the side walls (checked).
  double wall_height = 3.0;  // [m], > door_height.
  double door_width = 1.6;   // [m], > 2 (walk.lateral + 0.2) and < room_width - 0.4.
  double door_height = 2.2;  // [m], > walk.height.
  WalkOptions walk = [] {
    WalkOptions w;
    w.lateral = 0.15;
    w.yaw_wobble_deg = 12.0;
    return w;
  }();
  std::uint64_t seed = 0;  // Seed of the (shared) textures.
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

World AliasingWorld(const AliasingOptions& options = AliasingOptions());

// walking_static: the body pose (EuRoC body frame: +x up, +z forward) standing 1.4 m above the
// floor of DefaultWorld at (-2.5, 0.5), looking along world +x across the room.
factors::SE3d WalkingStaticPose();
// escort: where the box rides in camera 0's frame (0.25 m right, 0.15 m down, 1.3 m ahead) and its
// size (0.45 m cube): about 12 % of a 752 x 480 EuRoC image.
factors::SE3d EscortCamFromBox();
Eigen::Vector3d EscortBoxSize();
SE3Spline AliasingTrajectory(const AliasingOptions& options = AliasingOptions());

}  // namespace cairn::sim
