// World YAML reading and writing (format in docs/sim.md).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>

#include "cairn/core/strings.h"
#include "cairn/sim/world.h"

namespace cairn::sim {
namespace {

class Parser {
 public:
  Parser(std::string source, std::string base_dir)
      : source_(std::move(source)), base_dir_(std::move(base_dir)) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key,
                         const std::string& message) const {
    std::ostringstream os;
    os << source_;
    if (node.IsDefined() && !node.Mark().is_null()) {
      os << ":" << node.Mark().line + 1 << ":" << node.Mark().column + 1;
    }
    os << ": " << key << ": " << message;
    throw std::runtime_error(os.str());
  }

  void CheckKeys(const YAML::Node& node, const std::string& key,
                 const std::set<std::string>& allowed) const {
    if (!node.IsMap()) Fail(node, key, "expected a map");
    for (const auto& kv : node) {
      const std::string name = kv.first.as<std::string>();
      if (allowed.count(name) == 0) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(kv.first, core::StrCat(key, ".", name), "unknown key (allowed: " + list + ")");
      }
    }
  }

  double Number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(node, key, "expected a number");
    try {
      const double v = node.as<double>();
      if (!std::isfinite(v)) Fail(node, key, "expected a finite number");
      return v;
    } catch (const YAML::Exception&) {
      Fail(node, key, "expected a number, got '" + node.Scalar() + "'");
    }
  }

  std::uint64_t Unsigned(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(node, key, "expected a non-negative integer");
    try {
      return node.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      Fail(node, key, "expected a non-negative integer, got '" + node.Scalar() + "'");
    }
  }

  int Int(const YAML::Node& node, const std::string& key) const {
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      Fail(node, key, "expected an integer");
    }
  }

  bool Bool(const YAML::Node& node, const std::string& key) const {
    try {
      return node.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(node, key, "expected true or false");
    }
  }

  std::string String(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(node, key, "expected a string");
    return node.Scalar();
  }

  Eigen::VectorXd Vector(const YAML::Node& node, const std::string& key, int size) const {
    if (!node.IsSequence() || static_cast<int>(node.size()) != size) {
      Fail(node, key, "expected a sequence of " + std::to_string(size) + " numbers");
    }
    Eigen::VectorXd v(size);
    for (int i = 0; i < size; ++i) v[i] = Number(node[i], key + "[" + std::to_string(i) + "]");
    return v;
  }

  factors::SE3d Pose(const YAML::Node& node, const std::string& key) const {
    if (!node.IsDefined() || node.IsNull()) return factors::SE3d();
    CheckKeys(node, key, {"translation", "rotation", "rpy_deg"});
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    if (node["translation"]) t = Vector(node["translation"], key + ".translation", 3);
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (node["rotation"] && node["rpy_deg"]) {
      Fail(node, key, "give either rotation or rpy_deg, not both");
    }
    if (node["rotation"]) {
      const Eigen::VectorXd v = Vector(node["rotation"], key + ".rotation", 4);
      q = Eigen::Quaterniond(v[3], v[0], v[1], v[2]);
      if (!(q.norm() > 1e-9)) Fail(node["rotation"], key + ".rotation", "zero quaternion");
      q.normalize();
    }
    if (node["rpy_deg"]) {
      const Eigen::VectorXd v = Vector(node["rpy_deg"], key + ".rpy_deg", 3) * (M_PI / 180.0);
      q = Eigen::AngleAxisd(v[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(v[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(v[0], Eigen::Vector3d::UnitX());
    }
    return factors::SE3d(q, t);
  }

  Texture ParseTexture(const YAML::Node& node, const std::string& key) const {
    CheckKeys(node, key, {"pattern", "seed", "scale", "resolution", "value", "contrast", "image"});
    Texture t;
    if (node["pattern"]) {
      try {
        t.pattern = TexturePatternFromString(String(node["pattern"], key + ".pattern"));
      } catch (const std::invalid_argument& e) {
        Fail(node["pattern"], key + ".pattern", e.what());
      }
    }
    if (node["seed"]) t.seed = Unsigned(node["seed"], key + ".seed");
    if (node["scale"]) t.scale = Number(node["scale"], key + ".scale");
    if (node["resolution"]) t.resolution = Number(node["resolution"], key + ".resolution");
    if (node["value"]) t.value = Number(node["value"], key + ".value");
    if (node["contrast"]) t.contrast = Number(node["contrast"], key + ".contrast");
    if (node["image"]) {
      t.image = String(node["image"], key + ".image");
      if (!base_dir_.empty() && std::filesystem::path(t.image).is_relative()) {
        t.image = (std::filesystem::path(base_dir_) / t.image).string();
      }
    }
    try {
      t.Check(key);
    } catch (const std::invalid_argument& e) {
      Fail(node, key, e.what());
    }
    return t;
  }

  // size, pose, texture | faces.
  Box ParseBox(const YAML::Node& node, const std::string& key,
               const std::set<std::string>& extra_keys) const {
    std::set<std::string> keys = {"pose", "size", "texture", "faces"};
    keys.insert(extra_keys.begin(), extra_keys.end());
    CheckKeys(node, key, keys);
    Box box;
    box.world_from_object = Pose(node["pose"], key + ".pose");
    if (!node["size"]) Fail(node, key + ".size", "missing");
    box.size = Vector(node["size"], key + ".size", 3);
    if (!(box.size.minCoeff() > 0.0)) Fail(node["size"], key + ".size", "must be positive");
    if (node["texture"] && node["faces"]) Fail(node, key, "give either texture or faces, not both");
    if (node["faces"]) {
      const YAML::Node faces = node["faces"];
      if (!faces.IsSequence() || faces.size() != 6) {
        Fail(faces, key + ".faces", "expected a sequence of 6 textures (-x, +x, -y, +y, -z, +z)");
      }
      for (int f = 0; f < 6; ++f) {
        box.face_textures[f] = ParseTexture(faces[f], key + ".faces[" + std::to_string(f) + "]");
      }
    } else if (node["texture"]) {
      box.SetAllFaces(ParseTexture(node["texture"], key + ".texture"));
    } else {
      box.SetAllFaces(Texture());
    }
    return box;
  }

  ObjectPath ParsePath(const YAML::Node& node, const std::string& key) const {
    if (!node.IsDefined()) Fail(node, key, "missing");
    CheckKeys(node, key,
              {"type", "pose", "waypoints", "ping_pong", "centre", "radius", "angular_velocity",
               "phase"});
    ObjectPath path;
    if (!node["type"]) Fail(node, key + ".type", "missing (static, waypoints or circle)");
    try {
      path.type = ObjectPathTypeFromString(String(node["type"], key + ".type"));
    } catch (const std::invalid_argument& e) {
      Fail(node["type"], key + ".type", e.what());
    }
    switch (path.type) {
      case ObjectPath::Type::kStatic:
        path.pose = Pose(node["pose"], key + ".pose");
        break;
      case ObjectPath::Type::kWaypoints: {
        const YAML::Node wps = node["waypoints"];
        if (!wps || !wps.IsSequence() || wps.size() == 0) {
          Fail(wps ? wps : node, key + ".waypoints", "expected a non-empty sequence");
        }
        for (std::size_t i = 0; i < wps.size(); ++i) {
          const std::string k = key + ".waypoints[" + std::to_string(i) + "]";
          CheckKeys(wps[i], k, {"t", "translation", "rotation", "rpy_deg"});
          if (!wps[i]["t"]) Fail(wps[i], k + ".t", "missing");
          path.times.push_back(Number(wps[i]["t"], k + ".t"));
          if (i > 0 && !(path.times[i] > path.times[i - 1])) {
            Fail(wps[i]["t"], k + ".t", "times must increase");
          }
          YAML::Node pose;
          for (const char* name : {"translation", "rotation", "rpy_deg"}) {
            if (wps[i][name]) pose[name] = wps[i][name];
          }
          path.poses.push_back(Pose(pose, k));
        }
        if (node["ping_pong"]) path.ping_pong = Bool(node["ping_pong"], key + ".ping_pong");
        break;
      }
      case ObjectPath::Type::kCircle:
        if (node["centre"]) path.centre = Vector(node["centre"], key + ".centre", 3);
        if (node["radius"]) path.radius = Number(node["radius"], key + ".radius");
        if (node["angular_velocity"]) {
          path.angular_velocity = Number(node["angular_velocity"], key + ".angular_velocity");
        }
        if (node["phase"]) path.phase = Number(node["phase"], key + ".phase");
        break;
    }
    try {
      path.Check(key);
    } catch (const std::invalid_argument& e) {
      Fail(node, key, e.what());
    }
    return path;
  }

  World ParseWorld(const YAML::Node& root) const {
    if (!root.IsMap()) Fail(root, "world", "expected a map at the top level");
    CheckKeys(root, "world",
              {"ambient", "background", "lights", "planes", "boxes", "moving_objects"});
    World world;
    if (root["ambient"]) world.ambient = Number(root["ambient"], "ambient");
    if (root["background"]) world.background = Number(root["background"], "background");
    auto sequence = [&](const char* name) {
      const YAML::Node node = root[name];
      if (node && !node.IsSequence() && !node.IsNull()) Fail(node, name, "expected a sequence");
      return node;
    };
    if (const YAML::Node lights = sequence("lights"); lights && lights.IsSequence()) {
      for (std::size_t i = 0; i < lights.size(); ++i) {
        const std::string k = "lights[" + std::to_string(i) + "]";
        CheckKeys(lights[i], k, {"position", "intensity"});
        Light light;
        if (!lights[i]["position"]) Fail(lights[i], k + ".position", "missing");
        light.position = Vector(lights[i]["position"], k + ".position", 3);
        if (lights[i]["intensity"])
          light.intensity = Number(lights[i]["intensity"], k + ".intensity");
        world.lights.push_back(light);
      }
    }
    if (const YAML::Node planes = sequence("planes"); planes && planes.IsSequence()) {
      for (std::size_t i = 0; i < planes.size(); ++i) {
        const std::string k = "planes[" + std::to_string(i) + "]";
        CheckKeys(planes[i], k, {"pose", "size", "texture"});
        Plane plane;
        plane.world_from_object = Pose(planes[i]["pose"], k + ".pose");
        if (!planes[i]["size"]) Fail(planes[i], k + ".size", "missing");
        plane.size = Vector(planes[i]["size"], k + ".size", 2);
        if (!(plane.size.minCoeff() > 0.0))
          Fail(planes[i]["size"], k + ".size", "must be positive");
        if (planes[i]["texture"])
          plane.texture = ParseTexture(planes[i]["texture"], k + ".texture");
        world.planes.push_back(plane);
      }
    }
    if (const YAML::Node boxes = sequence("boxes"); boxes && boxes.IsSequence()) {
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        world.boxes.push_back(ParseBox(boxes[i], "boxes[" + std::to_string(i) + "]", {}));
      }
    }
    if (const YAML::Node objects = sequence("moving_objects"); objects && objects.IsSequence()) {
      for (std::size_t i = 0; i < objects.size(); ++i) {
        const std::string k = "moving_objects[" + std::to_string(i) + "]";
        MovingObject object;
        object.box = ParseBox(objects[i], k, {"path"});
        object.path = ParsePath(objects[i]["path"], k + ".path");
        world.moving_objects.push_back(object);
      }
    }
    try {
      world.Check();
    } catch (const std::invalid_argument& e) {
      Fail(root, "world", e.what());
    }
    return world;
  }

 private:
  std::string source_;
  std::string base_dir_;
};

void EmitVector(YAML::Emitter& out, const Eigen::VectorXd& v) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < v.size(); ++i) out << v[i];
  out << YAML::EndSeq;
}

void EmitPoseFields(YAML::Emitter& out, const factors::SE3d& pose) {
  out << YAML::Key << "translation" << YAML::Value;
  EmitVector(out, pose.translation());
  const Eigen::Quaterniond& q = pose.rotation().quaternion();
  out << YAML::Key << "rotation" << YAML::Value;
  EmitVector(out, Eigen::Vector4d(q.x(), q.y(), q.z(), q.w()));
}

void EmitPose(YAML::Emitter& out, const factors::SE3d& pose) {
  out << YAML::Key << "pose" << YAML::Value << YAML::Flow << YAML::BeginMap;
  EmitPoseFields(out, pose);
  out << YAML::EndMap;
}

void EmitTexture(YAML::Emitter& out, const Texture& t) {
  out << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "pattern" << YAML::Value << TexturePatternToString(t.pattern);
  out << YAML::Key << "seed" << YAML::Value << t.seed;
  out << YAML::Key << "scale" << YAML::Value << t.scale;
  out << YAML::Key << "resolution" << YAML::Value << t.resolution;
  out << YAML::Key << "value" << YAML::Value << t.value;
  out << YAML::Key << "contrast" << YAML::Value << t.contrast;
  if (!t.image.empty()) out << YAML::Key << "image" << YAML::Value << t.image;
  out << YAML::EndMap;
}

void EmitBoxFields(YAML::Emitter& out, const Box& box) {
  EmitPose(out, box.world_from_object);
  out << YAML::Key << "size" << YAML::Value;
  EmitVector(out, box.size);
  out << YAML::Key << "faces" << YAML::Value << YAML::BeginSeq;
  for (const Texture& t : box.face_textures) EmitTexture(out, t);
  out << YAML::EndSeq;
}

}  // namespace

World ParseWorldYaml(const std::string& text, const std::string& source_name,
                     const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(source_name + ":" + std::to_string(e.mark.line + 1) + ":" +
                             std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
  return Parser(source_name, base_dir).ParseWorld(root);
}

World LoadWorldYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open world file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  return ParseWorldYaml(text.str(), path, std::filesystem::path(path).parent_path().string());
}

std::string WorldToYaml(const World& world) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "ambient" << YAML::Value << world.ambient;
  out << YAML::Key << "background" << YAML::Value << world.background;
  out << YAML::Key << "lights" << YAML::Value << YAML::BeginSeq;
  for (const Light& light : world.lights) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "position" << YAML::Value;
    EmitVector(out, light.position);
    out << YAML::Key << "intensity" << YAML::Value << light.intensity << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "planes" << YAML::Value << YAML::BeginSeq;
  for (const Plane& plane : world.planes) {
    out << YAML::BeginMap;
    EmitPose(out, plane.world_from_object);
    out << YAML::Key << "size" << YAML::Value;
    EmitVector(out, plane.size);
    out << YAML::Key << "texture" << YAML::Value;
    EmitTexture(out, plane.texture);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "boxes" << YAML::Value << YAML::BeginSeq;
  for (const Box& box : world.boxes) {
    out << YAML::BeginMap;
    EmitBoxFields(out, box);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "moving_objects" << YAML::Value << YAML::BeginSeq;
  for (const MovingObject& object : world.moving_objects) {
    out << YAML::BeginMap;
    EmitBoxFields(out, object.box);
    const ObjectPath& path = object.path;
    out << YAML::Key << "path" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "type" << YAML::Value << ObjectPathTypeToString(path.type);
    switch (path.type) {
      case ObjectPath::Type::kStatic:
        EmitPose(out, path.pose);
        break;
      case ObjectPath::Type::kWaypoints:
        out << YAML::Key << "ping_pong" << YAML::Value << path.ping_pong;
        out << YAML::Key << "waypoints" << YAML::Value << YAML::BeginSeq;
        for (std::size_t i = 0; i < path.times.size(); ++i) {
          out << YAML::Flow << YAML::BeginMap << YAML::Key << "t" << YAML::Value << path.times[i];
          EmitPoseFields(out, path.poses[i]);
          out << YAML::EndMap;
        }
        out << YAML::EndSeq;
        break;
      case ObjectPath::Type::kCircle:
        out << YAML::Key << "centre" << YAML::Value;
        EmitVector(out, path.centre);
        out << YAML::Key << "radius" << YAML::Value << path.radius;
        out << YAML::Key << "angular_velocity" << YAML::Value << path.angular_velocity;
        out << YAML::Key << "phase" << YAML::Value << path.phase;
        break;
    }
    out << YAML::EndMap;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("WorldToYaml: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

void SaveWorldYaml(const World& world, const std::string& path) {
  std::ofstream file(path);
  if (!file) throw std::runtime_error("cannot write world file '" + path + "'");
  file << WorldToYaml(world);
  if (!file) throw std::runtime_error("error writing world file '" + path + "'");
}

}  // namespace cairn::sim
