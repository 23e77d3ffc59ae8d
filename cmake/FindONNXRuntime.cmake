# FindONNXRuntime
# ---------------
# Finds the ONNX Runtime C/C++ API (headers onnxruntime_cxx_api.h, library libonnxruntime).
#
# Search order:
#   1. ${PROJECT_SOURCE_DIR}/third_party/onnxruntime   (what scripts/install_onnxruntime.sh installs)
#   2. ONNXRUNTIME_ROOT (CMake variable or environment variable): a folder with include/ and lib/
#      (e.g. an extracted onnxruntime-linux-x64-<version>.tgz release)
#   3. the system paths (include/onnxruntime/ or include/ and the library dirs)
#
# Result:
#   ONNXRuntime_FOUND, ONNXRuntime_INCLUDE_DIR, ONNXRuntime_LIBRARY, ONNXRuntime_VERSION (if known)
#   imported target ONNXRuntime::ONNXRuntime
#
# Without ONNX Runtime the project still configures and builds; the SuperPoint/LightGlue plugin then
# reports itself unavailable and names scripts/install_onnxruntime.sh.

set(_cairn_ort_hints "")
if(DEFINED PROJECT_SOURCE_DIR)
  list(APPEND _cairn_ort_hints "${PROJECT_SOURCE_DIR}/third_party/onnxruntime")
endif()
if(ONNXRUNTIME_ROOT)
  list(APPEND _cairn_ort_hints "${ONNXRUNTIME_ROOT}")
endif()
if(DEFINED ENV{ONNXRUNTIME_ROOT})
  list(APPEND _cairn_ort_hints "$ENV{ONNXRUNTIME_ROOT}")
endif()

# The hints first (NO_DEFAULT_PATH), then the system.
find_path(ONNXRuntime_INCLUDE_DIR NAMES onnxruntime_cxx_api.h
          HINTS ${_cairn_ort_hints} PATH_SUFFIXES include include/onnxruntime NO_DEFAULT_PATH)
find_path(ONNXRuntime_INCLUDE_DIR NAMES onnxruntime_cxx_api.h PATH_SUFFIXES onnxruntime)
find_library(ONNXRuntime_LIBRARY NAMES onnxruntime
             HINTS ${_cairn_ort_hints} PATH_SUFFIXES lib lib64 NO_DEFAULT_PATH)
find_library(ONNXRuntime_LIBRARY NAMES onnxruntime)

if(ONNXRuntime_INCLUDE_DIR AND EXISTS "${ONNXRuntime_INCLUDE_DIR}/onnxruntime_c_api.h")
  file(STRINGS "${ONNXRuntime_INCLUDE_DIR}/onnxruntime_c_api.h" _cairn_ort_api
       REGEX "^#define ORT_API_VERSION [0-9]+")
  if(_cairn_ort_api MATCHES "ORT_API_VERSION ([0-9]+)")
    set(ONNXRuntime_API_VERSION "${CMAKE_MATCH_1}")
    # The C API version is the minor version of the 1.x release.
    set(ONNXRuntime_VERSION "1.${CMAKE_MATCH_1}")
  endif()
endif()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(ONNXRuntime
  REQUIRED_VARS ONNXRuntime_LIBRARY ONNXRuntime_INCLUDE_DIR
  VERSION_VAR ONNXRuntime_VERSION)

if(ONNXRuntime_FOUND AND NOT TARGET ONNXRuntime::ONNXRuntime)
  add_library(ONNXRuntime::ONNXRuntime SHARED IMPORTED)
  set_target_properties(ONNXRuntime::ONNXRuntime PROPERTIES
    IMPORTED_LOCATION "${ONNXRuntime_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${ONNXRuntime_INCLUDE_DIR}")
endif()
mark_as_advanced(ONNXRuntime_INCLUDE_DIR ONNXRuntime_LIBRARY)
unset(_cairn_ort_hints)
unset(_cairn_ort_api)
