# The example configurations through the real plugins, and the `cairn` command-line tool.

# examples/config/*.yaml: each one builds a System with the builtin plugins and tracks two rendered
# frames; model paths point at the models generated for the plugin tests (tests/plugins).
set(_ort_env "")
if(CAIRN_ENABLE_ASAN)
  set(_ort_env ENV_SET "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/plugins/superpoint_lightglue_lsan.supp")
endif()
cairn_add_test(examples configs SOURCES example_configs_test.cc DEPS cairn::system
               ${_ort_env})
target_compile_definitions(test_examples_configs PRIVATE
  CAIRN_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CAIRN_SL_TEST_MODELS_DIR="${PROJECT_BINARY_DIR}/tests/plugins/superpoint_lightglue_models"
  CAIRN_ALIKE_MODELS_DIR="${PROJECT_BINARY_DIR}/tests/plugins/alike_models")
foreach(_models cairn_superpoint_lightglue_test_models cairn_alike_models)
  if(TARGET ${_models})
    add_dependencies(test_examples_configs ${_models})
  endif()
endforeach()

if(NOT CAIRN_BUILD_EXAMPLES)
  return()
endif()

# cairn_add_cli_test(<name> EXIT <status> [OUTPUT <regex>] [SEED_FILE f] [UNCHANGED f]
#                    [EXPECT_FILE f] [ABSENT_FILE f] COMMAND <args of cairn...>)
# Registers examples/<name>: `cairn <args>` run in its own folder of the build tree
# (${CMAKE_CURRENT_BINARY_DIR}/cli/<name>, passed to the arguments as @WORK@), checked for its
# exit status and its printed line (tests/examples/run_cli.cmake).
function(cairn_add_cli_test name)
  cmake_parse_arguments(ARG "" "EXIT;OUTPUT;SEED_FILE;UNCHANGED;EXPECT_FILE;ABSENT_FILE" "COMMAND"
                        ${ARGN})
  set(work "${CMAKE_CURRENT_BINARY_DIR}/cli/${name}")
  string(REPLACE "@WORK@" "${work}" args "${ARG_COMMAND}")
  set(defines -DWORK_DIR=${work} -DEXPECT_EXIT=${ARG_EXIT})
  foreach(key OUTPUT SEED_FILE UNCHANGED EXPECT_FILE ABSENT_FILE)
    if(DEFINED ARG_${key})
      string(REPLACE "@WORK@" "${work}" value "${ARG_${key}}")
      set(var ${key})
      if(key STREQUAL OUTPUT)
        set(var EXPECT_OUTPUT)
      endif()
      list(APPEND defines "-D${var}=${value}")
    endif()
  endforeach()
  add_test(NAME examples/${name}
           COMMAND ${CMAKE_COMMAND} ${defines} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake
                   -- $<TARGET_FILE:cairn> ${args})
  set_tests_properties(examples/${name} PROPERTIES ENVIRONMENT "CAIRN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

set(_data "${PROJECT_SOURCE_DIR}/../shared/data")
set(_evo "${_data}/evo_test_trajectories")
set(_graphs "${_data}/pose_graph_benchmarks_sesync")
set(_micro "${_data}/euroc_v1_01_easy_micro")

# Errors: a message naming the input and exit status 1 (bad arguments: CLI11's status).
cairn_add_cli_test(cairn_missing_file EXIT 1 OUTPUT "cairn: does_not_exist.txt: cannot open"
                   COMMAND eval ate --gt does_not_exist.txt --est does_not_exist.txt)
cairn_add_cli_test(cairn_run_missing_path EXIT 1 OUTPUT "cairn: .*does_not_exist"
                   COMMAND run --dataset euroc --path does_not_exist --quiet --out @WORK@/out)
cairn_add_cli_test(cairn_missing_required_option EXIT 106 OUTPUT "--est is required"
                   COMMAND eval ate --gt does_not_exist.txt)
cairn_add_cli_test(cairn_sim_small EXIT 0
                   OUTPUT "wrote .*sim_small: 11 frames x 2 cameras, 101 IMU samples"
                   EXPECT_FILE @WORK@/sim_small/mav0/cam0/data.csv
                   COMMAND sim --out @WORK@/sim_small --duration 0.5 --image-scale 0.125
                           --moving-objects 1 --depth --force)
# Issue 14 item 3: the documented `cairn sim --depth` output runs as a TUM sequence, its
# rgbd/rig.yaml picked up by the reader (it used to report every frame unreadable).
cairn_add_cli_test(cairn_run_tum_uses_the_sim_rig EXIT 0
                   OUTPUT "frames 11, tracked [0-9]+ .*unreadable 0,"
                   COMMAND run --dataset tum
                           --path ${CMAKE_CURRENT_BINARY_DIR}/cli/cairn_sim_small/sim_small/rgbd
                           --out @WORK@/out --force --quiet --deterministic)
set_tests_properties(examples/cairn_run_tum_uses_the_sim_rig PROPERTIES
                     DEPENDS examples/cairn_sim_small)
cairn_add_cli_test(cairn_sim_long_loop_blackout EXIT 0
                   OUTPUT "wrote .*: 11 frames x 2 cameras.*, 2 dark frames"
                   EXPECT_FILE @WORK@/long_loop/revisits.csv
                   COMMAND sim --scenario long_loop --out @WORK@/long_loop --duration 0.5
                           --image-scale 0.125 --blackout 0.1:0.1 --force)
cairn_add_cli_test(cairn_sim_aliasing EXIT 0 OUTPUT "0 true revisits"
                   EXPECT_FILE @WORK@/aliasing/blackouts.csv
                   COMMAND sim --scenario aliasing --out @WORK@/aliasing --duration 0.3
                           --image-scale 0.125 --blackout 0:0.05 --blackout 0.2:0.1 --force)
cairn_add_cli_test(cairn_sim_bad_blackout EXIT 1
                   OUTPUT "cairn: blackout '2': expected START:DURATION"
                   COMMAND sim --out @WORK@/bad --duration 0.5 --blackout 2)
cairn_add_cli_test(cairn_sim_blackout_past_the_end EXIT 1
                   OUTPUT "cairn: blackout 0 \\(0.4:0.2\\): ends at 0.6 s, after the end"
                   COMMAND sim --out @WORK@/late --duration 0.5 --image-scale 0.125
                           --blackout 0.4:0.2)
cairn_add_cli_test(cairn_sim_unknown_scenario EXIT 105 OUTPUT "--scenario: figure_eight not in"
                   COMMAND sim --out @WORK@/unknown --scenario figure_eight)
if(EXISTS "${_graphs}/tinyGrid3D.g2o")
  cairn_add_cli_test(cairn_posegraph_tiny EXIT 0 OUTPUT "9 vertices, 11 edges.*converged"
                     EXPECT_FILE @WORK@/tinyGrid3D_optimised.g2o
                     COMMAND posegraph --input ${_graphs}/tinyGrid3D.g2o
                             --output @WORK@/tinyGrid3D_optimised.g2o --force)
  # A copy in the test's folder, named as both input and output: refused, left as it was.
  cairn_add_cli_test(cairn_posegraph_keeps_existing_output EXIT 1
                     OUTPUT "the output is the input file"
                     SEED_FILE ${_graphs}/tinyGrid3D.g2o UNCHANGED @WORK@/tinyGrid3D.g2o
                     COMMAND posegraph --input @WORK@/tinyGrid3D.g2o --output @WORK@/tinyGrid3D.g2o)
endif()
if(EXISTS "${_micro}/mav0")
  cairn_add_cli_test(cairn_run_euroc_micro_stereo EXIT 0
                     OUTPUT "frames 40, tracked 40 .*ATE \\(se3 aligned\\): rmse 0\\.00"
                     COMMAND run --dataset euroc --path ${_micro} --mode stereo --deterministic
                             --quiet --frames 40 --force --out @WORK@/run_micro
                             --ground-truth ${_micro}/groundtruth/V1_01_easy_vicon2gt.csv)
  # An output folder that holds a file: refused without --force, the file untouched.
  cairn_add_cli_test(cairn_run_keeps_nonempty_output EXIT 1 OUTPUT "output folder is not empty"
                     SEED_FILE ${PROJECT_SOURCE_DIR}/examples/config/euroc.yaml
                     UNCHANGED @WORK@/euroc.yaml
                     COMMAND run --dataset euroc --path ${_micro} --quiet --out @WORK@)
endif()
if(EXISTS "${_evo}/KITTI_00_gt.txt")
  cairn_add_cli_test(cairn_eval_ate_kitti EXIT 0
                     OUTPUT "\"rmse\": 1\\.30344[0-9]*.*\"matched_poses\": 4541"
                     COMMAND eval ate --gt ${_evo}/KITTI_00_gt.txt --est ${_evo}/KITTI_00_ORB.txt
                             --format kitti --align se3 --json)
  cairn_add_cli_test(cairn_eval_ate_plot EXIT 0 EXPECT_FILE @WORK@/KITTI_00_ORB_ape.png
                     COMMAND eval ate --gt ${_evo}/KITTI_00_gt.txt --est ${_evo}/KITTI_00_ORB.txt
                             --format kitti --align se3 --plot @WORK@/KITTI_00_ORB_ape.png)
  cairn_add_cli_test(cairn_eval_drift_tum EXIT 0
                     OUTPUT "final 0\\.[0-9]+ m, end point [0-9.]+ m \\([0-9.]+ % of [0-9.]+ m\\)"
                     COMMAND eval drift --gt ${_evo}/fr2_desk_groundtruth.txt
                             --est ${_evo}/fr2_desk_ORB.txt --allow-duplicate-timestamps)
  cairn_add_cli_test(cairn_eval_rpe_kitti EXIT 0 OUTPUT "\"rmse\": 0\\.27607"
                     COMMAND eval rpe --gt ${_evo}/KITTI_00_gt.txt --est ${_evo}/KITTI_00_SPTAM.txt
                             --format kitti --delta 10 --delta-unit m --json)
endif()

# Bad input (tests/examples/fixtures/README.md): a clear message naming the file, exit status 1,
# nothing written.
set(_bad "${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
cairn_add_cli_test(cairn_posegraph_nan_edge EXIT 1
                   OUTPUT "cairn: .*nan_edge.g2o:4: non-finite value for x"
                   ABSENT_FILE @WORK@/out.g2o
                   COMMAND posegraph --input ${_bad}/nan_edge.g2o --output @WORK@/out.g2o)
cairn_add_cli_test(cairn_posegraph_overflowing_cost EXIT 1
                   OUTPUT "cairn: .*overflow_edge.g2o:4: '1e308' is too large for x \\(\\|value\\| > 1e50: the cost would overflow\\)"
                   ABSENT_FILE @WORK@/out.g2o
                   COMMAND posegraph --input ${_bad}/overflow_edge.g2o --output @WORK@/out.g2o)
cairn_add_cli_test(cairn_posegraph_directory EXIT 1
                   OUTPUT "cairn: .*fixtures: is a directory, not a g2o file"
                   ABSENT_FILE @WORK@/out.g2o
                   COMMAND posegraph --input ${_bad} --output @WORK@/out.g2o)
cairn_add_cli_test(cairn_posegraph_2d EXIT 0
                   OUTPUT "4 vertices, 5 edges \\(SE\\(2\\)\\), initialisation given.*converged"
                   EXPECT_FILE @WORK@/square_optimised.g2o
                   COMMAND posegraph --input ${_bad}/square_2d.g2o
                           --output @WORK@/square_optimised.g2o --force)
cairn_add_cli_test(cairn_posegraph_indefinite_information EXIT 1
                   OUTPUT "cairn: .*indefinite_edge.g2o:6: information matrix of edge 1 -> 2 is not positive definite \\(1 of 2 edges\\); choose a repair"
                   ABSENT_FILE @WORK@/out.g2o
                   COMMAND posegraph --input ${_bad}/indefinite_edge.g2o --output @WORK@/out.g2o)
cairn_add_cli_test(cairn_posegraph_repairs_information EXIT 0
                   OUTPUT "information: 1 of 2 matrices not positive definite, 1 repaired \\(drop-cross\\)"
                   EXPECT_FILE @WORK@/out.g2o
                   COMMAND posegraph --input ${_bad}/indefinite_edge.g2o --output @WORK@/out.g2o
                           --repair-information drop-cross --force)
cairn_add_cli_test(cairn_eval_two_poses EXIT 1
                   OUTPUT "cairn: alignment: se3 needs at least 3 matched poses, got 2"
                   COMMAND eval ate --gt ${_bad}/two_poses.tum --est ${_bad}/two_poses.tum)
cairn_add_cli_test(cairn_eval_constant_reference EXIT 1
                   OUTPUT "cairn: alignment: the reference positions are all identical \\(4 matched"
                   COMMAND eval ate --gt ${_bad}/constant.tum --est ${_bad}/moving.tum
                           --align sim3)
cairn_add_cli_test(cairn_eval_constant_estimate EXIT 1
                   OUTPUT "cairn: alignment: the estimate positions are all identical"
                   COMMAND eval ate --gt ${_bad}/moving.tum --est ${_bad}/constant.tum)
cairn_add_cli_test(cairn_eval_kitti_counts_differ EXIT 1
                   OUTPUT "paired line by line, but .*kitti_3.txt has 3 poses and .*kitti_2.txt has 2"
                   COMMAND eval ate --gt ${_bad}/kitti_3.txt --est ${_bad}/kitti_2.txt
                           --format kitti --align none)
cairn_add_cli_test(cairn_eval_kitti_times_on_one_side EXIT 1
                   OUTPUT "--est .*kitti_3.txt: KITTI poses without times cannot be paired"
                   COMMAND eval ate --gt ${_bad}/kitti_3.txt --est ${_bad}/kitti_3.txt
                           --format kitti --gt-times ${_bad}/times_3.txt --align none)
cairn_add_cli_test(cairn_run_duplicate_config_key EXIT 1
                   OUTPUT "cairn: .*duplicate_key.yaml:5: duplicate key 'features' \\(first at line 3\\)"
                   COMMAND run --dataset euroc --path @WORK@/none --config ${_bad}/duplicate_key.yaml
                           --quiet --out @WORK@/out)
if(EXISTS "${_micro}/mav0")
  cairn_add_cli_test(cairn_run_calibration_of_another_size EXIT 1
                     OUTPUT "cairn: .*cam0/data.csv:2: image '.*png' is 752x480, the calibration of camera 'cam0' \\(.*rig_640x480.yaml\\) says 640x480"
                     ABSENT_FILE @WORK@/out/summary.json
                     COMMAND run --dataset euroc --path ${_micro} --mode mono --quiet
                             --calibration ${_bad}/rig_640x480.yaml --out @WORK@/out)
endif()

# `cairn vocab`: training from images (EuRoC micro frames, small k and L), the existing-output
# refusal, info on a DBoW2 file, errors naming the file.
set(_voc "${_data}/dbow_vocabularies_small")
cairn_add_cli_test(cairn_vocab_train EXIT 0 OUTPUT "wrote .*voc.cvoc \\(cairn\\)"
                   EXPECT_FILE @WORK@/voc.cvoc
                   COMMAND vocab train --images ${_micro}/mav0/cam0/data --features orb
                           --max-images 6 --max-descriptors 300 --k 4 --levels 3 --out @WORK@/voc.cvoc)
cairn_add_cli_test(cairn_vocab_train_refuses_overwrite EXIT 1 OUTPUT "exists; pass --force"
                   SEED_FILE ${_voc}/SOURCE.md UNCHANGED @WORK@/SOURCE.md
                   COMMAND vocab train --images ${_micro}/mav0/cam0/data --out @WORK@/SOURCE.md)
cairn_add_cli_test(cairn_vocab_train_no_images EXIT 1 OUTPUT "no images \\(--images\\)"
                   COMMAND vocab train --images ${_voc} --out @WORK@/voc.cvoc)
cairn_add_cli_test(cairn_vocab_info_dbow2 EXIT 0
                   OUTPUT "dbow_yaml vocabulary.*k=9 L=3, 782 nodes, 692 words"
                   COMMAND vocab info ${_voc}/kimera_small_voc.yml.gz)
cairn_add_cli_test(cairn_vocab_info_missing EXIT 1 OUTPUT "cairn: .*missing.cvoc: cannot open"
                   COMMAND vocab info @WORK@/missing.cvoc)
