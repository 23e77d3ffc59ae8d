// OnnxModel: a small ONNX Runtime session wrapper shared by the ONNX plugins (superpoint_lightglue,
// alike; library cairn::onnx_runtime, plugins/onnx_runtime/) (the only file that includes ORT's
// headers is its source, so this header builds without ONNX Runtime).
//
// - One process-wide Ort::Env (created on first use, logging at WARNING).
// - Session options: intra-op / inter-op thread counts, full graph optimisation, sequential
//   execution.
// - Discovers the model's input and output names, element types and shapes (-1 for a dynamic
//   dimension) and validates them against what the caller expects (Expect* below), with errors
//   that name the model file and the tensor.
// - Run() copies the requested outputs into owned Tensors (float32 or int64).
//
// Without ONNX Runtime (CAIRN_HAVE_ONNXRUNTIME undefined when cairn::onnx_runtime was built),
// OnnxRuntimeAvailable() is false and the constructor throws std::runtime_error carrying
// OnnxRuntimeUnavailableMessage(), which names scripts/install_onnxruntime.sh.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cairn::plugins::onnx_runtime {

// Whether the plugin was built against ONNX Runtime.
bool OnnxRuntimeAvailable();
// "ONNX Runtime is not available: run scripts/install_onnxruntime.sh and reconfigure ..." (empty
// when available).
std::string OnnxRuntimeUnavailableMessage();
// The ONNX Runtime version string ("1.29.0"), or "" when unavailable.
std::string OnnxRuntimeVersion();

enum class ElementType { kFloat32, kInt64, kOther };
const char* ToString(ElementType type);  // "float32", "int64", "other"

struct TensorInfo {
  std::string name;
  ElementType type = ElementType::kOther;
  std::string type_name;       // ONNX element type for messages ("float32", "float16", ...)
  std::vector<int64_t> shape;  // -1 for dynamic (symbolic) dimensions
};
// "[1,1,H?,W?]"-style text ("?" for dynamic dimensions): "[1,1,?,?]".
std::string ShapeToString(const std::vector<int64_t>& shape);

// An owned tensor (input or output). Exactly one of `floats` / `ints` holds data, per `type`.
struct Tensor {
  ElementType type = ElementType::kFloat32;
  std::vector<int64_t> shape;
  std::vector<float> floats;
  std::vector<int64_t> ints;

  int64_t NumElements() const;
  int64_t dim(int i) const { return shape.at(static_cast<std::size_t>(i)); }
};

struct OnnxModelOptions {
  int intra_op_threads = 2;  // threads inside one operator, >= 1
  int inter_op_threads = 1;  // threads across operators, >= 1
  // Whether the intra-op pool's threads spin-wait for work (ORT's
  // session.intra_op.allow_spinning). Off: they sleep between operators and between calls, so a
  // model call once per frame leaves the cores to the tracker's other threads; on a loaded
  // 2-core machine spinning cost int8 LightGlue 512 about 1.6x its CPU time.
  bool allow_spinning = false;
  void Check() const;  // throws std::invalid_argument naming the field
};

class OnnxModel {
 public:
  // Loads `path`. Throws std::invalid_argument when the file does not exist or is not a valid
  // model ("<path>: cannot load ONNX model: ..."), std::runtime_error when ONNX Runtime is not
  // available.
  explicit OnnxModel(const std::string& path, const OnnxModelOptions& options = {});
  ~OnnxModel();
  OnnxModel(const OnnxModel&) = delete;
  OnnxModel& operator=(const OnnxModel&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<TensorInfo>& inputs() const { return inputs_; }
  const std::vector<TensorInfo>& outputs() const { return outputs_; }
  // The input / output called `name`, or nullptr.
  const TensorInfo* FindInput(const std::string& name) const;
  const TensorInfo* FindOutput(const std::string& name) const;

  // Validation: throws std::invalid_argument "<path>: input 'image' ..." unless the model has an
  // input (output) `name` of element type `type` whose shape has `expected.size()` dimensions,
  // each equal to expected[i] or, when expected[i] == -1, anything (model dynamic or fixed).
  // Returns the model's TensorInfo.
  const TensorInfo& ExpectInput(const std::string& name, ElementType type,
                                const std::vector<int64_t>& expected) const;
  const TensorInfo& ExpectOutput(const std::string& name, ElementType type,
                                 const std::vector<int64_t>& expected) const;
  // Throws unless the model has exactly `count` inputs (outputs), listing what it has.
  void ExpectInputCount(std::size_t count) const;
  void ExpectOutputCount(std::size_t count) const;
  // "image: float32 [1,1,?,?]; ..." for messages.
  std::string DescribeInputs() const;
  std::string DescribeOutputs() const;

  // Runs the model on `inputs` (one per model input, in `input_names` order) and returns the
  // outputs `output_names` in that order. Throws std::runtime_error naming the model on an ONNX
  // Runtime failure, std::invalid_argument when an output is not float32/int64.
  std::vector<Tensor> Run(const std::vector<std::string>& input_names,
                          const std::vector<const Tensor*>& inputs,
                          const std::vector<std::string>& output_names);

 private:
  struct Impl;
  std::string path_;
  std::vector<TensorInfo> inputs_;
  std::vector<TensorInfo> outputs_;
  std::unique_ptr<Impl> impl_;
};

// What a plugin expects of its model: named tensors with element type and shape (-1: any size),
// and optionally the exact number of inputs / outputs (-1: not checked).
struct TensorSpec {
  std::string name;
  ElementType type = ElementType::kFloat32;
  std::vector<int64_t> shape;
};
struct ModelSignature {
  std::vector<TensorSpec> inputs;
  std::vector<TensorSpec> outputs;
  int input_count = -1;
  int output_count = -1;
};

// The session set-up of every ONNX plugin, written once: loads `path` with `intra_op_threads`
// (the other OnnxModelOptions at their defaults) and checks `signature` in this order: the input
// count, the named inputs, the output count, the named outputs (OnnxModel::Expect*, errors naming
// the file and the tensor).
std::unique_ptr<OnnxModel> OpenModel(const std::string& path, int intra_op_threads,
                                     const ModelSignature& signature = {});

}  // namespace cairn::plugins::onnx_runtime
