#include "cairn/backend/g2o_io.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace cairn::backend {
namespace {

// D = diag(1, 1, 1, 1/2, 1/2, 1/2): information on [t; qvec] -> on [t; phi] is D I D.
Eigen::Matrix<double, 6, 1> QvecToPhiScale() {
  Eigen::Matrix<double, 6, 1> d;
  d << 1.0, 1.0, 1.0, 0.5, 0.5, 0.5;
  return d;
}

class LineParser {
 public:
  LineParser(const std::string& path, int line_number, const std::string& line)
      : path_(path), line_number_(line_number), in_(line) {}

  [[noreturn]] void Fail(const std::string& what) const {
    std::ostringstream msg;
    msg << path_ << ":" << line_number_ << ": " << what;
    throw G2oError(msg.str());
  }

  double Number(const char* field) {
    std::string token;
    if (!(in_ >> token)) Fail(std::string("missing value for ") + field);
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(token, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != token.size()) Fail(std::string("'") + token + "' is not a number (" + field + ")");
    if (!std::isfinite(value)) Fail(std::string("non-finite value for ") + field);
    return value;
  }

  int Id(const char* field) {
    const double v = Number(field);
    if (v != std::floor(v) || v < 0 || v > 2147483647.0) {
      Fail(std::string(field) + " must be a non-negative integer");
    }
    return static_cast<int>(v);
  }

  factors::SE3d Pose() {
    // Separate statements: the evaluation order of function arguments is unspecified.
    const double x = Number("x"), y = Number("y"), z = Number("z");
    const Eigen::Vector3d t(x, y, z);
    const double qx = Number("qx"), qy = Number("qy"), qz = Number("qz"), qw = Number("qw");
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    const double n = q.norm();
    if (std::abs(n - 1.0) > 1e-3) {
      std::ostringstream msg;
      msg << "quaternion norm " << n << " is not 1";
      Fail(msg.str());
    }
    return {q, t};
  }

  void ExpectEnd() {
    std::string extra;
    if (in_ >> extra) Fail("unexpected extra value '" + extra + "'");
  }

 private:
  const std::string& path_;
  int line_number_;
  std::istringstream in_;
};

}  // namespace

PoseGraph ReadG2o(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw G2oError(path + ": cannot open g2o file");
  PoseGraph graph;
  const Eigen::Matrix<double, 6, 1> d = QvecToPhiScale();
  std::string line;
  int line_number = 0;
  while (std::getline(file, line)) {
    ++line_number;
    std::istringstream head(line);
    std::string tag;
    if (!(head >> tag) || tag[0] == '#') continue;
    const std::string rest = line.substr(line.find(tag) + tag.size());
    LineParser p(path, line_number, rest);
    if (tag == "VERTEX_SE3:QUAT") {
      const int id = p.Id("vertex id");
      const factors::SE3d pose = p.Pose();
      p.ExpectEnd();
      if (!graph.poses.emplace(id, pose).second) {
        p.Fail("duplicate vertex id " + std::to_string(id));
      }
    } else if (tag == "EDGE_SE3:QUAT") {
      PoseGraphEdge e;
      e.from = p.Id("from id");
      e.to = p.Id("to id");
      if (e.from == e.to) p.Fail("edge from a vertex to itself");
      e.from_T_to = p.Pose();
      Matrix6d info;
      for (int r = 0; r < 6; ++r) {
        for (int c = r; c < 6; ++c) {
          info(r, c) = info(c, r) = p.Number("information entry");
        }
      }
      p.ExpectEnd();
      e.information = d.asDiagonal() * info * d.asDiagonal();
      graph.edges.push_back(e);
    } else if (tag == "VERTEX_SE2" || tag == "EDGE_SE2") {
      p.Fail("2D tag " + tag + ": Cairn reads SE(3) graphs (VERTEX_SE3:QUAT, EDGE_SE3:QUAT)");
    } else if (tag.rfind("FIX", 0) == 0 || tag.rfind("PARAMS", 0) == 0) {
      continue;
    } else {
      p.Fail("unknown tag '" + tag + "'");
    }
  }
  if (!graph.poses.empty()) {
    for (size_t k = 0; k < graph.edges.size(); ++k) {
      const PoseGraphEdge& e = graph.edges[k];
      if (graph.poses.count(e.from) == 0 || graph.poses.count(e.to) == 0) {
        throw G2oError(path + ": edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) +
                       " refers to a vertex that has no VERTEX_SE3:QUAT line");
      }
    }
  }
  return graph;
}

void WriteG2o(const std::string& path, const PoseGraph& graph) {
  std::ofstream file(path);
  if (!file) throw G2oError(path + ": cannot open for writing");
  file << std::setprecision(17);
  auto write_pose = [&file](const factors::SE3d& T) {
    const Eigen::Quaterniond& q = T.rotation().quaternion();
    const Eigen::Vector3d& t = T.translation();
    file << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z()
         << ' ' << q.w();
  };
  for (const auto& [id, pose] : graph.poses) {
    file << "VERTEX_SE3:QUAT " << id << ' ';
    write_pose(pose);
    file << '\n';
  }
  const Eigen::Matrix<double, 6, 1> d_inv = QvecToPhiScale().cwiseInverse();
  for (const PoseGraphEdge& e : graph.edges) {
    file << "EDGE_SE3:QUAT " << e.from << ' ' << e.to << ' ';
    write_pose(e.from_T_to);
    const Matrix6d info = d_inv.asDiagonal() * e.information * d_inv.asDiagonal();
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c) file << ' ' << info(r, c);
    }
    file << '\n';
  }
  if (!file) throw G2oError(path + ": write failed");
}

}  // namespace cairn::backend
