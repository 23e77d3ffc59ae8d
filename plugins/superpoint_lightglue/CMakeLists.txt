# Plugin "superpoint_lightglue": SuperPoint extractor and LightGlue matcher on ONNX Runtime
# (docs/superpoint_lightglue.md). Without ONNX Runtime the plugin still builds and registers, and
# reports itself unavailable (naming scripts/install_onnxruntime.sh) when created.
option(CAIRN_WITH_ONNXRUNTIME "Build the superpoint_lightglue plugin against ONNX Runtime when found" ON)
if(CAIRN_WITH_ONNXRUNTIME)
  find_package(ONNXRuntime QUIET)
else()
  set(ONNXRuntime_FOUND FALSE)
endif()
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc)

cairn_add_plugin(superpoint_lightglue
  SOURCES
    src/onnx_model.cc
    src/superpoint_postprocess.cc
    src/superpoint.cc
    src/lightglue.cc
    src/plugin.cc
  DEPS opencv_core opencv_imgproc)

if(ONNXRuntime_FOUND)
  message(STATUS "superpoint_lightglue: ONNX Runtime ${ONNXRuntime_VERSION} (${ONNXRuntime_LIBRARY})")
  target_link_libraries(cairn_plugin_superpoint_lightglue PRIVATE ONNXRuntime::ONNXRuntime)
  target_compile_definitions(cairn_plugin_superpoint_lightglue PRIVATE CAIRN_HAVE_ONNXRUNTIME=1)
  # Installed consumers of cairn::plugins find it again (cmake/CairnConfig.cmake.in).
  get_filename_component(_sl_ort_root "${ONNXRuntime_INCLUDE_DIR}" DIRECTORY)
  set(CAIRN_ONNXRUNTIME_ROOT "${_sl_ort_root}" CACHE INTERNAL "ONNX Runtime used by superpoint_lightglue")
  install(FILES "${PROJECT_SOURCE_DIR}/cmake/FindONNXRuntime.cmake"
          DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/Cairn")
  set(_sl_have_ort ON)
else()
  set(_sl_have_ort OFF)
  message(STATUS "superpoint_lightglue: ONNX Runtime not found, the plugin reports itself "
                 "unavailable (run scripts/install_onnxruntime.sh and reconfigure)")
endif()
set(CAIRN_HAVE_ONNXRUNTIME ${_sl_have_ort} CACHE INTERNAL "superpoint_lightglue built with ONNX Runtime")
