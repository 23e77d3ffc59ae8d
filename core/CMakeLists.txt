# cairn::core: the ground floor (DESIGN.md). Checks and errors (ParseError), enum<->string
# tables, string joining, descriptor distances, the IMU log screen of the readers: what every
# module needs and none should own.
# Depends on Eigen only; every other module may include it.
cairn_add_library(core
  SOURCES
    src/descriptor_distance.cc
    src/imu_log_screen.cc
  PUBLIC_DEPS Eigen3::Eigen)
