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
  DEPS cairn::backend cairn::eval cairn_synthetic cairn_synthetic_imu CLI11::CLI11
    nlohmann_json::nlohmann_json)
# Google Benchmark: loop correction (essential graph) on drifted maps of 100-1000 keyframes.
cairn_add_benchmark(cairn_bench_loop_correction
  SOURCES loop_correction_benchmark.cc
  DEPS cairn::backend benchmark::benchmark_main)
