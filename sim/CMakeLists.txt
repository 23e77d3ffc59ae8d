# cairn::sim: textured worlds, the ray-casting renderer, trajectories, IMU synthesis and sequence
# output in the dataset formats io/ reads. Depends on factors, OpenCV and yaml-cpp.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
cairn_add_library(sim
  SOURCES
    src/renderer.cc
    src/texture.cc
    src/world.cc
    src/world_yaml.cc
    src/se3_spline.cc
    src/imu_synthesis.cc
    src/default_rig.cc
    src/sequence_writer.cc
    src/blackout.cc
    src/scenario_builder.cc
    src/scenarios.cc
    src/dynamic_objects.cc
  PUBLIC_DEPS cairn::factors opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS yaml-cpp Threads::Threads)
