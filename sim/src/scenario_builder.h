// Building blocks of the scenarios (scenarios.h): planar centrelines, the walk along them, and
// textured walls cut into panels.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cairn/sim/scenarios.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/world.h"

namespace cairn::sim::internal {

// A planar curve of straight and circular pieces, by arc length s from a start point and
// heading (radians from world +x, counter-clockwise). Closed paths wrap s modulo the length; open
// ones continue straight along the end headings beyond their ends.
class PlanarPath {
 public:
  PlanarPath(const Eigen::Vector2d& start, double start_heading, bool closed);
  // Appends a straight piece of `length` > 0 metres.
  void Straight(double length);
  // Appends a circular arc of `radius` > 0 turning by `angle` radians (> 0: to the left).
  void Arc(double radius, double angle);

  double length() const { return length_; }
  // Position and heading at arc length s.
  void Evaluate(double s, Eigen::Vector2d* position, double* heading) const;

 private:
  struct Piece {
    double start_s;
    Eigen::Vector2d start;
    double heading;
    double length;
    double curvature;  // 1 / radius, signed; 0 for a straight piece
  };
  void AddPiece(double length, double curvature);
  static void Along(const Piece& piece, double ds, Eigen::Vector2d* position, double* heading);

  Eigen::Vector2d start_;
  double start_heading_;
  bool closed_;
  double length_ = 0.0;
  std::vector<Piece> pieces_;
};

// The walk of scenarios.h along the first `distance` metres of `path` (> 0; beyond its length a
// closed path goes round again), as a spline starting at t = 0.
SE3Spline WalkAlong(const PlanarPath& path, double distance, const WalkOptions& walk);

// Hands out texture seeds: a different one on every call, deterministic for the first seed.
class SeedSequence {
 public:
  explicit SeedSequence(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next();

 private:
  std::uint64_t state_;
};

// A procedural texture description.
Texture MakeTexture(TexturePattern pattern, std::uint64_t seed, double scale,
                    double contrast = 1.0);

// A vertical wall from `from` to `to` (floor points, world xy), from z = z0 to z1, seen from the
// side of `normal` (horizontal, unit), cut into equal panels of at most max_panel metres; each
// panel gets `texture` with the seed from `seeds` (nullptr: every panel keeps texture.seed). The
// texture is upright seen from the normal's side.
void AddWall(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double z0, double z1,
             const Eigen::Vector2d& normal, const Texture& texture, double max_panel,
             SeedSequence* seeds, World* world);

// Horizontal tiles at height z covering [min, max] (world xy), at most max_tile metres a side,
// leaving out the tiles wholly inside `hole` (when not empty).
void AddTiles(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double z,
              const Eigen::AlignedBox2d& hole, const Texture& texture, double max_tile,
              SeedSequence* seeds, World* world);

// A box standing on the floor (z = 0) at (x, y) with yaw `yaw` (radians), every face textured.
void AddStandingBox(const Eigen::Vector2d& centre, double yaw, const Eigen::Vector3d& size,
                    const Texture& texture, World* world);

}  // namespace cairn::sim::internal
