# Plugin "alike": ALIKE keypoints and descriptors (real published weights, exported to ONNX by
# scripts/export_alike.py) on ONNX Runtime, with a mutual-nearest-neighbour matcher
# (docs/alike.md). The session wrapper is cairn::onnx_runtime (plugins/onnx_runtime/). Without
# ONNX Runtime the plugin builds and registers, and reports itself unavailable when created.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc)

cairn_add_plugin(alike
  SOURCES
    src/alike_extractor.cc
    src/alike_matcher.cc
    src/alike_plugin.cc
  DEPS cairn::onnx_runtime opencv_core opencv_imgproc)
