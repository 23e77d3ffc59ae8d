# Fuzzing the readers (fuzz_entry_points.h). The entry points and the replay test build in every
# configuration; the libFuzzer targets cairn_fuzz_<entry point> with CAIRN_BUILD_FUZZERS=ON and
# clang (scripts/run_fuzzers.sh configures build-fuzz/ that way).
add_library(cairn_fuzz_entry_points STATIC fuzz_entry_points.cc)
target_include_directories(cairn_fuzz_entry_points PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cairn_fuzz_entry_points PUBLIC cairn::io cairn::backend cairn::system
                                                     cairn::plugin_bow opencv_imgcodecs)
cairn_set_compile_options(cairn_fuzz_entry_points)

add_executable(cairn_fuzz_seeds write_seeds.cc)
target_link_libraries(cairn_fuzz_seeds PRIVATE cairn_fuzz_entry_points)
cairn_set_compile_options(cairn_fuzz_seeds)

if(CAIRN_BUILD_TESTS)
  cairn_add_test(fuzz replay SOURCES replay_test.cc DEPS cairn_fuzz_entry_points)
  target_compile_definitions(test_fuzz_replay PRIVATE
                             CAIRN_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")
endif()

if(CAIRN_BUILD_FUZZERS)
  foreach(entry euroc_index euroc_imu tumvi_index tum_index kitti_times sensor_yaml imu_yaml
                kalibr_camchain rig_yaml kitti_calib trajectory_tum trajectory_kitti
                trajectory_euroc g2o bal config vocabulary)
    add_executable(cairn_fuzz_${entry} fuzz_target.cc)
    target_compile_definitions(cairn_fuzz_${entry} PRIVATE CAIRN_FUZZ_ENTRY_POINT="${entry}")
    target_link_libraries(cairn_fuzz_${entry} PRIVATE cairn_fuzz_entry_points)
    cairn_set_compile_options(cairn_fuzz_${entry})
    target_link_options(cairn_fuzz_${entry} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
