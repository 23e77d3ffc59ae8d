# Plugin "bow": bag-of-words place recognition (a PlaceRecognizer): vocabulary tree training,
# Cairn/DBoW2/DBoW3/ORB-SLAM vocabulary files, TF-IDF, L1 score, inverted-index database
# (docs/place_recognition.md).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core)
find_package(ZLIB REQUIRED)

cairn_add_plugin(bow
  SOURCES
    src/bow_database.cc
    src/bow_place_recognizer.cc
    src/bow_plugin.cc
    src/vocabulary.cc
    src/vocabulary_import.cc
    src/vocabulary_io.cc
    src/vocabulary_training.cc
  DEPS opencv_core ZLIB::ZLIB)

# The default ORB vocabulary (vocabulary: default): trained by the default build when missing
# (examples/cairn/CMakeLists.txt, target cairn_default_vocabulary), installed into share/cairn/.
include(GNUInstallDirs)
target_compile_definitions(cairn_plugin_bow PRIVATE
  CAIRN_BUILD_VOCABULARY="${PROJECT_BINARY_DIR}/share/cairn/orb_vocabulary.cvoc"
  CAIRN_INSTALL_VOCABULARY="${CMAKE_INSTALL_FULL_DATADIR}/cairn/orb_vocabulary.cvoc")
