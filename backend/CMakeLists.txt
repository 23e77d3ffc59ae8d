# cairn::map: the Map's types (keyframes, landmarks, observations, covisibility, spanning tree).
# Depends on factors only; the front-end and the plugins link this, not the solvers below. Its
# header stays cairn/backend/map.h (backend/include, installed with the backend's headers).
cairn_add_library(map
  SOURCES
    src/map.cc
  PUBLIC_DEPS cairn::factors)

# cairn::backend: the incremental smoother, pose-graph optimisation, BA over the Map.
# Depends on map, factors, Ceres, SuiteSparse. Knows nothing of images.
cairn_add_library(backend
  SOURCES
    src/bal_native_solver.cc
    src/bal_problem.cc
    src/bundle_adjuster.cc
    src/chordal_initialization.cc
    src/g2o_io.cc
    src/loop_correction.cc
    src/global_bundle_adjustment.cc
    src/marginalization.cc
    src/observation_factors.cc
    src/pose_graph.cc
    src/pose_graph_2d.cc
    src/pose_graph_internal.cc
    src/pose_graph_optimizer.cc
    src/smoother.cc
    src/smoother_leave.cc
  PUBLIC_DEPS cairn::map cairn::factors)
