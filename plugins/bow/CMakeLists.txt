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
