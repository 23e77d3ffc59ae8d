#include "cairn/backend/g2o_io.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "cairn/core/enum_names.h"

namespace cairn::backend {
namespace {

// D = diag(1, 1, 1, 1/2, 1/2, 1/2): information on [t; qvec] -> on [t; phi] is D I D.
Eigen::Matrix<double, 6, 1> QvecToPhiScale() {
  Eigen::Matrix<double, 6, 1> d;
  d << 1.0, 1.0, 1.0, 0.5, 0.5, 0.5;
  return d;
}

// Larger values make the squared, weighted residuals overflow (1e50^2 x 1e50 < 1.8e308).
constexpr double kMaxMagnitude = 1e50;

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
    } catch (const std::out_of_range&) {
      Fail(std::string("'") + token + "' is out of the range of a double (" + field + ")");
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != token.size()) Fail(std::string("'") + token + "' is not a number (" + field + ")");
    if (!std::isfinite(value)) Fail(std::string("non-finite value for ") + field);
    if (std::abs(value) > kMaxMagnitude) {
      Fail(std::string("'") + token + "' is too large for " + field + " (|value| > 1e50: the " +
           "cost would overflow)");
    }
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

  factors::SE2d Pose2() {
    const double x = Number("x"), y = Number("y"), theta = Number("theta");
    return {x, y, theta};
  }

  template <int N>
  Eigen::Matrix<double, N, N> UpperTriangle() {
    Eigen::Matrix<double, N, N> info;
    for (int r = 0; r < N; ++r) {
      for (int c = r; c < N; ++c) info(r, c) = info(c, r) = Number("information entry");
    }
    return info;
  }

  bool AtEnd() {
    in_ >> std::ws;
    return in_.eof();
  }

  void ExpectEnd() {
    std::string extra;
    if (in_ >> extra) Fail("unexpected extra value '" + extra + "'");
  }

  int line_number() const { return line_number_; }

 private:
  const std::string& path_;
  int line_number_;
  std::istringstream in_;
};

template <int N>
bool IsPositiveDefiniteFixed(const Eigen::Matrix<double, N, N>& m) {
  return m.allFinite() && Eigen::LLT<Eigen::Matrix<double, N, N>>(m).info() == Eigen::Success;
}

// The repair policies on an N x N matrix whose first kT rows are translation.
template <int N, int kT>
Eigen::Matrix<double, N, N> Repair(const Eigen::Matrix<double, N, N>& info,
                                   const G2oReadOptions& options) {
  using Matrix = Eigen::Matrix<double, N, N>;
  constexpr int kR = N - kT;
  if (IsPositiveDefiniteFixed<N>(info)) return info;
  const InformationRepair policy = options.information_repair;
  if (policy == InformationRepair::kNone) {
    throw std::invalid_argument("information matrix is not positive definite");
  }
  const Eigen::Matrix<double, kT, kT> tt = info.template topLeftCorner<kT, kT>();
  const Eigen::Matrix<double, kR, kR> rr = info.template bottomRightCorner<kR, kR>();
  if (policy == InformationRepair::kNearestPositiveDefinite) {
    const Eigen::SelfAdjointEigenSolver<Matrix> eig(info);
    const double max_eigenvalue = eig.eigenvalues().maxCoeff();
    if (!(max_eigenvalue > 0.0)) {
      throw std::invalid_argument(
          "information matrix has no positive eigenvalue: nearest-pd cannot repair it");
    }
    const auto clipped =
        eig.eigenvalues().cwiseMax(options.min_eigenvalue_ratio * max_eigenvalue).eval();
    Matrix out = eig.eigenvectors() * clipped.asDiagonal() * eig.eigenvectors().transpose();
    return 0.5 * (out + out.transpose());
  }
  const char* block = !IsPositiveDefiniteFixed<kT>(tt)   ? "translation"
                      : !IsPositiveDefiniteFixed<kR>(rr) ? "rotation"
                                                         : nullptr;
  if (block != nullptr) {
    throw std::invalid_argument(std::string("the ") + block +
                                " block of the information matrix is not positive definite: " +
                                ToString(policy) + " cannot repair it (nearest-pd can)");
  }
  Matrix out = Matrix::Zero();
  if (policy == InformationRepair::kDropCrossBlocks) {
    out.template topLeftCorner<kT, kT>() = tt;
    out.template bottomRightCorner<kR, kR>() = rr;
  } else {
    out.template topLeftCorner<kT, kT>().diagonal().setConstant(kT / tt.inverse().trace());
    // 2D: kappa = I33 itself; 3D: 3 / tr(I_rr^-1) (the same formula as the translation's).
    out.template bottomRightCorner<kR, kR>().diagonal().setConstant(kR / rr.inverse().trace());
  }
  return out;
}

// Reads one file line by line into a G2oGraph.
class Reader {
 public:
  Reader(const std::string& path, const G2oReadOptions& options, int only_dimension,
         bool check_positive_definite)
      : path_(path),
        options_(options),
        only_dimension_(only_dimension),
        check_pd_(check_positive_definite) {
    out_.repair = options.information_repair;
  }

  G2oGraph Read() {
    std::error_code ec;
    if (std::filesystem::is_directory(path_, ec)) {
      throw G2oError(path_ + ": is a directory, not a g2o file");
    }
    std::ifstream file(path_);
    if (!file) throw G2oError(path_ + ": cannot open g2o file");
    std::string line;
    int line_number = 0;
    while (std::getline(file, line)) {
      ++line_number;
      std::istringstream head(line);
      std::string tag;
      if (!(head >> tag) || tag[0] == '#') continue;
      LineParser p(path_, line_number, line.substr(line.find(tag) + tag.size()));
      ReadLine(tag, &p);
    }
    Finish();
    return std::move(out_);
  }

 private:
  void ReadLine(const std::string& tag, LineParser* p) {
    const bool is3 = tag == "VERTEX_SE3:QUAT" || tag == "EDGE_SE3:QUAT";
    const bool is2 = tag == "VERTEX_SE2" || tag == "EDGE_SE2";
    if (is2 || is3) SetDimension(is2 ? 2 : 3, tag, p);
    if (tag == "VERTEX_SE3:QUAT") {
      const int id = p->Id("vertex id");
      const factors::SE3d pose = p->Pose();
      p->ExpectEnd();
      if (!out_.graph_3d.poses.emplace(id, pose).second) DuplicateVertex(id, p);
    } else if (tag == "VERTEX_SE2") {
      const int id = p->Id("vertex id");
      const factors::SE2d pose = p->Pose2();
      p->ExpectEnd();
      if (!out_.graph_2d.poses.emplace(id, pose).second) DuplicateVertex(id, p);
    } else if (tag == "EDGE_SE3:QUAT") {
      ReadEdge3(p);
    } else if (tag == "EDGE_SE2") {
      ReadEdge2(p);
    } else if (tag == "FIX") {
      do {
        fixed_.emplace_back(p->Id("fixed vertex id"), p->line_number());
      } while (!p->AtEnd());
    } else if (tag.rfind("PARAMS", 0) != 0) {
      p->Fail("unknown tag '" + tag + "'");
    }
  }

  void SetDimension(int dimension, const std::string& tag, LineParser* p) {
    if (only_dimension_ != 0 && dimension != only_dimension_) {
      p->Fail("2D tag " + tag +
              ": ReadG2o reads SE(3) graphs (VERTEX_SE3:QUAT, EDGE_SE3:QUAT); ReadG2oGraph "
              "reads SE(2) graphs too");
    }
    if (dimension_line_ == 0) {
      out_.dimension = dimension;
      dimension_line_ = p->line_number();
    } else if (dimension != out_.dimension) {
      p->Fail(tag + " in a " + std::to_string(out_.dimension) + "D graph (line " +
              std::to_string(dimension_line_) + "): a file holds one kind of graph");
    }
  }

  [[noreturn]] static void DuplicateVertex(int id, LineParser* p) {
    p->Fail("duplicate vertex id " + std::to_string(id));
  }

  void EdgeIds(LineParser* p, int* from, int* to) {
    *from = p->Id("from id");
    *to = p->Id("to id");
    if (*from == *to) p->Fail("edge from a vertex to itself");
  }

  // Counts, repairs or records a matrix that is not positive definite.
  template <int N>
  Eigen::Matrix<double, N, N> CheckInformation(const Eigen::Matrix<double, N, N>& info, int from,
                                               int to, LineParser* p) {
    if (IsPositiveDefiniteFixed<N>(info)) return info;
    ++out_.not_positive_definite;
    if (options_.information_repair == InformationRepair::kNone) {
      if (first_bad_line_ == 0) {
        first_bad_line_ = p->line_number();
        first_bad_edge_ = std::to_string(from) + " -> " + std::to_string(to);
      }
      return info;
    }
    try {
      ++out_.repaired;
      return RepairInformation(info, options_);
    } catch (const std::invalid_argument& e) {
      p->Fail(e.what());
    }
  }

  void ReadEdge3(LineParser* p) {
    PoseGraphEdge e;
    EdgeIds(p, &e.from, &e.to);
    e.from_T_to = p->Pose();
    Matrix6d info = p->UpperTriangle<6>();
    p->ExpectEnd();
    info = CheckInformation<6>(info, e.from, e.to, p);
    const Eigen::Matrix<double, 6, 1> d = QvecToPhiScale();
    e.information = d.asDiagonal() * info * d.asDiagonal();
    out_.graph_3d.edges.push_back(e);
  }

  void ReadEdge2(LineParser* p) {
    PoseGraph2dEdge e;
    EdgeIds(p, &e.from, &e.to);
    e.from_T_to = p->Pose2();
    const Eigen::Matrix3d info = p->UpperTriangle<3>();
    p->ExpectEnd();
    e.information = CheckInformation<3>(info, e.from, e.to, p);
    out_.graph_2d.edges.push_back(e);
  }

  template <typename Graph>
  void CheckVertices(const Graph& graph, const char* vertex_tag) {
    if (graph.poses.empty()) return;
    for (const auto& e : graph.edges) {
      if (graph.poses.count(e.from) == 0 || graph.poses.count(e.to) == 0) {
        throw G2oError(path_ + ": edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) +
                       " refers to a vertex that has no " + vertex_tag + " line");
      }
    }
  }

  void Finish() {
    if (out_.dimension == 2) {
      CheckVertices(out_.graph_2d, "VERTEX_SE2");
    } else {
      CheckVertices(out_.graph_3d, "VERTEX_SE3:QUAT");
    }
    std::set<int> known;
    if (out_.dimension == 2) {
      for (int id : out_.graph_2d.VertexIds()) known.insert(id);
    } else {
      for (int id : out_.graph_3d.VertexIds()) known.insert(id);
    }
    for (const auto& [id, line] : fixed_) {
      if (known.count(id) == 0) {
        throw G2oError(path_ + ":" + std::to_string(line) + ": FIX names vertex " +
                       std::to_string(id) + ", which no vertex or edge line mentions");
      }
      if (out_.dimension == 2) out_.graph_2d.fixed.insert(id);
    }
    if (check_pd_ && first_bad_line_ > 0) {
      throw G2oError(path_ + ":" + std::to_string(first_bad_line_) +
                     ": information matrix of edge " + first_bad_edge_ +
                     " is not positive definite (" + std::to_string(out_.not_positive_definite) +
                     " of " + std::to_string(out_.num_edges()) +
                     " edges); choose a repair policy: drop-cross, isotropic or nearest-pd");
    }
  }

  const std::string& path_;
  const G2oReadOptions& options_;
  const int only_dimension_;  // 0: any
  const bool check_pd_;
  G2oGraph out_;
  int dimension_line_ = 0;
  int first_bad_line_ = 0;
  std::string first_bad_edge_;
  std::vector<std::pair<int, int>> fixed_;  // (id, line)
};

constexpr core::EnumNames<InformationRepair, 4> kRepairNames(
    "information repair", {{{InformationRepair::kNone, "none"},
                            {InformationRepair::kDropCrossBlocks, "drop-cross"},
                            {InformationRepair::kIsotropic, "isotropic"},
                            {InformationRepair::kNearestPositiveDefinite, "nearest-pd"}}});

template <int N>
void WriteUpperTriangle(std::ofstream& file, const Eigen::Matrix<double, N, N>& info) {
  for (int r = 0; r < N; ++r) {
    for (int c = r; c < N; ++c) file << ' ' << info(r, c);
  }
}

}  // namespace

const char* ToString(InformationRepair repair) { return kRepairNames.ToString(repair); }

InformationRepair InformationRepairFromString(const std::string& name) {
  return kRepairNames.FromString(name);
}

void G2oReadOptions::Check() const {
  if (!(min_eigenvalue_ratio > 0.0 && min_eigenvalue_ratio < 1.0)) {
    throw std::invalid_argument("G2oReadOptions.min_eigenvalue_ratio must be in (0, 1), got " +
                                std::to_string(min_eigenvalue_ratio));
  }
}

int G2oGraph::num_edges() const {
  return static_cast<int>(dimension == 2 ? graph_2d.edges.size() : graph_3d.edges.size());
}

bool IsPositiveDefinite(const Eigen::MatrixXd& information) {
  return information.rows() == information.cols() && information.allFinite() &&
         Eigen::LLT<Eigen::MatrixXd>(information).info() == Eigen::Success;
}

Matrix6d RepairInformation(const Matrix6d& information, const G2oReadOptions& options) {
  options.Check();
  return Repair<6, 3>(information, options);
}

Eigen::Matrix3d RepairInformation(const Eigen::Matrix3d& information,
                                  const G2oReadOptions& options) {
  options.Check();
  return Repair<3, 2>(information, options);
}

G2oGraph ReadG2oGraph(const std::string& path, const G2oReadOptions& options) {
  options.Check();
  return Reader(path, options, 0, true).Read();
}

PoseGraph ReadG2o(const std::string& path) {
  const G2oReadOptions options;
  return Reader(path, options, 3, false).Read().graph_3d;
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
    WriteUpperTriangle<6>(file, d_inv.asDiagonal() * e.information * d_inv.asDiagonal());
    file << '\n';
  }
  if (!file) throw G2oError(path + ": write failed");
}

void WriteG2o(const std::string& path, const PoseGraph2d& graph) {
  std::ofstream file(path);
  if (!file) throw G2oError(path + ": cannot open for writing");
  file << std::setprecision(17);
  for (const auto& [id, T] : graph.poses) {
    file << "VERTEX_SE2 " << id << ' ' << T.translation.x() << ' ' << T.translation.y() << ' '
         << T.angle << '\n';
  }
  for (int id : graph.fixed) file << "FIX " << id << '\n';
  for (const PoseGraph2dEdge& e : graph.edges) {
    const factors::SE2d& Z = e.from_T_to;
    file << "EDGE_SE2 " << e.from << ' ' << e.to << ' ' << Z.translation.x() << ' '
         << Z.translation.y() << ' ' << Z.angle;
    WriteUpperTriangle<3>(file, e.information);
    file << '\n';
  }
  if (!file) throw G2oError(path + ": write failed");
}

}  // namespace cairn::backend
