# The `cairn` command-line tool (CLI11 + nlohmann-json; Debian libcli11-dev, nlohmann-json3-dev).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_executable(cairn main.cc commands.cc sim_command.cc run_command.cc demo_command.cc)
target_link_libraries(cairn PRIVATE cairn::backend cairn::eval cairn::io cairn::sim cairn::system CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_set_compile_options(cairn)
install(TARGETS cairn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Smoke tests of the tool against evo's KITTI 00 figures (only when the data are present).
set(_cairn_evo_data "${PROJECT_SOURCE_DIR}/../shared/data/evo_test_trajectories")
set(_cairn_pose_graphs "${PROJECT_SOURCE_DIR}/../shared/data/pose_graph_benchmarks_sesync")
if(CAIRN_BUILD_TESTS)
  add_test(NAME examples/cairn_missing_file
           COMMAND cairn eval ate --gt does_not_exist.txt --est does_not_exist.txt)
  set_tests_properties(examples/cairn_missing_file PROPERTIES
    PASS_REGULAR_EXPRESSION "cairn: does_not_exist.txt: cannot open")
  add_test(NAME examples/cairn_sim_small
           COMMAND cairn sim --out ${CMAKE_CURRENT_BINARY_DIR}/sim_small --duration 0.5
                   --image-scale 0.125 --moving-objects 1 --depth --force)
  set_tests_properties(examples/cairn_sim_small PROPERTIES
    PASS_REGULAR_EXPRESSION "wrote .*sim_small: 11 frames x 2 cameras, 101 IMU samples")
  if(EXISTS "${_cairn_pose_graphs}/tinyGrid3D.g2o")
    add_test(NAME examples/cairn_posegraph_tiny
             COMMAND cairn posegraph --input ${_cairn_pose_graphs}/tinyGrid3D.g2o
                     --output ${CMAKE_CURRENT_BINARY_DIR}/tinyGrid3D_optimised.g2o --force)
    set_tests_properties(examples/cairn_posegraph_tiny PROPERTIES
      PASS_REGULAR_EXPRESSION "9 vertices, 11 edges.*converged")
    add_test(NAME examples/cairn_posegraph_keeps_existing_output
             COMMAND cairn posegraph --input ${_cairn_pose_graphs}/tinyGrid3D.g2o
                     --output ${_cairn_pose_graphs}/tinyGrid3D.g2o)
    set_tests_properties(examples/cairn_posegraph_keeps_existing_output PROPERTIES
      PASS_REGULAR_EXPRESSION "the output is the input file")
  endif()
  # `cairn run`: clear errors, and stereo SLAM on the real EuRoC micro sequence (when present).
  add_test(NAME examples/cairn_run_missing_path
           COMMAND cairn run --dataset euroc --path does_not_exist --quiet
                   --out ${CMAKE_CURRENT_BINARY_DIR}/run_missing_path)
  set_tests_properties(examples/cairn_run_missing_path PROPERTIES
    PASS_REGULAR_EXPRESSION "cairn: .*does_not_exist")
  set(_cairn_micro "${PROJECT_SOURCE_DIR}/../shared/data/euroc_v1_01_easy_micro")
  if(EXISTS "${_cairn_micro}/mav0")
    add_test(NAME examples/cairn_run_euroc_micro_stereo
             COMMAND cairn run --dataset euroc --path ${_cairn_micro} --mode stereo --deterministic
                     --quiet --frames 40 --force --out ${CMAKE_CURRENT_BINARY_DIR}/run_micro
                     --ground-truth ${_cairn_micro}/groundtruth/V1_01_easy_vicon2gt.csv)
    set_tests_properties(examples/cairn_run_euroc_micro_stereo PROPERTIES
      PASS_REGULAR_EXPRESSION "frames 40, tracked 40 .*ATE \\(se3 aligned\\): rmse 0\\.00")
    add_test(NAME examples/cairn_run_keeps_nonempty_output
             COMMAND cairn run --dataset euroc --path ${_cairn_micro} --quiet
                     --out ${PROJECT_SOURCE_DIR}/examples)
    set_tests_properties(examples/cairn_run_keeps_nonempty_output PROPERTIES
      PASS_REGULAR_EXPRESSION "output folder is not empty")
  endif()
  if(EXISTS "${_cairn_evo_data}/KITTI_00_gt.txt")
    add_test(NAME examples/cairn_eval_ate_kitti
             COMMAND cairn eval ate --gt ${_cairn_evo_data}/KITTI_00_gt.txt
                     --est ${_cairn_evo_data}/KITTI_00_ORB.txt --format kitti --align se3 --json)
    set_tests_properties(examples/cairn_eval_ate_kitti PROPERTIES
      PASS_REGULAR_EXPRESSION "\"rmse\": 1\\.30344[0-9]*.*\"matched_poses\": 4541")
    add_test(NAME examples/cairn_eval_ate_plot
             COMMAND cairn eval ate --gt ${_cairn_evo_data}/KITTI_00_gt.txt
                     --est ${_cairn_evo_data}/KITTI_00_ORB.txt --format kitti --align se3
                     --plot ${CMAKE_CURRENT_BINARY_DIR}/KITTI_00_ORB_ape.png)
    add_test(NAME examples/cairn_eval_rpe_kitti
             COMMAND cairn eval rpe --gt ${_cairn_evo_data}/KITTI_00_gt.txt
                     --est ${_cairn_evo_data}/KITTI_00_SPTAM.txt --format kitti
                     --delta 10 --delta-unit m --json)
    set_tests_properties(examples/cairn_eval_rpe_kitti PROPERTIES
      PASS_REGULAR_EXPRESSION "\"rmse\": 0\\.27607")
  endif()
endif()
