# cairn::frontend: the plugin interfaces (FeatureExtractor, Matcher), the plugin registry, and
# later tracking. Depends on factors and OpenCV; plugins/ depend on it, never the reverse.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc features2d)
cairn_add_library(frontend
  SOURCES
    src/features.cc
    src/keyframe_features.cc
    src/loop_closer.cc
    src/loop_verification.cc
    src/mask_provider.cc
    src/matcher.cc
    src/place_recognizer.cc
    src/plugin_options.cc
    src/registry.cc
  PUBLIC_DEPS cairn::core cairn::factors opencv_core opencv_imgproc opencv_features2d)
target_include_directories(cairn_frontend SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# Tracking and mapping, in rooms: frames and the frame builder (stereo, depth), the local map, the
# map bootstrapper (two-view initialisation), the tracker (association, pose-only optimisation,
# keyframe decision), the local mapper, and geometric verification (OpenGV minimal solvers in
# RANSAC, Sim(3)/SE(3) refinement). Only the Map's types of the back-end are used.
find_package(OpenCV 4.6 REQUIRED COMPONENTS calib3d video)
find_package(opengv REQUIRED)
target_sources(cairn_frontend PRIVATE
  src/absolute_pose_ransac.cc
  src/dynamic_filter.cc
  src/dynamic_stage.cc
  src/frame.cc
  src/frame_builder.cc
  src/imu_buffer.cc
  src/inertial_alignment.cc
  src/inertial_initializer.cc
  src/geometric_common.cc
  src/local_map.cc
  src/local_mapper.cc
  src/map_bootstrapper.cc
  src/map_initializer.cc
  src/point_cloud_ransac.cc
  src/pose_optimizer.cc
  src/relocalizer.cc
  src/stereo.cc
  src/keyframe_decision.cc
  src/tracker.cc
  src/tracker_association.cc
  src/tracker_dynamic.cc
  src/tracker_relocalization.cc
  src/triangulation.cc
  src/two_view_refinement.cc)
target_link_libraries(cairn_frontend PUBLIC cairn::map opencv_calib3d PRIVATE opengv opencv_video)
