# cairn::frontend: the plugin interfaces (FeatureExtractor, Matcher), the plugin registry, and
# later tracking. Depends on factors and OpenCV; plugins/ depend on it, never the reverse.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc features2d)
cairn_add_library(frontend
  SOURCES
    src/features.cc
    src/matcher.cc
    src/plugin_options.cc
    src/registry.cc
  PUBLIC_DEPS cairn::core cairn::factors opencv_core opencv_imgproc opencv_features2d)
target_include_directories(cairn_frontend SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# Tracking and mapping: frames, stereo, pose-only optimisation, two-view initialisation, tracker.
find_package(OpenCV 4.6 REQUIRED COMPONENTS calib3d)
find_package(opengv REQUIRED)
target_sources(cairn_frontend PRIVATE
  src/map_initializer.cc
  src/pose_optimizer.cc
  src/stereo.cc
  src/tracker.cc
  src/triangulation.cc)
target_link_libraries(cairn_frontend PUBLIC cairn::backend opencv_calib3d PRIVATE opengv)
