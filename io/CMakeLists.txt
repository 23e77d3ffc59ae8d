# cairn::io: trajectory files (TUM, KITTI, EuRoC/ASL), dataset readers (EuRoC, TUM RGB-D, TUM-VI,
# KITTI), calibration files and YAML configuration. Depends on factors only (DESIGN.md).
# OpenCV core is public (cv::Mat in dataset.h); imgcodecs and yaml-cpp are private.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgcodecs)
find_package(yaml-cpp REQUIRED)
cairn_add_library(io
  SOURCES
    src/calibration.cc
    src/config.cc
    src/dataset.cc
    src/euroc.cc
    src/kitti.cc
    src/output_file.cc
    src/text_file.cc
    src/trajectory_io.cc
    src/tum_rgbd.cc
  PUBLIC_DEPS cairn::factors opencv_core
  PRIVATE_DEPS opencv_imgcodecs yaml-cpp)
