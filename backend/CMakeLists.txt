# cairn::backend: the map and factor graph, incremental smoother, pose-graph optimisation, BA.
# Depends on factors, Ceres, SuiteSparse. Knows nothing of images.
cairn_add_library(backend
  SOURCES
    src/chordal_initialization.cc
    src/g2o_io.cc
    src/pose_graph.cc
    src/pose_graph_optimizer.cc
  PUBLIC_DEPS cairn::factors)
