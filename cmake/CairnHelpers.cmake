# Helpers shared by all Cairn modules.
#
#   cairn_add_library(<module> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
#     Builds target cairn_<module> with alias cairn::<module>. Headers live in
#     <module>/include/cairn/<module>/ and are installed under include/cairn/<module>/.
#
#   cairn_add_test(<module> <name> SOURCES ... [DEPS ...] [ENV_SET VAR=VALUE])
#     Builds a GoogleTest executable test_<module>_<name> and registers each of its cases with
#     CTest as <module>/<name>.<Suite>.<Case> (gtest_discover_tests, listed after the build), so a
#     skipped case shows as skipped. Every case gets CAIRN_SOURCE_DIR in its environment; ENV_SET
#     sets one more variable (ENVIRONMENT_MODIFICATION, e.g. LSAN_OPTIONS under ASan).
#
#   cairn_add_test_module_targets()
#     After all tests: targets cairn_tests_<module> that build one module's test executables.
#
#   cairn_add_benchmark(<name> SOURCES ... [DEPS ...])
#     Builds a Google Benchmark executable.

include(GoogleTest)

if(CAIRN_ENABLE_ASAN AND CAIRN_ENABLE_TSAN)
  message(FATAL_ERROR "CAIRN_ENABLE_ASAN and CAIRN_ENABLE_TSAN are mutually exclusive")
endif()

# CAIRN_ENABLE_TSAN instruments the targets whose names match CAIRN_TSAN_TARGETS (default: all).
# CI instruments the threaded modules and the tests only and leaves the rest (pure maths, readers)
# at the plain Release flags, so that they come from the ccache of the normal build.
set(CAIRN_TSAN_TARGETS ".*" CACHE STRING "Regular expression of the targets that TSan instruments")

if(CAIRN_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CAIRN_BUILD_FUZZERS needs clang (libFuzzer): configure with CXX=clang++")
endif()

# The sanitizer flags of every Cairn target, and what its users must link.
function(cairn_set_sanitizer_options target)
  if(CAIRN_BUILD_FUZZERS)
    # Coverage for libFuzzer in every target; the fuzzers link -fsanitize=fuzzer (fuzz/).
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  if(CAIRN_ENABLE_ASAN)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
    # Eigen turns its hand-made aligned allocator on under ASan; Ceres (not instrumented) uses
    # plain malloc, and Eigen objects cross that boundary. glibc's malloc is 16-byte aligned.
    target_compile_definitions(${target} PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  elseif(CAIRN_ENABLE_TSAN)
    if(target MATCHES "${CAIRN_TSAN_TARGETS}")
      # -O1 -g1 (after the build type's flags): the usual TSan set-up, line numbers in reports.
      target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer -O1 -g1)
    endif()
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
endfunction()

function(cairn_set_compile_options target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  cairn_set_sanitizer_options(${target})
endfunction()

function(cairn_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target cairn_${module})
  add_library(${target} ${ARG_SOURCES})
  add_library(cairn::${module} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${module} OUTPUT_NAME cairn_${module})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  cairn_set_compile_options(${target})
  if(CAIRN_ENABLE_ASAN)
    target_link_options(${target} INTERFACE -fsanitize=address,undefined)
  elseif(CAIRN_ENABLE_TSAN)
    target_link_options(${target} INTERFACE -fsanitize=thread)
  endif()
  install(TARGETS ${target} EXPORT CairnTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/include")  # a plugin may have no public headers
    install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
endfunction()

function(cairn_add_test module name)
  cmake_parse_arguments(ARG "" "ENV_SET" "SOURCES;DEPS" ${ARGN})
  set(target test_${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} cairn_test_common cairn_test_main GTest::gmock GTest::gtest)
  cairn_set_compile_options(${target})
  set_property(GLOBAL APPEND PROPERTY CAIRN_TEST_MODULES ${module})
  set_property(GLOBAL APPEND PROPERTY CAIRN_TESTS_${module} ${target})
  # gtest_discover_tests drops ';' inside property values: one variable per property.
  set(properties ENVIRONMENT "CAIRN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(ARG_ENV_SET)
    string(REGEX REPLACE "^([^=]+)=(.*)$" "\\1=set:\\2" modification "${ARG_ENV_SET}")
    list(APPEND properties ENVIRONMENT_MODIFICATION "${modification}")
  endif()
  # Cases run where the executable is (the build tree), never in the source tree. Listing the
  # cases runs the executable after each build (sanitizer builds: a few seconds at most).
  gtest_discover_tests(${target} TEST_PREFIX "${module}/${name}."
                       WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
                       DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()

# One target per test module, cairn_tests_<module>, building that module's test executables
# (e.g. `ninja cairn_tests_system` before `ctest -R '^system/'`). Call once after all tests.
function(cairn_add_test_module_targets)
  get_property(modules GLOBAL PROPERTY CAIRN_TEST_MODULES)
  list(REMOVE_DUPLICATES modules)
  foreach(module ${modules})
    get_property(targets GLOBAL PROPERTY CAIRN_TESTS_${module})
    add_custom_target(cairn_tests_${module} DEPENDS ${targets})
  endforeach()
endfunction()

function(cairn_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  cairn_set_compile_options(${name})
endfunction()
