#include "cairn/plugins/onnx_runtime/onnx_model.h"

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#ifdef CAIRN_HAVE_ONNXRUNTIME
#include <onnxruntime_cxx_api.h>
#endif

namespace cairn::plugins::onnx_runtime {

const char* ToString(ElementType type) {
  switch (type) {
    case ElementType::kFloat32:
      return "float32";
    case ElementType::kInt64:
      return "int64";
    case ElementType::kOther:
      break;
  }
  return "other";
}

std::string ShapeToString(const std::vector<int64_t>& shape) {
  std::ostringstream s;
  s << '[';
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s << ',';
    if (shape[i] < 0) {
      s << '?';
    } else {
      s << shape[i];
    }
  }
  s << ']';
  return s.str();
}

int64_t Tensor::NumElements() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

void OnnxModelOptions::Check() const {
  if (intra_op_threads < 1) {
    throw std::invalid_argument("OnnxModelOptions::intra_op_threads must be >= 1, got " +
                                std::to_string(intra_op_threads));
  }
  if (inter_op_threads < 1) {
    throw std::invalid_argument("OnnxModelOptions::inter_op_threads must be >= 1, got " +
                                std::to_string(inter_op_threads));
  }
}

std::unique_ptr<OnnxModel> OpenModel(const std::string& path, int intra_op_threads,
                                     const ModelSignature& signature) {
  OnnxModelOptions options;
  options.intra_op_threads = intra_op_threads;
  auto model = std::make_unique<OnnxModel>(path, options);
  if (signature.input_count >= 0) model->ExpectInputCount(signature.input_count);
  for (const TensorSpec& t : signature.inputs) model->ExpectInput(t.name, t.type, t.shape);
  if (signature.output_count >= 0) model->ExpectOutputCount(signature.output_count);
  for (const TensorSpec& t : signature.outputs) model->ExpectOutput(t.name, t.type, t.shape);
  return model;
}

namespace {

const TensorInfo* Find(const std::vector<TensorInfo>& infos, const std::string& name) {
  for (const TensorInfo& info : infos) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

std::string Describe(const std::vector<TensorInfo>& infos) {
  std::string text;
  for (const TensorInfo& info : infos) {
    if (!text.empty()) text += "; ";
    text += info.name + ": " + info.type_name + " " + ShapeToString(info.shape);
  }
  return text.empty() ? "(none)" : text;
}

const TensorInfo& Expect(const std::string& path, const char* kind,
                         const std::vector<TensorInfo>& infos, const std::string& name,
                         ElementType type, const std::vector<int64_t>& expected) {
  const TensorInfo* info = Find(infos, name);
  const std::string want = std::string(ToString(type)) + " " + ShapeToString(expected);
  if (info == nullptr) {
    throw std::invalid_argument(path + ": the model has no " + kind + " '" + name + "' (expected " +
                                want + "; it has " + Describe(infos) + ")");
  }
  bool ok = info->type == type && info->shape.size() == expected.size();
  for (std::size_t i = 0; ok && i < expected.size(); ++i) {
    ok = expected[i] < 0 || info->shape[i] < 0 || info->shape[i] == expected[i];
  }
  if (!ok) {
    throw std::invalid_argument(path + ": " + kind + " '" + name + "' is " + info->type_name + " " +
                                ShapeToString(info->shape) + ", expected " + want);
  }
  return *info;
}

}  // namespace

const TensorInfo* OnnxModel::FindInput(const std::string& name) const {
  return Find(inputs_, name);
}
const TensorInfo* OnnxModel::FindOutput(const std::string& name) const {
  return Find(outputs_, name);
}
const TensorInfo& OnnxModel::ExpectInput(const std::string& name, ElementType type,
                                         const std::vector<int64_t>& expected) const {
  return Expect(path_, "input", inputs_, name, type, expected);
}
const TensorInfo& OnnxModel::ExpectOutput(const std::string& name, ElementType type,
                                          const std::vector<int64_t>& expected) const {
  return Expect(path_, "output", outputs_, name, type, expected);
}
void OnnxModel::ExpectInputCount(std::size_t count) const {
  if (inputs_.size() != count) {
    throw std::invalid_argument(path_ + ": expected " + std::to_string(count) +
                                " model inputs, the model has " + DescribeInputs());
  }
}
void OnnxModel::ExpectOutputCount(std::size_t count) const {
  if (outputs_.size() != count) {
    throw std::invalid_argument(path_ + ": expected " + std::to_string(count) +
                                " model outputs, the model has " + DescribeOutputs());
  }
}
std::string OnnxModel::DescribeInputs() const { return Describe(inputs_); }
std::string OnnxModel::DescribeOutputs() const { return Describe(outputs_); }

#ifdef CAIRN_HAVE_ONNXRUNTIME

bool OnnxRuntimeAvailable() { return true; }
std::string OnnxRuntimeUnavailableMessage() { return ""; }
std::string OnnxRuntimeVersion() { return Ort::GetVersionString(); }

namespace {

Ort::Env& Environment() {
  static Ort::Env env(ORT_LOGGING_LEVEL_WARNING, "cairn");
  return env;
}

const char* OrtTypeName(ONNXTensorElementDataType type) {
  switch (type) {
    case ONNX_TENSOR_ELEMENT_DATA_TYPE_FLOAT:
      return "float32";
    case ONNX_TENSOR_ELEMENT_DATA_TYPE_INT64:
      return "int64";
    case ONNX_TENSOR_ELEMENT_DATA_TYPE_FLOAT16:
      return "float16";
    case ONNX_TENSOR_ELEMENT_DATA_TYPE_DOUBLE:
      return "float64";
    case ONNX_TENSOR_ELEMENT_DATA_TYPE_INT32:
      return "int32";
    case ONNX_TENSOR_ELEMENT_DATA_TYPE_UINT8:
      return "uint8";
    case ONNX_TENSOR_ELEMENT_DATA_TYPE_BOOL:
      return "bool";
    default:
      return "other";
  }
}

ElementType FromOrt(ONNXTensorElementDataType type) {
  if (type == ONNX_TENSOR_ELEMENT_DATA_TYPE_FLOAT) return ElementType::kFloat32;
  if (type == ONNX_TENSOR_ELEMENT_DATA_TYPE_INT64) return ElementType::kInt64;
  return ElementType::kOther;
}

TensorInfo MakeInfo(const std::string& name, const Ort::TypeInfo& type_info) {
  TensorInfo info;
  info.name = name;
  if (type_info.GetONNXType() != ONNX_TYPE_TENSOR) {
    info.type_name = "non-tensor";
    return info;
  }
  auto tensor = type_info.GetTensorTypeAndShapeInfo();
  info.type = FromOrt(tensor.GetElementType());
  info.type_name = OrtTypeName(tensor.GetElementType());
  info.shape = tensor.GetShape();
  for (int64_t& d : info.shape) {
    if (d < 0) d = -1;
  }
  return info;
}

}  // namespace

struct OnnxModel::Impl {
  Ort::Session session{nullptr};
  Ort::MemoryInfo memory = Ort::MemoryInfo::CreateCpu(OrtArenaAllocator, OrtMemTypeDefault);
};

OnnxModel::OnnxModel(const std::string& path, const OnnxModelOptions& options)
    : path_(path), impl_(std::make_unique<Impl>()) {
  options.Check();
  if (!std::ifstream(path).good()) {
    throw std::invalid_argument(path + ": cannot open ONNX model file");
  }
  Ort::SessionOptions session_options;
  session_options.SetIntraOpNumThreads(options.intra_op_threads);
  session_options.SetInterOpNumThreads(options.inter_op_threads);
  session_options.SetExecutionMode(ExecutionMode::ORT_SEQUENTIAL);
  session_options.SetGraphOptimizationLevel(GraphOptimizationLevel::ORT_ENABLE_ALL);
  session_options.AddConfigEntry("session.intra_op.allow_spinning",
                                 options.allow_spinning ? "1" : "0");
  try {
    impl_->session = Ort::Session(Environment(), path.c_str(), session_options);
  } catch (const Ort::Exception& e) {
    throw std::invalid_argument(path + ": cannot load ONNX model: " + e.what());
  }
  Ort::AllocatorWithDefaultOptions allocator;
  for (std::size_t i = 0; i < impl_->session.GetInputCount(); ++i) {
    inputs_.push_back(MakeInfo(impl_->session.GetInputNameAllocated(i, allocator).get(),
                               impl_->session.GetInputTypeInfo(i)));
  }
  for (std::size_t i = 0; i < impl_->session.GetOutputCount(); ++i) {
    outputs_.push_back(MakeInfo(impl_->session.GetOutputNameAllocated(i, allocator).get(),
                                impl_->session.GetOutputTypeInfo(i)));
  }
}

OnnxModel::~OnnxModel() = default;

std::vector<Tensor> OnnxModel::Run(const std::vector<std::string>& input_names,
                                   const std::vector<const Tensor*>& inputs,
                                   const std::vector<std::string>& output_names) {
  if (input_names.size() != inputs.size()) {
    throw std::invalid_argument(path_ + ": OnnxModel::Run needs one tensor per input name");
  }
  std::vector<Ort::Value> values;
  std::vector<const char*> in_names;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const Tensor& t = *inputs[i];
    if (t.NumElements() !=
        static_cast<int64_t>(t.type == ElementType::kFloat32 ? t.floats.size() : t.ints.size())) {
      throw std::invalid_argument(path_ + ": input '" + input_names[i] + "' of shape " +
                                  ShapeToString(t.shape) + " holds the wrong number of elements");
    }
    if (t.type == ElementType::kFloat32) {
      values.push_back(
          Ort::Value::CreateTensor<float>(impl_->memory, const_cast<float*>(t.floats.data()),
                                          t.floats.size(), t.shape.data(), t.shape.size()));
    } else if (t.type == ElementType::kInt64) {
      values.push_back(
          Ort::Value::CreateTensor<int64_t>(impl_->memory, const_cast<int64_t*>(t.ints.data()),
                                            t.ints.size(), t.shape.data(), t.shape.size()));
    } else {
      throw std::invalid_argument(path_ + ": input '" + input_names[i] +
                                  "' must be float32 or int64");
    }
    in_names.push_back(input_names[i].c_str());
  }
  std::vector<const char*> out_names;
  out_names.reserve(output_names.size());
  for (const std::string& name : output_names) out_names.push_back(name.c_str());

  std::vector<Ort::Value> results;
  try {
    results = impl_->session.Run(Ort::RunOptions{nullptr}, in_names.data(), values.data(),
                                 values.size(), out_names.data(), out_names.size());
  } catch (const Ort::Exception& e) {
    throw std::runtime_error(path_ + ": ONNX Runtime inference failed: " + e.what());
  }
  std::vector<Tensor> outputs;
  outputs.reserve(results.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    auto info = results[i].GetTensorTypeAndShapeInfo();
    Tensor t;
    t.shape = info.GetShape();
    const std::size_t n = info.GetElementCount();
    if (info.GetElementType() == ONNX_TENSOR_ELEMENT_DATA_TYPE_FLOAT) {
      t.type = ElementType::kFloat32;
      const float* p = results[i].GetTensorData<float>();
      t.floats.assign(p, p + n);
    } else if (info.GetElementType() == ONNX_TENSOR_ELEMENT_DATA_TYPE_INT64) {
      t.type = ElementType::kInt64;
      const int64_t* p = results[i].GetTensorData<int64_t>();
      t.ints.assign(p, p + n);
    } else {
      throw std::invalid_argument(path_ + ": output '" + output_names[i] + "' is " +
                                  OrtTypeName(info.GetElementType()) +
                                  ", expected float32 or int64");
    }
    outputs.push_back(std::move(t));
  }
  return outputs;
}

#else  // !CAIRN_HAVE_ONNXRUNTIME

bool OnnxRuntimeAvailable() { return false; }
std::string OnnxRuntimeUnavailableMessage() {
  return "ONNX Runtime is not available: Cairn was built without it. Run "
         "scripts/install_onnxruntime.sh (or configure with -DONNXRUNTIME_ROOT=DIR) and "
         "reconfigure/rebuild to use the ONNX plugins (superpoint_lightglue, alike)";
}
std::string OnnxRuntimeVersion() { return ""; }

struct OnnxModel::Impl {};

OnnxModel::OnnxModel(const std::string& path, const OnnxModelOptions& options) : path_(path) {
  throw std::runtime_error(path + ": " + OnnxRuntimeUnavailableMessage());
}

OnnxModel::~OnnxModel() = default;

std::vector<Tensor> OnnxModel::Run(const std::vector<std::string>&,
                                   const std::vector<const Tensor*>&,
                                   const std::vector<std::string>&) {
  throw std::runtime_error(path_ + ": " + OnnxRuntimeUnavailableMessage());
}

#endif  // CAIRN_HAVE_ONNXRUNTIME

}  // namespace cairn::plugins::onnx_runtime
