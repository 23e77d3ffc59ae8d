# cairn_plugins_benchmark: learned front-end timings (SuperPoint, LightGlue, ALIKE, ORB) and the
# low-light threshold comparison (issue 6; docs/alike.md). Its models (ALIKE-t with the published
# weights; full-size RANDOM-weight SuperPoint and LightGlue, for timing only) are written into the
# build tree by scripts/export_alike.py when /usr/bin/python3 has torch; otherwise those cases
# report the missing model. scripts/quantize_onnx.py then writes their int8 versions (*_int8.onnx).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
cairn_add_benchmark(cairn_plugins_benchmark
  SOURCES learned_features_benchmark.cc
  DEPS cairn::plugins cairn::plugin_alike cairn::plugin_superpoint_lightglue cairn::sim
       opencv_imgcodecs opencv_imgproc benchmark::benchmark)
set(_bench_models "${CMAKE_CURRENT_BINARY_DIR}/models")
target_compile_definitions(cairn_plugins_benchmark PRIVATE
  CAIRN_CONFIGURED_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CAIRN_BENCH_MODELS_DIR="${_bench_models}")
set(_bench_weights "${PROJECT_SOURCE_DIR}/../shared/data/feature_weights_aliked_alike/alike/alike-t.pth")
execute_process(COMMAND /usr/bin/python3 -c "import torch" RESULT_VARIABLE _bench_torch_rc
                OUTPUT_QUIET ERROR_QUIET)
if(_bench_torch_rc EQUAL 0 AND EXISTS "${_bench_weights}")
  add_custom_command(
    OUTPUT "${_bench_models}/manifest.json"
    COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/scripts/export_alike.py" --out "${_bench_models}"
            --data "${PROJECT_SOURCE_DIR}/../shared/data" --models t --no-golden --benchmark-models
    DEPENDS "${PROJECT_SOURCE_DIR}/scripts/export_alike.py"
    COMMENT "Exporting the benchmark models (ALIKE-t; random full-size SuperPoint, LightGlue)"
    VERBATIM)
  # int8 versions (scripts/quantize_onnx.py; SuperPoint calibrated on EuRoC frames when present).
  set(_bench_calib "${PROJECT_SOURCE_DIR}/../shared/data/euroc_v1_01_easy_micro/mav0/cam0/data")
  set(_bench_calib_args "")
  if(EXISTS "${_bench_calib}")
    set(_bench_calib_args --calibration "${_bench_calib}")
  endif()
  add_custom_command(
    OUTPUT "${_bench_models}/superpoint_fullsize_random_int8.onnx"
           "${_bench_models}/lightglue_fullsize_random_int8.onnx"
    COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/scripts/quantize_onnx.py" --force --quiet
            "${_bench_models}/superpoint_fullsize_random.onnx"
            "${_bench_models}/superpoint_fullsize_random_int8.onnx" ${_bench_calib_args}
    COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/scripts/quantize_onnx.py" --force --quiet
            "${_bench_models}/lightglue_fullsize_random.onnx"
            "${_bench_models}/lightglue_fullsize_random_int8.onnx"
    DEPENDS "${_bench_models}/manifest.json" "${PROJECT_SOURCE_DIR}/scripts/quantize_onnx.py"
    COMMENT "Quantising the benchmark SuperPoint and LightGlue models to int8"
    VERBATIM)
  add_custom_target(cairn_plugins_benchmark_models DEPENDS "${_bench_models}/manifest.json"
    "${_bench_models}/superpoint_fullsize_random_int8.onnx"
    "${_bench_models}/lightglue_fullsize_random_int8.onnx")
  add_dependencies(cairn_plugins_benchmark cairn_plugins_benchmark_models)
else()
  message(STATUS "cairn_plugins_benchmark: no models (needs /usr/bin/python3 with torch and ${_bench_weights})")
endif()

# cairn_bow_benchmark: bag-of-words place recognition (Describe, Query, vocabulary load; issue 12
# goals, docs/place_recognition.md).
cairn_add_benchmark(cairn_bow_benchmark
  SOURCES bow_benchmark.cc
  DEPS cairn::plugins cairn::plugin_bow opencv_imgcodecs benchmark::benchmark)
target_compile_definitions(cairn_bow_benchmark PRIVATE
  CAIRN_CONFIGURED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
