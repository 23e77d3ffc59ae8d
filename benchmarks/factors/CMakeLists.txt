# cairn_factors_benchmark: analytic vs autodiff per residual, IMU preintegration, camera projection.
cairn_add_benchmark(cairn_factors_benchmark
  SOURCES
    camera_benchmark.cc
    imu_benchmark.cc
    lie_group_benchmark.cc
    pose_factors_benchmark.cc
    reprojection_benchmark.cc
  DEPS cairn::factors benchmark::benchmark_main)
