// cairn_bench_pose_graph: optimises every 3D .g2o graph of a folder and prints, per graph and
// start, the final cost, SE-Sync's objective, the published optimum where known and the gap.
//
//   cairn_bench_pose_graph --data DIR [--cost chordal|geodesic|both] [--strategy lm|dogleg]
//                          [--json]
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
#include "cairn/backend/pose_graph_optimizer.h"

namespace {

using namespace cairn::backend;  // NOLINT: a benchmark driver

// SE-Sync paper (IJRR 2019), Tables 1-2: globally optimal objective values.
const std::map<std::string, double>& PublishedOptima() {
  static const std::map<std::string, double> optima = {
      {"sphere2500", 1.687e3}, {"torus3D", 2.423e4}, {"parking-garage", 1.263e0},
      {"grid3D", 8.432e4},     {"cubicle", 7.171e2}, {"rim", 5.461e3}};
  return optima;
}

struct Row {
  std::string graph, init, cost, status;
  int vertices = 0, edges = 0, iterations = 0;
  double final_cost = 0, objective = 0, optimum = 0, gap = 0, seconds = 0;
  bool has_optimum = false;
};

int Run(int argc, char** argv) {
  CLI::App app{"Pose-graph benchmark over a folder of g2o files"};
  std::string data, cost_name = "chordal", strategy_name = "lm";
  bool json = false;
  app.add_option("--data", data, "folder of .g2o files")->required()->check(CLI::ExistingDirectory);
  app.add_option("--cost", cost_name, "chordal (SE-Sync objective), geodesic or both")
      ->check(CLI::IsMember({"chordal", "geodesic", "both"}));
  app.add_option("--strategy", strategy_name, "lm or dogleg")
      ->check(CLI::IsMember({"lm", "dogleg"}));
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

  std::vector<Row> rows;
  for (const auto& file : files) {
    const std::string stem = file.stem().string();
    PoseGraph graph;
    try {
      graph = ReadG2o(file.string());
    } catch (const G2oError& e) {
      Row r;
      r.graph = stem;
      r.status = std::string("skipped: ") + e.what();
      rows.push_back(r);
      continue;
    }
    const bool has_vertices = graph.poses.size() == graph.VertexIds().size();
    for (const PoseGraphCost cost : costs) {
      std::vector<PoseGraphInitialization> inits = {PoseGraphInitialization::kChordal};
      if (has_vertices) inits.insert(inits.begin(), PoseGraphInitialization::kGiven);
      for (const PoseGraphInitialization init : inits) {
        PoseGraph g = graph;
        PoseGraphOptimizerOptions options;
        options.cost = cost;
        options.initialization = init;
        options.strategy = strategy_name == "lm" ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
        options.max_iterations = 500;
        Row r;
        r.graph = stem;
        r.vertices = static_cast<int>(g.VertexIds().size());
        r.edges = static_cast<int>(g.edges.size());
        r.init = ToString(init);
        r.cost = ToString(cost);
        try {
          const PoseGraphSummary s = OptimizePoseGraph(options, &g);
          r.final_cost = s.final_cost;
          r.objective = SeSyncObjective(g, g.poses);
          r.iterations = s.iterations;
          r.seconds = s.initialization_seconds + s.solve_seconds;
          r.status = s.converged ? "converged" : "not converged";
        } catch (const std::exception& e) {
          r.status = std::string("failed: ") + e.what();
        }
        const auto it = PublishedOptima().find(stem);
        if (it != PublishedOptima().end()) {
          r.has_optimum = true;
          r.optimum = it->second;
          r.gap = (r.objective - r.optimum) / r.optimum;
        }
        rows.push_back(r);
      }
    }
  }

  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const Row& r : rows) {
      nlohmann::json j = {{"graph", r.graph},           {"status", r.status},
                          {"vertices", r.vertices},     {"edges", r.edges},
                          {"initialization", r.init},   {"cost", r.cost},
                          {"final_cost", r.final_cost}, {"sesync_objective", r.objective},
                          {"iterations", r.iterations}, {"seconds", r.seconds}};
      if (r.has_optimum) {
        j["published_optimum"] = r.optimum;
        j["relative_gap"] = r.gap;
      }
      out.push_back(j);
    }
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  std::printf("%-28s %7s %7s %-8s %-9s %13s %13s %10s %10s %5s %8s  %s\n", "graph", "verts",
              "edges", "init", "cost", "final cost", "SE-Sync obj", "optimum", "gap", "iters",
              "time s", "status");
  for (const Row& r : rows) {
    if (r.vertices == 0) {
      std::printf("%-28s %s\n", r.graph.c_str(), r.status.c_str());
      continue;
    }
    char optimum[32] = "-", gap[32] = "-";
    if (r.has_optimum) {
      std::snprintf(optimum, sizeof(optimum), "%.4g", r.optimum);
      std::snprintf(gap, sizeof(gap), "%+.3f%%", 100.0 * r.gap);
    }
    std::printf("%-28s %7d %7d %-8s %-9s %13.6g %13.6g %10s %10s %5d %8.3f  %s\n", r.graph.c_str(),
                r.vertices, r.edges, r.init.c_str(), r.cost.c_str(), r.final_cost, r.objective,
                optimum, gap, r.iterations, r.seconds, r.status.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cairn::benchmarks::RunOrReport(Run, argc, argv); }
