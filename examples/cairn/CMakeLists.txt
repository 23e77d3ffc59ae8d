# The `cairn` command-line tool (CLI11 + nlohmann-json; Debian libcli11-dev, nlohmann-json3-dev).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgcodecs)

add_executable(cairn main.cc commands.cc sim_command.cc run_command.cc demo_command.cc vocab_command.cc)
target_link_libraries(cairn PRIVATE cairn::backend cairn::eval cairn::io cairn::sim cairn::system cairn::plugins cairn::plugin_bow opencv_imgcodecs CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_set_compile_options(cairn)
install(TARGETS cairn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The default ORB vocabulary (the bow plugin's `vocabulary: default`), trained from rendered
# images by scripts/train_default_vocabulary.sh (docs/place_recognition.md); installed into
# share/cairn/.
set(CAIRN_DEFAULT_VOCABULARY "${PROJECT_BINARY_DIR}/share/cairn/orb_vocabulary.cvoc")
# Part of the default build, trained once: only when the file is missing (delete it to retrain;
# about 2 minutes on 2 cores, most of it rendering). Not a rule on the cairn binary, which would
# retrain on every relink.
add_custom_target(cairn_default_vocabulary ALL
  COMMAND sh -c "[ -f \"$1\" ] || \"$2\" --cairn \"$3\" --out \"$1\"" sh
          "${CAIRN_DEFAULT_VOCABULARY}" "${PROJECT_SOURCE_DIR}/scripts/train_default_vocabulary.sh"
          $<TARGET_FILE:cairn>
  DEPENDS cairn
  COMMENT "Default ORB vocabulary (trained when missing: rendered worlds, k = 10, L = 6)"
  VERBATIM)
install(FILES "${CAIRN_DEFAULT_VOCABULARY}" DESTINATION ${CMAKE_INSTALL_DATADIR}/cairn OPTIONAL)

# Its command-line tests (exit status and printed line) are in tests/examples/CMakeLists.txt.
