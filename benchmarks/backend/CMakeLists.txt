find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
cairn_add_benchmark(cairn_bench_pose_graph
  SOURCES pose_graph_benchmark.cc
  DEPS cairn::backend CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_add_benchmark(cairn_bench_ba
  SOURCES bal_benchmark.cc
  DEPS cairn::backend CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_add_benchmark(cairn_bench_smoother
  SOURCES smoother_benchmark.cc
  DEPS cairn::backend cairn::eval cairn_synthetic CLI11::CLI11 nlohmann_json::nlohmann_json)
