cairn_add_test(factors lie_groups SOURCES lie_groups_test.cc DEPS cairn::factors)
cairn_add_test(factors pose_manifold SOURCES pose_manifold_test.cc DEPS cairn::factors)
cairn_add_test(factors sqrt_information SOURCES sqrt_information_test.cc DEPS cairn::factors)
cairn_add_test(factors camera_models SOURCES camera_models_test.cc DEPS cairn::factors)
cairn_add_test(factors camera_models_brown_conrady SOURCES camera_models_brown_conrady_test.cc
               DEPS cairn::factors)
# OpenCV is a test-only dependency here: the Brown-Conrady models against cv::projectPoints and
# cv::undistortPoints.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core calib3d)
cairn_add_test(factors camera_models_opencv SOURCES camera_models_opencv_test.cc
               DEPS cairn::factors opencv_core opencv_calib3d)
cairn_add_test(factors camera SOURCES camera_test.cc DEPS cairn::factors)
cairn_add_test(factors relative_pose_factors SOURCES relative_pose_factors_test.cc DEPS cairn::factors)
cairn_add_test(factors pose_prior_factor SOURCES pose_prior_factor_test.cc DEPS cairn::factors)
cairn_add_test(factors marginalization_prior_factor SOURCES marginalization_prior_factor_test.cc DEPS cairn::factors)
cairn_add_test(factors reprojection_factors SOURCES reprojection_factors_test.cc DEPS cairn::factors)
cairn_add_test(factors snavely_reprojection_factor SOURCES snavely_reprojection_factor_test.cc DEPS cairn::factors)
cairn_add_test(factors imu_preintegration SOURCES imu_preintegration_test.cc DEPS cairn::factors)
cairn_add_test(factors imu_factor SOURCES imu_factor_test.cc DEPS cairn::factors)
cairn_add_test(factors imu_real_data SOURCES imu_real_data_test.cc DEPS cairn::factors)
cairn_add_test(factors solver_options SOURCES solver_options_test.cc DEPS cairn::factors)
cairn_add_test(factors visual_measurement SOURCES visual_measurement_test.cc DEPS cairn::factors)
cairn_add_test(factors se2 SOURCES se2_test.cc DEPS cairn::factors)
