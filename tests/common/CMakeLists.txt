# Shared test utilities: Jacobian checkers, seeded random states, data-folder lookup.
add_library(cairn_test_common STATIC jacobian_check.cc test_data.cc)
target_include_directories(cairn_test_common PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(cairn_test_common PUBLIC cairn::factors GTest::gmock GTest::gtest)
target_compile_definitions(cairn_test_common PRIVATE
  CAIRN_CONFIGURED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cairn_set_compile_options(cairn_test_common)

# Synthetic scenes and streams for tests AND benchmarks (no GoogleTest dependency).
add_library(cairn_synthetic STATIC synthetic_scene.cc synthetic_stereo_stream.cc)
target_include_directories(cairn_synthetic PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(cairn_synthetic PUBLIC cairn::factors)
cairn_set_compile_options(cairn_synthetic)

# main() of the test executables: a private temporary folder per test process under the build
# tree ($TMPDIR, $TEST_TMPDIR; see test_main.cc).
add_library(cairn_test_main STATIC test_main.cc)
target_link_libraries(cairn_test_main PUBLIC GTest::gtest)
target_compile_definitions(cairn_test_main PRIVATE CAIRN_TEST_TMP_ROOT="${PROJECT_BINARY_DIR}/test_tmp")
cairn_set_compile_options(cairn_test_main)

# Synthetic correspondences with known answers for frontend/geometric_solvers.h (tests and
# benchmarks; no GoogleTest dependency).
add_library(cairn_synthetic_geometry STATIC synthetic_geometry.cc)
target_include_directories(cairn_synthetic_geometry PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(cairn_synthetic_geometry PUBLIC cairn::frontend)
cairn_set_compile_options(cairn_synthetic_geometry)

# Synthetic keyframe windows and IMU streams with known answers for the IMU initialisers
# (frontend/inertial_initializer.h; tests and benchmarks, no GoogleTest dependency).
add_library(cairn_synthetic_inertial STATIC synthetic_inertial.cc)
target_include_directories(cairn_synthetic_inertial PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(cairn_synthetic_inertial PUBLIC cairn::frontend cairn::sim)
cairn_set_compile_options(cairn_synthetic_inertial)

# IMU along the synthetic stereo stream (tests and benchmarks of the visual-inertial smoother).
add_library(cairn_synthetic_imu STATIC synthetic_stream_imu.cc)
target_link_libraries(cairn_synthetic_imu PUBLIC cairn_synthetic cairn::sim)
cairn_set_compile_options(cairn_synthetic_imu)
