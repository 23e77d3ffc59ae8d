include(CairnPlugins)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)

# A test-only plugin registered through the same mechanism as plugins/ (not installed, not in
# cairn::plugins): its own generated registry defines cairn::test::RegisterTestPlugins.
cairn_add_plugin(grid_test TEST SOURCES grid_test_plugin.cc)
cairn_add_plugin_registry(cairn_test_plugin_registry PLUGINS grid_test
                          FUNCTION cairn::test::RegisterTestPlugins)

cairn_add_test(frontend stereo_rectifier_checks SOURCES stereo_rectifier_checks_test.cc
               DEPS cairn::frontend)
cairn_add_test(frontend features SOURCES features_test.cc DEPS cairn::frontend)
cairn_add_test(frontend registry SOURCES registry_test.cc
               DEPS cairn_test_plugin_registry cairn::plugins)
cairn_add_test(frontend orb SOURCES orb_test.cc
               DEPS cairn::plugin_orb cairn::plugins opencv_imgcodecs opencv_imgproc)
cairn_add_test(frontend map_initializer SOURCES map_initializer_test.cc DEPS cairn::frontend)
cairn_add_test(frontend pose_optimizer SOURCES pose_optimizer_test.cc DEPS cairn::frontend)
cairn_add_test(frontend imu_buffer SOURCES imu_buffer_test.cc DEPS cairn::frontend)
# Rectification of distorted stereo rigs (radtan, radtan5, rational) through OpenCV.
cairn_add_test(frontend stereo_rectifier SOURCES stereo_rectifier_test.cc DEPS cairn::frontend)

# The rooms of tracking, each on a small synthetic scene with known answers.
cairn_add_test(frontend frame_builder SOURCES frame_builder_test.cc
               DEPS cairn::frontend cairn::plugins opencv_imgproc)
cairn_add_test(frontend local_mapper SOURCES local_mapper_test.cc
               DEPS cairn::frontend cairn_test_plugin_registry)
cairn_add_test(frontend keyframe_decision SOURCES keyframe_decision_test.cc DEPS cairn::frontend)
cairn_add_test(frontend tracker SOURCES tracker_test.cc
               DEPS cairn::frontend cairn::plugins cairn::sim cairn::io)

# Geometric verification (OpenGV minimal solvers in RANSAC, Sim(3)/SE(3) refinement) on synthetic
# correspondences with known answers.
cairn_add_test(frontend geometric_solvers
               SOURCES absolute_pose_ransac_test.cc point_cloud_ransac_test.cc
                       two_view_refinement_test.cc
               DEPS cairn::frontend cairn_synthetic_geometry)

# Loop closing: detection with hand-made descriptions, verification of a known loop.
cairn_add_test(frontend loop_closer SOURCES loop_closer_test.cc
               DEPS cairn::frontend cairn::plugin_bow cairn::plugins)
# Relocalisation in a tracked map of a rendered sequence (relocalization_map.h), known poses.
cairn_add_test(frontend relocalizer SOURCES relocalizer_test.cc
               DEPS cairn::frontend cairn::backend cairn::plugins cairn::plugin_bow cairn::sim
                    cairn::io)

# IMU initialisation (static and inertial-only MAP) on synthetic motion with known answers.
cairn_add_test(frontend inertial_initializer SOURCES inertial_initializer_test.cc
               DEPS cairn::frontend cairn::sim cairn_synthetic_inertial)

# The dynamic-feature filter (SAM-SLAM eq. 1-15) on synthetic correspondences and images with known
# motion.
cairn_add_test(frontend dynamic_filter SOURCES dynamic_filter_test.cc
               DEPS cairn::frontend opencv_imgproc)
