cairn_add_test(system system SOURCES system_test.cc DEPS cairn::system)
target_compile_definitions(test_system_system PRIVATE CAIRN_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cairn_add_test(system stage_worker SOURCES stage_worker_test.cc DEPS Threads::Threads)
target_include_directories(test_system_stage_worker PRIVATE ${PROJECT_SOURCE_DIR}/system/src)
find_package(nlohmann_json 3 CONFIG REQUIRED)
cairn_add_test(system dataset_runner SOURCES dataset_runner_test.cc
               DEPS cairn::system nlohmann_json::nlohmann_json opencv_imgcodecs)
if(CAIRN_BUILD_EXAMPLES)
  add_test(NAME system/cairn_run_interrupt
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cairn_run_interrupt_test.sh $<TARGET_FILE:cairn>)
  # Missing/corrupt images, duplicate and out-of-order timestamps, truncated index files, a full
  # disk, a failing --force rerun (and a read-only output folder when not root).
  add_test(NAME system/cairn_run_fault_matrix
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cairn_run_fault_matrix_test.sh
                   $<TARGET_FILE:cairn>)
endif()
cairn_add_test(system plugin_config SOURCES config_test.cc DEPS cairn::system)
# Relocalisation after a blackout (stereo, RGB-D, mono) with a vocabulary trained in the test.
cairn_add_test(system relocalization SOURCES relocalization_test.cc
               DEPS cairn::system cairn::plugin_bow)
# Visual-inertial: stereo-inertial on a rendered sequence with synthesised IMU, a blackout, bad
# IMU input.
cairn_add_test(system visual_inertial SOURCES visual_inertial_test.cc DEPS cairn::system)
