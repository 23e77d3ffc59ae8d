// cairn_bench_pose_graph: optimises every .g2o graph of a folder (SE(3) and SE(2)) and prints,
// per graph and start, the final cost, SE-Sync's objective, the published optimum where known and
// the gap. Information matrices that are not positive definite are repaired with
// --repair-information (default drop-cross, which leaves SE-Sync's objective unchanged; only the
// graphs that need it are touched) and the table says how many were.
//
//   cairn_bench_pose_graph --data DIR [--cost chordal|geodesic|both] [--strategy lm|dogleg]
//                          [--repair-information none|drop-cross|isotropic|nearest-pd] [--json]
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "benchmark_main.h"
#include "cairn/backend/g2o_io.h"
#include "cairn/backend/pose_graph_2d.h"
#include "cairn/backend/pose_graph_optimizer.h"

namespace {

using namespace cairn::backend;  // NOLINT: a benchmark driver

// SE-Sync paper (IJRR 2019), Tables 1-2: globally optimal objective values.
const std::map<std::string, double>& PublishedOptima() {
  static const std::map<std::string, double> optima = {
      {"sphere2500", 1.687e3}, {"torus3D", 2.423e4},   {"parking-garage", 1.263e0},
      {"grid3D", 8.432e4},     {"cubicle", 7.171e2},   {"rim", 5.461e3},
      {"manhattan", 6.432e3},  {"city10000", 6.386e2}, {"CSAIL", 3.170e1},
      {"intel", 5.235e1},      {"ais2klinik", 1.885e2}};
  return optima;
}

struct Row {
  std::string graph, init, cost, status, repair;
  int dimension = 3, vertices = 0, edges = 0, iterations = 0, repaired = 0;
  double final_cost = 0, objective = 0, optimum = 0, gap = 0, seconds = 0;
  bool has_optimum = false;
};

// One solve of `graph` (PoseGraph or PoseGraph2d) from `init` with `cost`, into `r`.
template <typename Graph>
void Solve(const Graph& graph, PoseGraphCost cost, PoseGraphInitialization init,
           const std::string& strategy, Row* r) {
  Graph g = graph;
  PoseGraphOptimizerOptions options;
  options.cost = cost;
  options.initialization = init;
  options.strategy = strategy == "lm" ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  options.max_iterations = 500;
  r->vertices = static_cast<int>(g.VertexIds().size());
  r->edges = static_cast<int>(g.edges.size());
  r->init = ToString(init);
  r->cost = ToString(cost);
  try {
    const PoseGraphSummary s = OptimizePoseGraph(options, &g);
    r->final_cost = s.final_cost;
    r->objective = SeSyncObjective(g, g.poses);
    r->iterations = s.iterations;
    r->seconds = s.initialization_seconds + s.solve_seconds;
    r->status = s.converged ? "converged" : "not converged";
  } catch (const std::exception& e) {
    r->status = std::string("failed: ") + e.what();
  }
  const auto it = PublishedOptima().find(r->graph);
  if (it != PublishedOptima().end()) {
    r->has_optimum = true;
    r->optimum = it->second;
    r->gap = (r->objective - r->optimum) / r->optimum;
  }
}

// Every cost and start of one graph.
template <typename Graph>
void SolveAll(const Graph& graph, const std::vector<PoseGraphCost>& costs,
              const std::string& strategy, const Row& base, std::vector<Row>* rows) {
  const bool has_vertices = graph.poses.size() == graph.VertexIds().size();
  for (const PoseGraphCost cost : costs) {
    std::vector<PoseGraphInitialization> inits = {PoseGraphInitialization::kChordal};
    if (has_vertices) inits.insert(inits.begin(), PoseGraphInitialization::kGiven);
    for (const PoseGraphInitialization init : inits) {
      Row r = base;
      Solve(graph, cost, init, strategy, &r);
      rows->push_back(r);
    }
  }
}

void PrintTable(const std::vector<Row>& rows) {
  std::printf("%-28s %2s %7s %7s %-8s %-9s %13s %13s %10s %9s %5s %8s %-16s %s\n", "graph", "D",
              "verts", "edges", "init", "cost", "final cost", "SE-Sync obj", "optimum", "gap",
              "iters", "time s", "info repaired", "status");
  for (const Row& r : rows) {
    if (r.vertices == 0) {
      std::printf("%-28s %s\n", r.graph.c_str(), r.status.c_str());
      continue;
    }
    char optimum[32] = "-", gap[32] = "-", repaired[48] = "-";
    if (r.has_optimum) {
      std::snprintf(optimum, sizeof(optimum), "%.4g", r.optimum);
      std::snprintf(gap, sizeof(gap), "%+.3f%%", 100.0 * r.gap);
    }
    if (r.repaired > 0) {
      std::snprintf(repaired, sizeof(repaired), "%d %s", r.repaired, r.repair.c_str());
    }
    std::printf("%-28s %2d %7d %7d %-8s %-9s %13.6g %13.6g %10s %9s %5d %8.3f %-16s %s\n",
                r.graph.c_str(), r.dimension, r.vertices, r.edges, r.init.c_str(), r.cost.c_str(),
                r.final_cost, r.objective, optimum, gap, r.iterations, r.seconds, repaired,
                r.status.c_str());
  }
}

void PrintJson(const std::vector<Row>& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (const Row& r : rows) {
    nlohmann::json j = {{"graph", r.graph},
                        {"status", r.status},
                        {"dimension", r.dimension},
                        {"vertices", r.vertices},
                        {"edges", r.edges},
                        {"initialization", r.init},
                        {"cost", r.cost},
                        {"final_cost", r.final_cost},
                        {"sesync_objective", r.objective},
                        {"iterations", r.iterations},
                        {"seconds", r.seconds},
                        {"information_repaired", r.repaired},
                        {"information_repair", r.repair}};
    if (r.has_optimum) {
      j["published_optimum"] = r.optimum;
      j["relative_gap"] = r.gap;
    }
    out.push_back(j);
  }
  std::printf("%s\n", out.dump(2).c_str());
}

int Run(int argc, char** argv) {
  CLI::App app{"Pose-graph benchmark over a folder of g2o files"};
  std::string data, cost_name = "chordal", strategy_name = "lm", repair_name = "drop-cross";
  bool json = false;
  app.add_option("--data", data, "folder of .g2o files")->required()->check(CLI::ExistingDirectory);
  app.add_option("--cost", cost_name, "chordal (SE-Sync objective), geodesic or both")
      ->check(CLI::IsMember({"chordal", "geodesic", "both"}));
  app.add_option("--strategy", strategy_name, "lm or dogleg")
      ->check(CLI::IsMember({"lm", "dogleg"}));
  app.add_option("--repair-information", repair_name,
                 "repair of information matrices that are not positive definite")
      ->check(CLI::IsMember({"none", "drop-cross", "isotropic", "nearest-pd"}))
      ->capture_default_str();
  app.add_flag("--json", json, "print JSON instead of a table");
  CLI11_PARSE(app, argc, argv);

  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(data)) {
    if (entry.path().extension() == ".g2o") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<PoseGraphCost> costs;
  if (cost_name != "geodesic") costs.push_back(PoseGraphCost::kChordal);
  if (cost_name != "chordal") costs.push_back(PoseGraphCost::kGeodesic);
  G2oReadOptions read;
  read.information_repair = InformationRepairFromString(repair_name);

  std::vector<Row> rows;
  for (const auto& file : files) {
    Row base;
    base.graph = file.stem().string();
    G2oGraph graph;
    try {
      graph = ReadG2oGraph(file.string(), read);
    } catch (const G2oError& e) {
      base.status = std::string("skipped: ") + e.what();
      rows.push_back(base);
      continue;
    }
    base.dimension = graph.dimension;
    base.repaired = graph.repaired;
    base.repair = ToString(graph.repair);
    if (graph.dimension == 2) {
      SolveAll(graph.graph_2d, costs, strategy_name, base, &rows);
    } else {
      SolveAll(graph.graph_3d, costs, strategy_name, base, &rows);
    }
  }
  if (json) {
    PrintJson(rows);
  } else {
    PrintTable(rows);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cairn::benchmarks::RunOrReport(Run, argc, argv); }
