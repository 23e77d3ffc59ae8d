# Mask provider "onnx_segmentation": a semantic-segmentation ONNX model (input image [1,C,H,W],
# output class scores [1,K,h,w]) whose pixels of the configured dynamic classes are masked out
# (docs/dynamic.md). The session wrapper is cairn::onnx_runtime; without ONNX Runtime the plugin
# registers and reports itself unavailable when created.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc)
cairn_add_plugin(onnx_segmentation
  SOURCES src/onnx_segmentation.cc
  DEPS cairn::onnx_runtime opencv_core opencv_imgproc)
