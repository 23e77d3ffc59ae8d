# Plugin "superpoint_lightglue": SuperPoint extractor and LightGlue matcher on ONNX Runtime
# (docs/superpoint_lightglue.md). The session wrapper is cairn::onnx_runtime (plugins/onnx_runtime/,
# shared with the alike plugin). Without ONNX Runtime the plugin still builds and registers, and
# reports itself unavailable (naming scripts/install_onnxruntime.sh) when created.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc)

cairn_add_plugin(superpoint_lightglue
  SOURCES
    src/superpoint_postprocess.cc
    src/superpoint.cc
    src/lightglue.cc
    src/plugin.cc
  DEPS cairn::onnx_runtime opencv_core opencv_imgproc)
