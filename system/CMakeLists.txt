# cairn::system: the System facade (tracker + smoother, real-time or deterministic) and its
# YAML-bound options.
find_package(Threads REQUIRED)
cairn_add_library(system
  SOURCES
    src/config.cc
    src/dataset_runner.cc
    src/dynamic_run.cc
    src/system.cc
    src/system_loops.cc
    src/inertial_stage.cc
  PUBLIC_DEPS cairn::frontend cairn::backend cairn::io cairn::eval cairn::sim cairn::plugins
              Threads::Threads)
# summary.json (header-only; not part of the installed link interface).
find_package(nlohmann_json 3 CONFIG REQUIRED)
target_link_libraries(cairn_system PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
# The dynamic stage's debug images (src/dynamic_run.cc).
find_package(OpenCV 4.6 REQUIRED COMPONENTS imgcodecs)
target_link_libraries(cairn_system PRIVATE opencv_imgcodecs)
