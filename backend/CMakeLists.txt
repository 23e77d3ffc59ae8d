# cairn::backend: the map and factor graph, incremental smoother, pose-graph optimisation, BA.
# Depends on factors, Ceres, SuiteSparse. Knows nothing of images.
cairn_add_library(backend
  SOURCES
    src/bal_native_solver.cc
    src/bal_problem.cc
    src/bundle_adjuster.cc
    src/chordal_initialization.cc
    src/g2o_io.cc
    src/global_bundle_adjustment.cc
    src/map.cc
    src/marginalization.cc
    src/observation_factors.cc
    src/pose_graph.cc
    src/pose_graph_optimizer.cc
    src/smoother.cc
  PUBLIC_DEPS cairn::factors)
