# cairn::io: trajectory files (TUM, KITTI, EuRoC/ASL). Depends on factors (SE3d) only.
cairn_add_library(io
  SOURCES
    src/trajectory_io.cc
  PUBLIC_DEPS cairn::factors)
