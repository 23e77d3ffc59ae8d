# Tests of the feature plugins in plugins/ (one block per plugin).

# superpoint_lightglue: its test models (seeded random SuperPoint/LightGlue-shaped ONNX files and
# golden tensors) are generated into the build tree by scripts/export_test_models.py, which needs
# Debian's python3-onnx and python3-numpy (/usr/bin/python3: a pyenv `python3` may lack them).
# Without them the model tests skip with the reason.
find_package(nlohmann_json 3 CONFIG REQUIRED)
# ONNX Runtime's one-time allocations show as leaks under ASan: the same suppressions for all.
set(_ort_env "")
if(CAIRN_ENABLE_ASAN)
  set(_ort_env ENV_SET "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/superpoint_lightglue_lsan.supp")
endif()
set(_sl_models "${CMAKE_CURRENT_BINARY_DIR}/superpoint_lightglue_models")
set(_sl_reason "")
set(_sl_python /usr/bin/python3)
if(NOT EXISTS ${_sl_python})
  set(_sl_reason "/usr/bin/python3 not found")
else()
  execute_process(COMMAND ${_sl_python} -c "import onnx, numpy" RESULT_VARIABLE _sl_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(NOT _sl_rc EQUAL 0)
    set(_sl_reason "/usr/bin/python3 lacks onnx/numpy: apt-get install python3-onnx python3-numpy")
  endif()
endif()
cairn_add_test(plugins superpoint_lightglue SOURCES superpoint_lightglue_test.cc
               DEPS cairn::plugin_superpoint_lightglue cairn::plugins nlohmann_json::nlohmann_json
                    opencv_imgproc
               ${_ort_env})
target_compile_definitions(test_plugins_superpoint_lightglue PRIVATE
  CAIRN_SL_TEST_MODELS_DIR="${_sl_models}" CAIRN_SL_TEST_MODELS_REASON="${_sl_reason}")
if(_sl_reason STREQUAL "")
  add_custom_command(
    OUTPUT "${_sl_models}/manifest.json"
    COMMAND ${_sl_python} "${PROJECT_SOURCE_DIR}/scripts/export_test_models.py" --out "${_sl_models}"
    DEPENDS "${PROJECT_SOURCE_DIR}/scripts/export_test_models.py"
    COMMENT "Generating the superpoint_lightglue test models"
    VERBATIM)
  # Their int8 versions (scripts/quantize_onnx.py, default synthetic calibration): <key>_int8.onnx.
  set(_sl_int8 "")
  set(_sl_int8_commands "")
  foreach(_m superpoint_end2end superpoint_raw lightglue_random lightglue_identity)
    list(APPEND _sl_int8 "${_sl_models}/${_m}_int8.onnx")
    list(APPEND _sl_int8_commands COMMAND ${_sl_python} "${PROJECT_SOURCE_DIR}/scripts/quantize_onnx.py"
         --force --quiet "${_sl_models}/${_m}.onnx" "${_sl_models}/${_m}_int8.onnx")
  endforeach()
  add_custom_command(
    OUTPUT ${_sl_int8}
    ${_sl_int8_commands}
    DEPENDS "${_sl_models}/manifest.json" "${PROJECT_SOURCE_DIR}/scripts/quantize_onnx.py"
    COMMENT "Quantising the superpoint_lightglue test models to int8"
    VERBATIM)
  add_custom_target(cairn_superpoint_lightglue_test_models DEPENDS "${_sl_models}/manifest.json" ${_sl_int8})
  add_dependencies(test_plugins_superpoint_lightglue cairn_superpoint_lightglue_test_models)
else()
  message(STATUS "superpoint_lightglue tests: no test models (${_sl_reason})")
endif()

# The int8 test models (above) through the real plugin against fp32, and the quantiser's errors.
cairn_add_test(plugins superpoint_lightglue_int8 SOURCES superpoint_lightglue_int8_test.cc
               DEPS cairn::plugin_superpoint_lightglue cairn::plugins nlohmann_json::nlohmann_json
               ${_ort_env})
target_compile_definitions(test_plugins_superpoint_lightglue_int8 PRIVATE
  CAIRN_SL_TEST_MODELS_DIR="${_sl_models}" CAIRN_SL_TEST_MODELS_REASON="${_sl_reason}"
  CAIRN_SL_PYTHON="${_sl_python}" CAIRN_QUANTIZE_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/quantize_onnx.py")
if(TARGET cairn_superpoint_lightglue_test_models)
  add_dependencies(test_plugins_superpoint_lightglue_int8 cairn_superpoint_lightglue_test_models)
endif()

# alike: the ONNX export of the published ALIKE weights and its golden output, written into the
# build tree by scripts/export_alike.py (Debian python3-torch, python3-pil). Without them the
# ALIKE tests skip with the reason.
set(_alike_models "${CMAKE_CURRENT_BINARY_DIR}/alike_models")
set(_alike_reason "")
if(NOT EXISTS /usr/bin/python3)
  set(_alike_reason "/usr/bin/python3 not found")
else()
  execute_process(COMMAND /usr/bin/python3 -c "import torch, PIL" RESULT_VARIABLE _alike_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(NOT _alike_rc EQUAL 0)
    set(_alike_reason "/usr/bin/python3 lacks torch/PIL: apt-get install python3-torch python3-pil")
  endif()
endif()
set(_alike_data "${PROJECT_SOURCE_DIR}/../shared/data")
foreach(_f feature_weights_aliked_alike/alike/alike-t.pth kitti_odometry_00_first_frames/image_0/000000.png)
  if(_alike_reason STREQUAL "" AND NOT EXISTS "${_alike_data}/${_f}")
    set(_alike_reason "${_alike_data}/${_f} not found")
  endif()
endforeach()
cairn_add_test(plugins alike SOURCES alike_test.cc
               DEPS cairn::plugin_alike cairn::plugins nlohmann_json::nlohmann_json
                    opencv_imgproc opencv_imgcodecs opencv_calib3d
               ${_ort_env})
target_compile_definitions(test_plugins_alike PRIVATE
  CAIRN_ALIKE_MODELS_DIR="${_alike_models}" CAIRN_ALIKE_MODELS_REASON="${_alike_reason}")
if(_alike_reason STREQUAL "")
  add_custom_command(
    OUTPUT "${_alike_models}/manifest.json"
    COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/scripts/export_alike.py" --out "${_alike_models}"
            --data "${_alike_data}" --models t
    DEPENDS "${PROJECT_SOURCE_DIR}/scripts/export_alike.py"
    COMMENT "Exporting ALIKE-t (published weights) to ONNX"
    VERBATIM)
  add_custom_target(cairn_alike_models DEPENDS "${_alike_models}/manifest.json")
  add_dependencies(test_plugins_alike cairn_alike_models)
else()
  message(STATUS "alike tests: no ALIKE model (${_alike_reason})")
endif()

# The whole pipeline with each plugin, chosen only by configuration (needs both models above).
cairn_add_test(plugins feature_switch SOURCES feature_switch_test.cc DEPS cairn::system
               ${_ort_env})
target_compile_definitions(test_plugins_feature_switch PRIVATE
  CAIRN_SL_TEST_MODELS_DIR="${_sl_models}" CAIRN_SL_TEST_MODELS_REASON="${_sl_reason}"
  CAIRN_ALIKE_MODELS_DIR="${_alike_models}" CAIRN_ALIKE_MODELS_REASON="${_alike_reason}")
foreach(_models cairn_superpoint_lightglue_test_models cairn_alike_models)
  if(TARGET ${_models})
    add_dependencies(test_plugins_feature_switch ${_models})
  endif()
endforeach()

# bow: bag-of-words place recognition (vocabulary, files, database; docs/place_recognition.md).
cairn_add_test(plugins bow_vocabulary SOURCES bow_vocabulary_test.cc DEPS cairn::plugin_bow)
cairn_add_test(plugins bow_files SOURCES bow_files_test.cc DEPS cairn::plugin_bow)
cairn_add_test(plugins bow_database SOURCES bow_database_test.cc DEPS cairn::plugin_bow cairn::plugins)

# Mask providers (frontend/mask_provider.h): ground_truth_mask, and onnx_segmentation on tiny models
# generated by scripts/export_segmentation_test_models.py (Debian's python3-onnx; without it, or
# without ONNX Runtime, the model cases skip with the reason).
set(_seg_models "${CMAKE_CURRENT_BINARY_DIR}/segmentation_models")
cairn_add_test(plugins mask_providers SOURCES mask_providers_test.cc
               DEPS cairn::plugin_onnx_segmentation cairn::plugins opencv_imgproc ${_ort_env})
target_compile_definitions(test_plugins_mask_providers PRIVATE
  CAIRN_SEG_TEST_MODELS_DIR="${_seg_models}" CAIRN_SEG_TEST_MODELS_REASON="${_sl_reason}")
if(_sl_reason STREQUAL "")
  add_custom_command(
    OUTPUT "${_seg_models}/segmentation_bands.onnx" "${_seg_models}/segmentation_rgb.onnx"
           "${_seg_models}/segmentation_flat.onnx"
    COMMAND ${_sl_python} "${PROJECT_SOURCE_DIR}/scripts/export_segmentation_test_models.py"
            --out "${_seg_models}"
    DEPENDS "${PROJECT_SOURCE_DIR}/scripts/export_segmentation_test_models.py"
    COMMENT "Generating the segmentation test models"
    VERBATIM)
  add_custom_target(cairn_segmentation_test_models
    DEPENDS "${_seg_models}/segmentation_bands.onnx" "${_seg_models}/segmentation_rgb.onnx"
            "${_seg_models}/segmentation_flat.onnx")
  add_dependencies(test_plugins_mask_providers cairn_segmentation_test_models)
endif()
