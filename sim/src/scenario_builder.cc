#include "scenario_builder.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "cairn/core/check.h"
#include "random.h"

namespace cairn::sim::internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

// Arc length s(t) of a walk of `length` metres at `speed` with cosine ramps of `ramp` seconds.
double ArcLength(double t, double length, double speed, double ramp) {
  const double duration = length / speed + ramp;
  const auto ramp_up = [&](double tau) {
    if (ramp <= 0.0) return speed * tau;
    return 0.5 * speed * (tau - ramp / kPi * std::sin(kPi * tau / ramp));
  };
  if (t <= ramp) return ramp_up(t);  // Odd in t: t < 0 walks backwards off the start.
  if (t >= duration - ramp) return length - ramp_up(duration - t);
  return ramp_up(ramp) + speed * (t - ramp);
}

// Amplitude envelope of the sway, bob and wobble: 0 at both ends of the walk, rising smoothly
// (smoothstep) to 1 over kEnvelopeLength metres, so that a closed walk ends where it started.
constexpr double kEnvelopeLength = 5.0;
double Envelope(double s, double length) {
  const double x = std::clamp(std::min(s, length - s) / kEnvelopeLength, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

}  // namespace

PlanarPath::PlanarPath(const Eigen::Vector2d& start, double start_heading, bool closed)
    : start_(start), start_heading_(start_heading), closed_(closed) {}

void PlanarPath::Straight(double length) {
  core::Require(length > 0.0, "PlanarPath: a straight piece must be longer than 0 m");
  AddPiece(length, 0.0);
}

void PlanarPath::Arc(double radius, double angle) {
  core::Require(radius > 0.0 && angle != 0.0, "PlanarPath: an arc needs radius > 0, angle != 0");
  AddPiece(radius * std::abs(angle), (angle > 0.0 ? 1.0 : -1.0) / radius);
}

void PlanarPath::AddPiece(double length, double curvature) {
  Piece piece;
  piece.start_s = length_;
  if (pieces_.empty()) {
    piece.start = start_;
    piece.heading = start_heading_;
  } else {
    Along(pieces_.back(), pieces_.back().length, &piece.start, &piece.heading);
  }
  piece.length = length;
  piece.curvature = curvature;
  length_ += length;
  pieces_.push_back(piece);
}

void PlanarPath::Along(const Piece& piece, double ds, Eigen::Vector2d* position, double* heading) {
  const double k = piece.curvature;
  const double h0 = piece.heading;
  if (k == 0.0) {
    *position = piece.start + ds * Eigen::Vector2d(std::cos(h0), std::sin(h0));
    *heading = h0;
    return;
  }
  const double h1 = h0 + k * ds;
  *position =
      piece.start + Eigen::Vector2d(std::sin(h1) - std::sin(h0), std::cos(h0) - std::cos(h1)) / k;
  *heading = h1;
}

void PlanarPath::Evaluate(double s, Eigen::Vector2d* position, double* heading) const {
  core::RequireInvariant(!pieces_.empty(), "PlanarPath::Evaluate on an empty path");
  if (closed_) {
    s = std::fmod(s, length_);
    if (s < 0.0) s += length_;
  }
  // Beyond the ends of an open path: straight on along the end headings.
  if (s < 0.0) {
    Piece before = pieces_.front();
    before.curvature = 0.0;
    Along(before, s, position, heading);
    return;
  }
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), s,
                             [](double value, const Piece& p) { return value < p.start_s; });
  const Piece& piece = *(it - 1);
  if (s > piece.start_s + piece.length) {  // Past the end of the last piece.
    Eigen::Vector2d end;
    double end_heading;
    Along(piece, piece.length, &end, &end_heading);
    *position = end + (s - piece.start_s - piece.length) *
                          Eigen::Vector2d(std::cos(end_heading), std::sin(end_heading));
    *heading = end_heading;
    return;
  }
  Along(piece, s - piece.start_s, position, heading);
}

SE3Spline WalkAlong(const PlanarPath& path, double distance, const WalkOptions& walk) {
  walk.Check();
  const double length = distance;
  core::Require(length / walk.speed >= walk.ramp_time, "WalkOptions.ramp_time: the path (", length,
                " m) is too short for ramps of ", walk.ramp_time, " s at ", walk.speed, " m/s");
  const double full = length / walk.speed + walk.ramp_time;
  const double duration = walk.duration > 0.0 ? std::min(walk.duration, full) : full;
  const int num_segments =
      std::max(1, static_cast<int>(std::ceil(duration / walk.knot_spacing - 1e-9)));
  const double dt = duration / num_segments;
  // Body axes at zero yaw and pitch: +z (forward) = world +x, +x (up) = world +z, +y = world -y.
  Eigen::Matrix3d base;
  base << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  const Eigen::Matrix3d pitch =
      Eigen::AngleAxisd(-walk.pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  std::vector<factors::SO3d> rotations;
  std::vector<Eigen::Vector3d> positions;
  for (int k = 0; k < num_segments + 3; ++k) {
    const double s = ArcLength((k - 1) * dt, length, walk.speed, walk.ramp_time);
    Eigen::Vector2d c;
    double heading;
    path.Evaluate(s, &c, &heading);
    const double e = Envelope(s, length);
    const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
    const Eigen::Vector2d p =
        c + e * walk.lateral * std::sin(2.0 * kPi * s / walk.lateral_wavelength) * left;
    const double z = walk.height + e * walk.bob * std::sin(2.0 * kPi * s / walk.bob_wavelength);
    const double yaw = heading + e * walk.yaw_wobble_deg * kDegToRad *
                                     std::sin(2.0 * kPi * s / walk.yaw_wavelength);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * pitch * base;
    rotations.push_back(factors::SO3d::FromMatrix(R));
    positions.emplace_back(p.x(), p.y(), z);
  }
  return SE3Spline(0.0, dt, std::move(rotations), std::move(positions));
}

std::uint64_t SeedSequence::Next() {
  state_ = Mix64(state_);
  return state_;
}

Texture MakeTexture(TexturePattern pattern, std::uint64_t seed, double scale, double contrast) {
  Texture t;
  t.pattern = pattern;
  t.seed = seed;
  t.scale = scale;
  t.contrast = contrast;
  return t;
}

void AddWall(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double z0, double z1,
             const Eigen::Vector2d& normal, const Texture& texture, double max_panel,
             SeedSequence* seeds, World* world) {
  const double length = (to - from).norm();
  core::Require(length > 0.0 && z1 > z0, "AddWall: empty wall");
  const int n = std::max(1, static_cast<int>(std::ceil(length / max_panel - 1e-9)));
  const Eigen::Vector3d z_axis(normal.x(), normal.y(), 0.0);
  const Eigen::Vector3d x_axis = Eigen::Vector3d::UnitZ().cross(z_axis);  // y = up
  Eigen::Matrix3d R;
  R.col(0) = x_axis;
  R.col(1) = z_axis.cross(x_axis);
  R.col(2) = z_axis;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d mid = from + (i + 0.5) / n * (to - from);
    Plane panel;
    panel.world_from_object =
        factors::SE3d(Eigen::Quaterniond(R), Eigen::Vector3d(mid.x(), mid.y(), 0.5 * (z0 + z1)));
    panel.size = Eigen::Vector2d(length / n, z1 - z0);
    panel.texture = texture;
    if (seeds != nullptr) panel.texture.seed = seeds->Next();
    world->planes.push_back(panel);
  }
}

void AddTiles(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double z,
              const Eigen::AlignedBox2d& hole, const Texture& texture, double max_tile,
              SeedSequence* seeds, World* world) {
  const Eigen::Vector2d size = max - min;
  const int nx = std::max(1, static_cast<int>(std::ceil(size.x() / max_tile - 1e-9)));
  const int ny = std::max(1, static_cast<int>(std::ceil(size.y() / max_tile - 1e-9)));
  const Eigen::Vector2d step(size.x() / nx, size.y() / ny);
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector2d lo = min + Eigen::Vector2d(i * step.x(), j * step.y());
      const Eigen::AlignedBox2d tile(lo, lo + step);
      if (!hole.isEmpty() && hole.contains(tile)) continue;
      Plane plane;
      const Eigen::Vector2d c = tile.center();
      plane.world_from_object =
          factors::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(c.x(), c.y(), z));
      plane.size = step;
      plane.texture = texture;
      if (seeds != nullptr) plane.texture.seed = seeds->Next();
      world->planes.push_back(plane);
    }
  }
}

void AddStandingBox(const Eigen::Vector2d& centre, double yaw, const Eigen::Vector3d& size,
                    const Texture& texture, World* world) {
  Box box;
  box.size = size;
  box.world_from_object =
      factors::SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
                    Eigen::Vector3d(centre.x(), centre.y(), 0.5 * size.z()));
  box.SetAllFaces(texture);
  world->boxes.push_back(box);
}

}  // namespace cairn::sim::internal
