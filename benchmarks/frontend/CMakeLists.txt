# cairn_frontend_benchmark: ORB extraction (752x480 EuRoC frames) and matching (brute force,
# projection-guided), created through the plugin registry.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
cairn_add_benchmark(cairn_frontend_benchmark
  SOURCES orb_benchmark.cc
  DEPS cairn::plugins cairn::plugin_orb opencv_imgcodecs opencv_imgproc benchmark::benchmark_main)
target_compile_definitions(cairn_frontend_benchmark PRIVATE
  CAIRN_CONFIGURED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# cairn_geometric_benchmark: one relocalisation attempt (P3P / GP3P RANSAC + refinement) and one
# loop verification (Sim(3) / SE(3) RANSAC + two-way refinement) on synthetic data.
cairn_add_benchmark(cairn_geometric_benchmark
  SOURCES geometric_solvers_benchmark.cc
  DEPS cairn::frontend cairn_synthetic_geometry benchmark::benchmark_main)

# cairn_relocalizer_benchmark: one relocalisation attempt in a tracked map of ~100 keyframes of a
# rendered sequence (tests/frontend/relocalization_map.h).
cairn_add_benchmark(cairn_relocalizer_benchmark
  SOURCES relocalizer_benchmark.cc
  DEPS cairn::frontend cairn::backend cairn::plugins cairn::plugin_bow cairn::sim cairn::io
       benchmark::benchmark_main)
target_include_directories(cairn_relocalizer_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# cairn_inertial_initializer_benchmark: the inertial-only MAP initialiser on 10 and 20 keyframes
# of synthetic motion at EuRoC IMU noise (mono and stereo), and the static initialiser.
cairn_add_benchmark(cairn_inertial_initializer_benchmark
  SOURCES inertial_initializer_benchmark.cc
  DEPS cairn::frontend cairn_synthetic_inertial benchmark::benchmark_main)

# cairn_dynamic_filter_benchmark: the dynamic-feature filter (LK + SAM-SLAM's flow, epipolar and
# depth tests) per 640x480 frame, 500-2000 keypoints (docs/dynamic.md; goal <= 3 ms per frame).
find_package(OpenCV 4.6 REQUIRED COMPONENTS imgproc)
cairn_add_benchmark(cairn_dynamic_filter_benchmark
  SOURCES dynamic_filter_benchmark.cc
  DEPS cairn::frontend opencv_imgproc benchmark::benchmark_main)
