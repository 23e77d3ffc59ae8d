# Fuzzing the readers (fuzz_entry_points.h). The entry points and the replay test build in every
# configuration; the libFuzzer targets cairn_fuzz_<entry point> with CAIRN_BUILD_FUZZERS=ON and
# clang (fuzz/run_fuzzers.sh configures build-fuzz/ that way). The io/backend readers' library
# does not link system/ or plugins/, so most fuzzers build without them.
add_library(cairn_fuzz_readers STATIC fuzz_entry_points.cc)
target_include_directories(cairn_fuzz_readers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cairn_fuzz_readers PUBLIC cairn::io cairn::backend opencv_imgcodecs)
cairn_set_compile_options(cairn_fuzz_readers)

add_library(cairn_fuzz_system STATIC fuzz_system_entry_points.cc)
target_link_libraries(cairn_fuzz_system PUBLIC cairn_fuzz_readers cairn::system cairn::plugin_bow)
cairn_set_compile_options(cairn_fuzz_system)

add_executable(cairn_fuzz_seeds write_seeds.cc)
target_link_libraries(cairn_fuzz_seeds PRIVATE cairn_fuzz_system)
cairn_set_compile_options(cairn_fuzz_seeds)

if(CAIRN_BUILD_TESTS)
  cairn_add_test(fuzz replay SOURCES replay_test.cc DEPS cairn_fuzz_system)
  target_compile_definitions(test_fuzz_replay PRIVATE
                             CAIRN_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")
endif()

if(CAIRN_BUILD_FUZZERS)
  set(reader_entry_points euroc_index euroc_imu tumvi_index tum_index kitti_times sensor_yaml
      imu_yaml kalibr_camchain rig_yaml kitti_calib trajectory_tum trajectory_kitti
      trajectory_euroc g2o bal)
  foreach(entry ${reader_entry_points} config vocabulary)
    add_executable(cairn_fuzz_${entry} fuzz_target.cc)
    target_compile_definitions(cairn_fuzz_${entry} PRIVATE CAIRN_FUZZ_ENTRY_POINT="${entry}")
    if(entry IN_LIST reader_entry_points)
      target_link_libraries(cairn_fuzz_${entry} PRIVATE cairn_fuzz_readers)
    else()
      target_compile_definitions(cairn_fuzz_${entry} PRIVATE CAIRN_FUZZ_SYSTEM_ENTRY_POINT)
      target_link_libraries(cairn_fuzz_${entry} PRIVATE cairn_fuzz_system)
    endif()
    cairn_set_compile_options(cairn_fuzz_${entry})
    target_link_options(cairn_fuzz_${entry} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
