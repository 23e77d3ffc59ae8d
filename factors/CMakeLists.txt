# cairn::factors: Lie groups, manifolds, camera models, IMU preintegration and Ceres residuals.
# Depends on core, Eigen and Ceres only.
cairn_add_library(factors
  SOURCES
    src/camera.cc
    src/camera_models.cc
    src/camera_rig.cc
    src/imu_factor.cc
    src/imu_gravity_factor.cc
    src/imu_preintegration.cc
    src/pose_manifold.cc
    src/pose_prior_factor.cc
    src/relative_pose_factors.cc
    src/reprojection_factors.cc
    src/se2.cc
    src/snavely_reprojection_factor.cc
    src/solver_options.cc
    src/marginalization_prior_factor.cc
    src/sqrt_information.cc
    src/visual_measurement.cc
  PUBLIC_DEPS cairn::core Eigen3::Eigen Ceres::ceres)
