#include "cairn/sim/renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "random.h"

namespace cairn::sim {
namespace {

constexpr int kTile = 16;
constexpr float kMinT = 1e-4f;  // metres: hits closer than this to the camera centre are ignored

// Runs f(i) for i in [0, n) on `threads` threads (the caller's included), dynamically scheduled.
template <typename F>
void ParallelFor(int n, int threads, const F& f) {
  threads = std::min(threads, n);
  if (threads <= 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<int> next{0};
  auto work = [&]() {
    for (int i = next.fetch_add(1); i < n; i = next.fetch_add(1)) f(i);
  };
  std::vector<std::thread> workers;
  workers.reserve(threads - 1);
  for (int k = 1; k < threads; ++k) workers.emplace_back(work);
  work();
  for (std::thread& w : workers) w.join();
}

// Sub-sample offsets (pixels) of a k x k sheared grid: x = (i + (j + 0.5) / k) / k - 0.5,
// y = (j + 0.5) / k - 0.5 (stratified in both axes, every x and y distinct; k = 2 is the rotated
// grid (+-1/8, +-3/8)).
std::vector<Eigen::Vector2d> SubsampleOffsets(int spp) {
  std::vector<Eigen::Vector2d> offsets;
  if (spp == 1) {
    offsets.emplace_back(0.0, 0.0);
    return offsets;
  }
  const int k = spp == 4 ? 2 : 4;
  for (int j = 0; j < k; ++j) {
    for (int i = 0; i < k; ++i) {
      offsets.emplace_back((i + (j + 0.5) / k) / k - 0.5, (j + 0.5) / k - 0.5);
    }
  }
  return offsets;
}

struct V3 {
  float x, y, z;
};
inline float Dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

V3 ToV3(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

// Per-camera ray tables.
struct CameraTable {
  factors::CameraModelType model_type;
  int width = 0;
  int height = 0;
  std::vector<double> params;
  int spp = 1;
  std::vector<V3> rays;        // centre ray of each pixel, unit, camera frame; zero when invalid
  std::vector<V3> sub_rays;    // spp rays per pixel (when spp > 1)
  std::vector<float> spacing;  // angle between neighbouring pixel rays, radians
  int tiles_x = 0;
  int tiles_y = 0;
  std::vector<V3> tile_axis;
  std::vector<float> tile_angle;  // half-angle of the tile's cone of rays; < 0: no valid ray
  std::vector<float> tile_cos;
  std::vector<float> tile_sin;

  bool Matches(const factors::Camera& camera, int samples) const {
    return model_type == camera.model_type() && width == camera.width() &&
           height == camera.height() && params == camera.params() && spp == samples;
  }
};

std::shared_ptr<CameraTable> BuildCameraTable(const factors::Camera& camera, int spp, int threads) {
  auto table = std::make_shared<CameraTable>();
  table->model_type = camera.model_type();
  table->width = camera.width();
  table->height = camera.height();
  table->params = camera.params();
  table->spp = spp;
  const int w = camera.width();
  const int h = camera.height();
  const std::size_t n = static_cast<std::size_t>(w) * h;
  table->rays.assign(n, V3{0, 0, 0});
  if (spp > 1) table->sub_rays.assign(n * spp, V3{0, 0, 0});
  table->spacing.assign(n, 0.0f);
  const std::vector<Eigen::Vector2d> offsets = SubsampleOffsets(spp);
  std::vector<Eigen::Vector3d> centre(n, Eigen::Vector3d::Zero());
  std::vector<char> valid(n, 0);
  ParallelFor(h, threads, [&](int r) {
    Eigen::Vector3d b;
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * w + c;
      if (camera.Unproject(Eigen::Vector2d(c, r), &b)) {
        centre[i] = b;
        valid[i] = 1;
        table->rays[i] = ToV3(b);
      }
      if (spp > 1) {
        for (int k = 0; k < spp; ++k) {
          if (camera.Unproject(Eigen::Vector2d(c + offsets[k].x(), r + offsets[k].y()), &b)) {
            table->sub_rays[i * spp + k] = ToV3(b);
          }
        }
      }
    }
  });
  // Ray spacing: mean of the angles to the neighbours (central differences where possible).
  ParallelFor(h, threads, [&](int r) {
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * w + c;
      if (!valid[i]) continue;
      double sum = 0.0;
      int count = 0;
      auto add = [&](int cc, int rr) {
        if (cc < 0 || cc >= w || rr < 0 || rr >= h) return;
        const std::size_t j = static_cast<std::size_t>(rr) * w + cc;
        if (!valid[j]) return;
        sum += (centre[j] - centre[i]).norm();
        ++count;
      };
      add(c - 1, r);
      add(c + 1, r);
      add(c, r - 1);
      add(c, r + 1);
      table->spacing[i] = count > 0 ? static_cast<float>(sum / count) : 0.0f;
    }
  });
  // Tile cones over every ray cast in the tile.
  table->tiles_x = (w + kTile - 1) / kTile;
  table->tiles_y = (h + kTile - 1) / kTile;
  const int num_tiles = table->tiles_x * table->tiles_y;
  table->tile_axis.assign(num_tiles, V3{0, 0, 1});
  table->tile_angle.assign(num_tiles, -1.0f);
  table->tile_cos.assign(num_tiles, 1.0f);
  table->tile_sin.assign(num_tiles, 0.0f);
  ParallelFor(num_tiles, threads, [&](int tile) {
    const int tx = tile % table->tiles_x;
    const int ty = tile / table->tiles_x;
    const int c0 = tx * kTile;
    const int r0 = ty * kTile;
    const int c1 = std::min(w, c0 + kTile);
    const int r1 = std::min(h, r0 + kTile);
    std::vector<Eigen::Vector3d> rays;
    for (int r = r0; r < r1; ++r) {
      for (int c = c0; c < c1; ++c) {
        const std::size_t i = static_cast<std::size_t>(r) * w + c;
        const V3& v = table->rays[i];
        if (Dot(v, v) > 0.0f) rays.emplace_back(v.x, v.y, v.z);
        for (int k = 0; spp > 1 && k < spp; ++k) {
          const V3& s = table->sub_rays[i * spp + k];
          if (Dot(s, s) > 0.0f) rays.emplace_back(s.x, s.y, s.z);
        }
      }
    }
    if (rays.empty()) return;
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& v : rays) axis += v;
    if (axis.norm() < 1e-9) {
      axis = Eigen::Vector3d::UnitZ();
    }
    axis.normalize();
    double max_angle = 0.0;
    for (const Eigen::Vector3d& v : rays) {
      max_angle = std::max(max_angle, std::acos(std::clamp(axis.dot(v) / v.norm(), -1.0, 1.0)));
    }
    max_angle = std::min(max_angle + 1e-3, M_PI);  // margin for float rounding
    table->tile_axis[tile] = ToV3(axis);
    table->tile_angle[tile] = static_cast<float>(max_angle);
    table->tile_cos[tile] = static_cast<float>(std::cos(max_angle));
    table->tile_sin[tile] = static_cast<float>(std::sin(max_angle));
  });
  return table;
}

// Texture of one face and its density.
struct FaceTexture {
  MipMap mip;
  float texels_per_metre = 1.0f;
};

// Static description of a primitive (plane or box) in the world.
struct PrimitiveInfo {
  bool plane = false;
  int moving_index = -1;  // index into World::moving_objects, or -1 for a static primitive
  factors::SE3d world_from_object;
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  // Bounding spheres covering the primitive (object frame centres, radii): the box cut into
  // near-cubes, so that elongated boxes and planes are culled tightly.
  std::vector<Eigen::Vector3d> sphere_centres;
  std::vector<double> sphere_radii;
  int faces[6] = {-1, -1, -1, -1, -1, -1};  // indices into Impl::textures
};

// Cuts the primitive into cells of side about max(min side, max side / 4) (at most 4 per axis)
// and bounds each by a sphere.
void AddBoundingSpheres(PrimitiveInfo* info) {
  const Eigen::Vector3d size = 2.0 * info->half;
  const double min_side = info->plane ? 0.0 : size.minCoeff();
  const double cell = std::max(min_side, size.maxCoeff() / 4.0);
  int n[3];
  for (int a = 0; a < 3; ++a)
    n[a] = std::clamp(static_cast<int>(std::ceil(size[a] / cell - 1e-9)), 1, 4);
  const Eigen::Vector3d step(size.x() / n[0], size.y() / n[1], size.z() / n[2]);
  const double radius = 0.5 * step.norm();
  for (int i = 0; i < n[0]; ++i) {
    for (int j = 0; j < n[1]; ++j) {
      for (int k = 0; k < n[2]; ++k) {
        info->sphere_centres.emplace_back(-info->half + Eigen::Vector3d((i + 0.5) * step.x(),
                                                                        (j + 0.5) * step.y(),
                                                                        (k + 0.5) * step.z()));
        info->sphere_radii.push_back(radius);
      }
    }
  }
}

// A primitive at one instant, in the camera frame.
struct Primitive {
  float R[9];  // object_from_cam rotation, row-major
  float o[3];  // camera centre in the object frame
  float h[3];  // half sizes (plane: h[2] = 0)
  float inv2h[3];
  float near;  // lower bound of the distance of any hit from the camera centre
  bool plane;
  bool dynamic;
  std::uint32_t face_id_base;  // global face id of face 0, starting at 1
  const FaceTexture* faces[6];
  int first_sphere;  // into Scene::spheres
  int num_spheres;
};

struct Sphere {
  V3 centre;  // camera frame
  float dist;
  float sin_d;  // angular radius seen from the camera
  float cos_d;
  float ang_d;
  bool inside;
};

struct Hit {
  int prim = -1;
  int face = 0;
  float t = std::numeric_limits<float>::infinity();
};

// Face texture axes (world.h): s along axis kS[a], t along -axis kT[a].
constexpr int kSAxis[3] = {1, 0, 0};
constexpr int kTAxis[3] = {2, 2, 1};

// The world at one instant, seen from one camera pose.
struct Scene {
  std::vector<Primitive> prims;  // sorted by near
  std::vector<Sphere> spheres;
  std::vector<std::uint32_t> list_offsets;  // per tile, into lists (num_tiles + 1)
  std::vector<std::uint16_t> lists;
  std::vector<V3> light_pos;
  std::vector<float> light_intensity;
  float ambient = 0.0f;
  float background = 0.0f;

  inline Hit Trace(const V3& d, int tile) const {
    Hit best;
    const std::uint16_t* it = lists.data() + list_offsets[tile];
    const std::uint16_t* end = lists.data() + list_offsets[tile + 1];
    for (; it != end; ++it) {
      const Primitive& p = prims[*it];
      if (p.near > best.t) break;
      const float* R = p.R;
      if (p.plane) {
        const float dz = R[6] * d.x + R[7] * d.y + R[8] * d.z;
        if (dz == 0.0f) continue;
        const float t = -p.o[2] / dz;
        if (!(t > kMinT && t < best.t)) continue;
        const float x = p.o[0] + t * (R[0] * d.x + R[1] * d.y + R[2] * d.z);
        if (std::abs(x) > p.h[0]) continue;
        const float y = p.o[1] + t * (R[3] * d.x + R[4] * d.y + R[5] * d.z);
        if (std::abs(y) > p.h[1]) continue;
        best.prim = static_cast<int>(*it);
        best.face = 5;
        best.t = t;
        continue;
      }
      float dd[3] = {R[0] * d.x + R[1] * d.y + R[2] * d.z, R[3] * d.x + R[4] * d.y + R[5] * d.z,
                     R[6] * d.x + R[7] * d.y + R[8] * d.z};
      float t_near = -std::numeric_limits<float>::infinity();
      float t_far = std::numeric_limits<float>::infinity();
      int a_near = 0;
      int a_far = 0;
      for (int a = 0; a < 3; ++a) {
        const float inv = 1.0f / (dd[a] != 0.0f ? dd[a] : 1e-30f);
        float t1 = (-p.h[a] - p.o[a]) * inv;
        float t2 = (p.h[a] - p.o[a]) * inv;
        if (t1 > t2) std::swap(t1, t2);
        if (t1 > t_near) {
          t_near = t1;
          a_near = a;
        }
        if (t2 < t_far) {
          t_far = t2;
          a_far = a;
        }
      }
      if (!(t_near <= t_far) || !(t_far > kMinT)) continue;
      if (t_near > kMinT) {
        if (t_near < best.t) {
          best.prim = static_cast<int>(*it);
          best.face = 2 * a_near + (dd[a_near] > 0.0f ? 0 : 1);
          best.t = t_near;
        }
      } else if (t_far < best.t) {  // the camera is inside the box
        best.prim = static_cast<int>(*it);
        best.face = 2 * a_far + (dd[a_far] > 0.0f ? 1 : 0);
        best.t = t_far;
      }
    }
    return best;
  }

  // Shaded radiance of a hit; footprint_scale = ray spacing (radians) times the sample's share of
  // the pixel.
  inline float Shade(const Hit& hit, const V3& d, float footprint_scale) const {
    if (hit.prim < 0) return background;
    const Primitive& p = prims[hit.prim];
    const float* R = p.R;
    const float dd[3] = {R[0] * d.x + R[1] * d.y + R[2] * d.z, R[3] * d.x + R[4] * d.y + R[5] * d.z,
                         R[6] * d.x + R[7] * d.y + R[8] * d.z};
    const int a = hit.face >> 1;
    const int sa = kSAxis[a];
    const int ta = kTAxis[a];
    const float ps = p.o[sa] + hit.t * dd[sa];
    const float pt = p.o[ta] + hit.t * dd[ta];
    const float s = (ps + p.h[sa]) * p.inv2h[sa];
    const float t = (p.h[ta] - pt) * p.inv2h[ta];
    // Normal of axis a in the camera frame: row a of object_from_cam, turned to the viewer.
    V3 n{R[3 * a], R[3 * a + 1], R[3 * a + 2]};
    float cos_inc = Dot(n, d);
    if (cos_inc > 0.0f) {
      n = V3{-n.x, -n.y, -n.z};
    } else {
      cos_inc = -cos_inc;
    }
    const FaceTexture* tex = p.faces[hit.face];
    const float footprint =
        hit.t * footprint_scale * tex->texels_per_metre / std::sqrt(std::max(cos_inc, 0.02f));
    const float albedo = tex->mip.Sample(s, t, footprint);
    float shade = ambient;
    const V3 point{hit.t * d.x, hit.t * d.y, hit.t * d.z};
    for (std::size_t k = 0; k < light_pos.size(); ++k) {
      const V3 l{light_pos[k].x - point.x, light_pos[k].y - point.y, light_pos[k].z - point.z};
      const float ndl = Dot(n, l);
      if (ndl > 0.0f) shade += light_intensity[k] * ndl / std::sqrt(Dot(l, l));
    }
    return albedo * shade;
  }
};

}  // namespace

struct Renderer::Impl {
  std::vector<FaceTexture> textures;
  std::vector<PrimitiveInfo> primitives;
  int threads = 1;
  mutable std::mutex mutex;
  mutable std::vector<std::shared_ptr<CameraTable>> tables;

  std::shared_ptr<CameraTable> Table(const factors::Camera& camera, int spp) const {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& t : tables) {
      if (t->Matches(camera, spp)) return t;
    }
    tables.push_back(BuildCameraTable(camera, spp, threads));
    return tables.back();
  }

  void BuildScene(const World& world, const CameraTable& table, double time,
                  const factors::SE3d& world_from_cam, Scene* scene) const {
    const factors::SE3d cam_from_world = world_from_cam.Inverse();
    scene->prims.clear();
    scene->spheres.clear();
    std::vector<Primitive> prims;
    prims.reserve(primitives.size());
    std::uint32_t face_id = 1;
    for (const PrimitiveInfo& info : primitives) {
      Primitive p;
      const factors::SE3d world_from_object =
          info.moving_index >= 0 ? world.moving_objects[info.moving_index].WorldFromObject(time)
                                 : info.world_from_object;
      const factors::SE3d object_from_cam = world_from_object.Inverse() * world_from_cam;
      const Eigen::Matrix3d R = object_from_cam.rotation().Matrix();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) p.R[3 * r + c] = static_cast<float>(R(r, c));
        p.o[r] = static_cast<float>(object_from_cam.translation()[r]);
        p.h[r] = static_cast<float>(info.half[r]);
        p.inv2h[r] = info.half[r] > 0.0 ? static_cast<float>(0.5 / info.half[r]) : 0.0f;
      }
      p.plane = info.plane;
      p.dynamic = info.moving_index >= 0;
      p.face_id_base = face_id;
      face_id += 6;
      for (int f = 0; f < 6; ++f)
        p.faces[f] = info.faces[f] >= 0 ? &textures[info.faces[f]] : nullptr;
      p.first_sphere = static_cast<int>(scene->spheres.size());
      p.num_spheres = static_cast<int>(info.sphere_centres.size());
      const factors::SE3d cam_from_object = cam_from_world * world_from_object;
      float near = std::numeric_limits<float>::infinity();
      for (std::size_t k = 0; k < info.sphere_centres.size(); ++k) {
        const Eigen::Vector3d c = cam_from_object * info.sphere_centres[k];
        const double r = info.sphere_radii[k] * (1.0 + 1e-5) + 1e-5;
        Sphere sphere;
        sphere.centre = ToV3(c);
        sphere.dist = static_cast<float>(c.norm());
        sphere.inside = c.norm() <= r;
        sphere.sin_d = sphere.inside ? 1.0f : static_cast<float>(r / c.norm());
        sphere.cos_d = std::sqrt(std::max(0.0f, 1.0f - sphere.sin_d * sphere.sin_d));
        sphere.ang_d = std::asin(sphere.sin_d);
        scene->spheres.push_back(sphere);
        near = std::min(near, static_cast<float>(c.norm() - r));
      }
      // A camera inside a box hits it no closer than the nearest face.
      const Eigen::Vector3d& o = object_from_cam.translation();
      if (!info.plane && (o.array().abs() < info.half.array()).all()) {
        near = static_cast<float>((info.half.array() - o.array().abs()).minCoeff());
      }
      p.near = near - 1e-3f;
      prims.push_back(p);
    }
    std::stable_sort(prims.begin(), prims.end(),
                     [](const Primitive& a, const Primitive& b) { return a.near < b.near; });
    scene->prims = std::move(prims);
    const std::size_t np = scene->prims.size();
    const int num_tiles = table.tiles_x * table.tiles_y;
    scene->list_offsets.assign(num_tiles + 1, 0);
    scene->lists.clear();
    for (int tile = 0; tile < num_tiles; ++tile) {
      scene->list_offsets[tile] = static_cast<std::uint32_t>(scene->lists.size());
      const float beta = table.tile_angle[tile];
      if (beta < 0.0f) continue;
      const V3& axis = table.tile_axis[tile];
      const float cos_b = table.tile_cos[tile];
      const float sin_b = table.tile_sin[tile];
      for (std::size_t k = 0; k < np; ++k) {
        const Primitive& p = scene->prims[k];
        bool meets = false;
        for (int j = p.first_sphere; j < p.first_sphere + p.num_spheres && !meets; ++j) {
          const Sphere& sp = scene->spheres[j];
          meets = sp.inside || beta + sp.ang_d >= static_cast<float>(M_PI);
          if (!meets) {
            const float cos_gamma = Dot(axis, sp.centre) / sp.dist;
            meets = cos_gamma >= cos_b * sp.cos_d - sin_b * sp.sin_d - 1e-6f;
          }
        }
        if (meets) scene->lists.push_back(static_cast<std::uint16_t>(k));
      }
    }
    scene->list_offsets[num_tiles] = static_cast<std::uint32_t>(scene->lists.size());
    scene->light_pos.clear();
    scene->light_intensity.clear();
    for (const Light& light : world.lights) {
      scene->light_pos.push_back(ToV3(cam_from_world * light.position));
      scene->light_intensity.push_back(static_cast<float>(light.intensity));
    }
    scene->ambient = static_cast<float>(world.ambient);
    scene->background = static_cast<float>(world.background);
  }
};

void RenderOptions::Check() const {
  if (samples_per_pixel != 1 && samples_per_pixel != 4 && samples_per_pixel != 16) {
    throw std::invalid_argument("RenderOptions.samples_per_pixel must be 1, 4 or 16");
  }
  if (!(noise_sigma >= 0.0) || !std::isfinite(noise_sigma)) {
    throw std::invalid_argument("RenderOptions.noise_sigma must be >= 0 and finite");
  }
  if (!(shot_noise >= 0.0) || !std::isfinite(shot_noise)) {
    throw std::invalid_argument("RenderOptions.shot_noise must be >= 0 and finite");
  }
  if (!(exposure > 0.0) || !std::isfinite(exposure)) {
    throw std::invalid_argument("RenderOptions.exposure must be positive and finite");
  }
  if (!(gain > 0.0) || !std::isfinite(gain)) {
    throw std::invalid_argument("RenderOptions.gain must be positive and finite");
  }
  if (!(low_light > 0.0 && low_light <= 1.0)) {
    throw std::invalid_argument("RenderOptions.low_light must be in (0, 1]");
  }
  if (!(exposure_time > 0.0) || !std::isfinite(exposure_time)) {
    throw std::invalid_argument("RenderOptions.exposure_time must be positive and finite");
  }
  if (motion_blur_subframes < 1) {
    throw std::invalid_argument("RenderOptions.motion_blur_subframes must be >= 1");
  }
  if (num_threads < 0) throw std::invalid_argument("RenderOptions.num_threads must be >= 0");
}

Renderer::Renderer(const World& world, RenderOptions options)
    : world_(world), options_(options), impl_(std::make_unique<Impl>()) {
  world_.Check();
  options_.Check();
  impl_->threads = options_.num_threads > 0
                       ? options_.num_threads
                       : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  // Faces to texture: (texture, width_m, height_m) per face, generated in parallel.
  struct FaceJob {
    const Texture* texture;
    double width_m;
    double height_m;
  };
  std::vector<FaceJob> jobs;
  auto add_box = [&](const Box& box, int moving_index) {
    PrimitiveInfo info;
    info.world_from_object = box.world_from_object;
    info.moving_index = moving_index;
    info.half = box.size / 2.0;
    AddBoundingSpheres(&info);
    const double side[3][2] = {
        {box.size.y(), box.size.z()}, {box.size.x(), box.size.z()}, {box.size.x(), box.size.y()}};
    for (int f = 0; f < 6; ++f) {
      info.faces[f] = static_cast<int>(jobs.size());
      jobs.push_back({&box.face_textures[f], side[f / 2][0], side[f / 2][1]});
    }
    impl_->primitives.push_back(info);
  };
  for (const Plane& plane : world_.planes) {
    PrimitiveInfo info;
    info.plane = true;
    info.world_from_object = plane.world_from_object;
    info.half = Eigen::Vector3d(plane.size.x() / 2, plane.size.y() / 2, 0.0);
    AddBoundingSpheres(&info);
    info.faces[4] = info.faces[5] = static_cast<int>(jobs.size());
    jobs.push_back({&plane.texture, plane.size.x(), plane.size.y()});
    impl_->primitives.push_back(info);
  }
  for (const Box& box : world_.boxes) add_box(box, -1);
  for (std::size_t i = 0; i < world_.moving_objects.size(); ++i) {
    add_box(world_.moving_objects[i].box, static_cast<int>(i));
  }
  if (impl_->primitives.size() > 65535) {
    throw std::invalid_argument("World: at most 65535 primitives");
  }
  impl_->textures.resize(jobs.size());
  std::vector<std::string> errors(jobs.size());
  ParallelFor(static_cast<int>(jobs.size()), impl_->threads, [&](int j) {
    try {
      const cv::Mat level0 = GenerateTexture(*jobs[j].texture, jobs[j].width_m, jobs[j].height_m);
      impl_->textures[j].mip = MipMap(level0);
      impl_->textures[j].texels_per_metre = static_cast<float>(
          std::max(level0.cols / jobs[j].width_m, level0.rows / jobs[j].height_m));
    } catch (const std::exception& e) {
      errors[j] = e.what();
    }
  });
  for (const std::string& e : errors) {
    if (!e.empty()) throw std::runtime_error(e);
  }
}

Renderer::~Renderer() = default;

RenderedFrame Renderer::Render(const factors::Camera& camera, const factors::SE3d& world_from_cam,
                               double time) const {
  return Render(
      camera, [&world_from_cam](double) { return world_from_cam; }, time);
}

namespace {

// One instant's ray casting into a frame: radiance `out` per pixel; with `aux`, also the depth
// (when rendered) and the dynamic-object mask of `frame`. `ids` is scratch (the face id per pixel).
struct InstantRenderer {
  const CameraTable& table;
  const Scene& scene;
  int threads;
  int spp;
  bool adaptive;
  std::vector<std::uint32_t>* ids;

  void Render(float* out, RenderedFrame* frame, bool aux, bool depth) const {
    PixelCentres(out, aux ? frame : nullptr, depth);
    if (spp > 1) Supersample(out);
  }

  // Pass 1: one ray through every pixel centre.
  void PixelCentres(float* out, RenderedFrame* frame, bool depth) const {
    const int w = table.width, h = table.height;
    std::uint32_t* id = ids->data();
    ParallelFor(table.tiles_y, threads, [&](int ty) {
      const int r1 = std::min(h, (ty + 1) * kTile);
      for (int r = ty * kTile; r < r1; ++r) {
        std::uint8_t* mask_row =
            frame != nullptr ? frame->dynamic_mask.ptr<std::uint8_t>(r) : nullptr;
        float* depth_row = frame != nullptr && depth ? frame->depth.ptr<float>(r) : nullptr;
        for (int c = 0; c < w; ++c) {
          const std::size_t i = static_cast<std::size_t>(r) * w + c;
          const V3& d = table.rays[i];
          if (!(Dot(d, d) > 0.0f)) {
            out[i] = scene.background;
            id[i] = 0;
            continue;
          }
          const int tile = ty * table.tiles_x + c / kTile;
          const Hit hit = scene.Trace(d, tile);
          out[i] = scene.Shade(hit, d, table.spacing[i]);
          if (hit.prim < 0) {
            id[i] = 0;
            continue;
          }
          const Primitive& p = scene.prims[hit.prim];
          id[i] = p.face_id_base + static_cast<std::uint32_t>(hit.face);
          if (mask_row != nullptr && p.dynamic) mask_row[c] = 255;
          if (depth_row != nullptr && d.z > 0.0f) depth_row[c] = hit.t * d.z;
        }
      }
    });
  }

  // Pass 2: spp sub-rays per pixel, everywhere or (adaptive) where the face changes.
  void Supersample(float* out) const {
    const int w = table.width, h = table.height;
    const std::uint32_t* id = ids->data();
    const float sub_scale = 1.0f / std::sqrt(static_cast<float>(spp));
    ParallelFor(table.tiles_y, threads, [&](int ty) {
      const int r1 = std::min(h, (ty + 1) * kTile);
      for (int r = ty * kTile; r < r1; ++r) {
        for (int c = 0; c < w; ++c) {
          const std::size_t i = static_cast<std::size_t>(r) * w + c;
          if (adaptive) {
            const std::uint32_t v = id[i];
            const bool edge = (c > 0 && id[i - 1] != v) || (c + 1 < w && id[i + 1] != v) ||
                              (r > 0 && id[i - w] != v) || (r + 1 < h && id[i + w] != v);
            if (!edge) continue;
          }
          const int tile = ty * table.tiles_x + c / kTile;
          const float fp = table.spacing[i] * sub_scale;
          float sum = 0.0f;
          for (int k = 0; k < spp; ++k) {
            const V3& d = table.sub_rays[i * spp + k];
            if (!(Dot(d, d) > 0.0f)) {
              sum += scene.background;
              continue;
            }
            sum += scene.Shade(scene.Trace(d, tile), d, fp);
          }
          out[i] = sum / static_cast<float>(spp);
        }
      }
    });
  }
};

// The sensor: exposure, read and shot noise (a hash of the seed, time and pose, so frames are
// reproducible), gain, 8-bit quantisation of `radiance` into frame->image.
void ApplySensor(const RenderOptions& options, const std::vector<float>& radiance, double time,
                 const factors::SE3d& pose, int threads, RenderedFrame* frame) {
  std::uint64_t key = Mix64(options.seed);
  auto mix_double = [&key](double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof(bits));
    key = Mix64(key ^ bits);
  };
  mix_double(time);
  for (int k = 0; k < 3; ++k) mix_double(pose.translation()[k]);
  const Eigen::Quaterniond& q = pose.rotation().quaternion();
  for (int k = 0; k < 4; ++k) mix_double(q.coeffs()[k]);
  const float signal_scale = static_cast<float>(255.0 * options.exposure * options.low_light);
  const float read_var = static_cast<float>(options.noise_sigma * options.noise_sigma);
  const float shot_var = static_cast<float>(options.shot_noise * options.shot_noise);
  const bool noisy = read_var > 0.0f || shot_var > 0.0f;
  const float gain = static_cast<float>(options.gain);
  constexpr float kIrwinHallScale = 1.7320508f / 65536.0f;  // sqrt(3): unit variance
  const int w = frame->image.cols;
  ParallelFor(frame->image.rows, threads, [&](int r) {
    std::uint8_t* row = frame->image.ptr<std::uint8_t>(r);
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * w + c;
      const float signal = signal_scale * radiance[i];
      float v = signal;
      if (noisy) {
        const std::uint64_t hsh = Mix64(key + 0x9E3779B97F4A7C15ull * (i + 1));
        const float sum = static_cast<float>((hsh & 0xffff) + ((hsh >> 16) & 0xffff) +
                                             ((hsh >> 32) & 0xffff) + (hsh >> 48)) -
                          2.0f * 65535.0f;
        v += std::sqrt(read_var + shot_var * std::max(signal, 0.0f)) * sum * kIrwinHallScale;
      }
      v = std::clamp(gain * v + 0.5f, 0.0f, 255.0f);
      row[c] = static_cast<std::uint8_t>(v);
    }
  });
}

}  // namespace

RenderedFrame Renderer::Render(const factors::Camera& camera,
                               const std::function<factors::SE3d(double)>& world_from_cam_at,
                               double time) const {
  const int spp = options_.samples_per_pixel;
  const std::shared_ptr<CameraTable> table_ptr = impl_->Table(camera, spp);
  const CameraTable& table = *table_ptr;
  const int w = table.width;
  const int h = table.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;

  std::vector<float> radiance(n);
  std::vector<std::uint32_t> ids(n);
  RenderedFrame frame;
  frame.image.create(h, w, CV_8UC1);
  frame.dynamic_mask = cv::Mat::zeros(h, w, CV_8UC1);
  if (options_.depth) frame.depth = cv::Mat::zeros(h, w, CV_32FC1);

  // Renders the radiance at one instant into `out`; with `aux`, also depth and the mask.
  Scene scene;
  const InstantRenderer instant{table, scene, impl_->threads, spp, options_.adaptive, &ids};
  auto render_instant = [&](double t, const factors::SE3d& world_from_cam, float* out, bool aux) {
    impl_->BuildScene(world_, table, t, world_from_cam, &scene);
    instant.Render(out, &frame, aux, options_.depth);
  };

  const factors::SE3d pose_at_time = world_from_cam_at(time);
  if (!options_.motion_blur) {
    render_instant(time, pose_at_time, radiance.data(), true);
  } else {
    const int m = options_.motion_blur_subframes;
    std::vector<float> sub(n);
    std::fill(radiance.begin(), radiance.end(), 0.0f);
    for (int k = 0; k < m; ++k) {
      const double tk = time + options_.exposure_time * ((k + 0.5) / m - 0.5);
      const bool centre = (m % 2 == 1) && (2 * k + 1 == m);
      render_instant(tk, centre ? pose_at_time : world_from_cam_at(tk), sub.data(), centre);
      for (std::size_t i = 0; i < n; ++i) radiance[i] += sub[i];
    }
    const float inv_m = 1.0f / static_cast<float>(m);
    for (std::size_t i = 0; i < n; ++i) radiance[i] *= inv_m;
    if (m % 2 == 0) {  // depth and mask at mid-exposure
      render_instant(time, pose_at_time, sub.data(), true);
    }
  }
  ApplySensor(options_, radiance, time, pose_at_time, impl_->threads, &frame);
  return frame;
}

}  // namespace cairn::sim
