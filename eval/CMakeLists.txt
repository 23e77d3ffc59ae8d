# cairn::eval: timestamp association, trajectory alignment (Umeyama SE(3)/Sim(3), position+yaw)
# and the APE/RPE metrics with evo's definitions. Depends on io (Trajectory) and factors.
cairn_add_library(eval
  SOURCES
    src/alignment.cc
    src/association.cc
    src/metrics.cc
  PUBLIC_DEPS cairn::io cairn::factors)
