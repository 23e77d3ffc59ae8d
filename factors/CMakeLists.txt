# cairn::factors: Lie groups, manifolds, camera models, IMU preintegration and Ceres residuals.
# Depends on Eigen and Ceres only.
cairn_add_library(factors
  SOURCES
    src/pose_manifold.cc
    src/sqrt_information.cc
  PUBLIC_DEPS Eigen3::Eigen Ceres::ceres)
