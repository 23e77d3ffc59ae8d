cmake_minimum_required(VERSION 3.25)
project(Cairn VERSION 0.1.0 LANGUAGES CXX)

# ---- Options -------------------------------------------------------------------------------------
option(CAIRN_BUILD_TESTS "Build the GoogleTest suite and register it with CTest" ON)
option(CAIRN_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks and benchmark drivers" ON)
option(CAIRN_BUILD_EXAMPLES "Build the command-line tool and API examples" ON)
option(CAIRN_ENABLE_ASAN "Instrument everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CAIRN_ENABLE_TSAN "Instrument everything with ThreadSanitizer (not with CAIRN_ENABLE_ASAN)" OFF)
option(CAIRN_BUILD_FUZZERS "Build the libFuzzer targets of fuzz/ (clang; instruments every target with ASan+UBSan and coverage)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CAIRN_CCACHE ccache)
if(CAIRN_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CAIRN_CCACHE}")
endif()

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(CairnHelpers)

# ---- Dependencies --------------------------------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)

if(CAIRN_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(CAIRN_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# ---- Modules (see DESIGN.md for the allowed dependency direction) --------------------------------
add_subdirectory(core)
add_subdirectory(factors)
add_subdirectory(backend)
add_subdirectory(io)
add_subdirectory(eval)
add_subdirectory(frontend)
add_subdirectory(plugins)
add_subdirectory(sim)
add_subdirectory(system)

if(CAIRN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# The reader entry points and their corpus replay test; the libFuzzer targets with CAIRN_BUILD_FUZZERS.
add_subdirectory(fuzz)
if(CAIRN_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(CAIRN_BUILD_EXAMPLES)
  add_subdirectory(examples/cairn)
endif()

# ---- Install / export ----------------------------------------------------------------------------
include(CMakePackageConfigHelpers)
set(CAIRN_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/Cairn")
install(EXPORT CairnTargets NAMESPACE cairn:: DESTINATION "${CAIRN_CMAKE_DIR}")
configure_package_config_file(cmake/CairnConfig.cmake.in "${PROJECT_BINARY_DIR}/CairnConfig.cmake"
                              INSTALL_DESTINATION "${CAIRN_CMAKE_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/CairnConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/CairnConfig.cmake" "${PROJECT_BINARY_DIR}/CairnConfigVersion.cmake"
        DESTINATION "${CAIRN_CMAKE_DIR}")
