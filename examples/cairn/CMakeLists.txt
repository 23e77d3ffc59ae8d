# The `cairn` command-line tool (CLI11 + nlohmann-json; Debian libcli11-dev, nlohmann-json3-dev).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgcodecs)

add_executable(cairn main.cc commands.cc sim_command.cc run_command.cc demo_command.cc vocab_command.cc)
target_link_libraries(cairn PRIVATE cairn::backend cairn::eval cairn::io cairn::sim cairn::system cairn::plugins cairn::plugin_bow opencv_imgcodecs CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_set_compile_options(cairn)
install(TARGETS cairn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The default ORB vocabulary, trained from rendered images by scripts/train_default_vocabulary.sh
# (docs/place_recognition.md; a few minutes on 2 cores, so not part of ALL):
#   cmake --build build --target cairn_default_vocabulary
# installs into share/cairn/ when it has been built.
set(CAIRN_DEFAULT_VOCABULARY "${PROJECT_BINARY_DIR}/share/cairn/orb_vocabulary.cvoc")
add_custom_command(
  OUTPUT "${CAIRN_DEFAULT_VOCABULARY}"
  COMMAND "${PROJECT_SOURCE_DIR}/scripts/train_default_vocabulary.sh" --cairn $<TARGET_FILE:cairn>
          --out "${CAIRN_DEFAULT_VOCABULARY}" --force
  DEPENDS cairn "${PROJECT_SOURCE_DIR}/scripts/train_default_vocabulary.sh"
  COMMENT "Training the default ORB vocabulary (rendered worlds, k = 10, L = 6)"
  VERBATIM)
add_custom_target(cairn_default_vocabulary DEPENDS "${CAIRN_DEFAULT_VOCABULARY}")
install(FILES "${CAIRN_DEFAULT_VOCABULARY}" DESTINATION ${CMAKE_INSTALL_DATADIR}/cairn OPTIONAL)

# Its command-line tests (exit status and printed line) are in tests/examples/CMakeLists.txt.
