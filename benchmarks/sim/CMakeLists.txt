# cairn_sim_benchmark: rendering throughput (EuRoC-like 752x480 stereo pairs, default world).
cairn_add_benchmark(cairn_sim_benchmark SOURCES render_benchmark.cc DEPS cairn::sim benchmark::benchmark)
