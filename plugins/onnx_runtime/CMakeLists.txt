# cairn::onnx_runtime: the ONNX Runtime session wrapper and the post-processing shared by the ONNX plugins
# (superpoint_lightglue, alike). Not a plugin itself; the plugins link it, not each other.
# Without ONNX Runtime it still builds and OnnxRuntimeAvailable() is false (the plugins then report
# themselves unavailable, naming scripts/install_onnxruntime.sh).
option(CAIRN_WITH_ONNXRUNTIME "Build the ONNX plugins against ONNX Runtime when found" ON)
if(CAIRN_WITH_ONNXRUNTIME)
  find_package(ONNXRuntime QUIET)
else()
  set(ONNXRuntime_FOUND FALSE)
endif()

# dense_features.{h,cc}: the post-processing the dense-map extractors share (simple_nms, resizing to
# the network size, mapping keypoints back to full resolution).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc)
cairn_add_library(onnx_runtime
  SOURCES src/onnx_model.cc src/dense_features.cc
  PUBLIC_DEPS opencv_core
  PRIVATE_DEPS opencv_imgproc)

if(ONNXRuntime_FOUND)
  message(STATUS "onnx_runtime: ONNX Runtime ${ONNXRuntime_VERSION} (${ONNXRuntime_LIBRARY})")
  target_link_libraries(cairn_onnx_runtime PRIVATE ONNXRuntime::ONNXRuntime)
  target_compile_definitions(cairn_onnx_runtime PRIVATE CAIRN_HAVE_ONNXRUNTIME=1)
  # Installed consumers find it again (cmake/CairnConfig.cmake.in).
  get_filename_component(_ort_root "${ONNXRuntime_INCLUDE_DIR}" DIRECTORY)
  set(CAIRN_ONNXRUNTIME_ROOT "${_ort_root}" CACHE INTERNAL "ONNX Runtime used by cairn::onnx_runtime")
  install(FILES "${PROJECT_SOURCE_DIR}/cmake/FindONNXRuntime.cmake"
          DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/Cairn")
  set(_have_ort ON)
else()
  set(_have_ort OFF)
  message(STATUS "onnx_runtime: ONNX Runtime not found, the ONNX plugins report themselves "
                 "unavailable (run scripts/install_onnxruntime.sh and reconfigure)")
endif()
set(CAIRN_HAVE_ONNXRUNTIME ${_have_ort} CACHE INTERNAL "cairn::onnx_runtime built with ONNX Runtime")
