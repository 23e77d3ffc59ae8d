// The ONNX Runtime session wrapper now lives in cairn::onnx_runtime
// (cairn/plugins/onnx_runtime/onnx_model.h, shared with the alike plugin); these names keep the
// superpoint_lightglue spellings working.
#pragma once

#include "cairn/plugins/onnx_runtime/onnx_model.h"

namespace cairn::plugins::superpoint_lightglue {

using onnx_runtime::ElementType;
using onnx_runtime::OnnxModel;
using onnx_runtime::OnnxModelOptions;
using onnx_runtime::OnnxRuntimeAvailable;
using onnx_runtime::OnnxRuntimeUnavailableMessage;
using onnx_runtime::OnnxRuntimeVersion;
using onnx_runtime::ShapeToString;
using onnx_runtime::Tensor;
using onnx_runtime::TensorInfo;
using onnx_runtime::ToString;

}  // namespace cairn::plugins::superpoint_lightglue
