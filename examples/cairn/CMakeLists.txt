# The `cairn` command-line tool (CLI11 + nlohmann-json; Debian libcli11-dev, nlohmann-json3-dev).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_executable(cairn main.cc commands.cc sim_command.cc run_command.cc demo_command.cc)
target_link_libraries(cairn PRIVATE cairn::backend cairn::eval cairn::io cairn::sim cairn::system CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_set_compile_options(cairn)
install(TARGETS cairn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Its command-line tests (exit status and printed line) are in tests/examples/CMakeLists.txt.
