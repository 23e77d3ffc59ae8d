# cairn::eval: timestamp association, trajectory alignment (Umeyama SE(3)/Sim(3), position+yaw)
# and the APE/RPE metrics with evo's definitions, and their plots (OpenCV drawing). Depends on
# factors (SE3d, Trajectory) and core; not on io.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
cairn_add_library(eval
  SOURCES
    src/alignment.cc
    src/association.cc
    src/metrics.cc
    src/plot.cc
    src/revisits.cc
    src/drift.cc
    src/gravity.cc
  PUBLIC_DEPS cairn::factors opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
target_include_directories(cairn_eval SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
