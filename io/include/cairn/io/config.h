// Configuration files (YAML) read into Options structs.
//
// io/ must not know the Options of other modules (DESIGN.md: io depends on factors only), so this
// header gives a small generic mechanism and the layer that owns both sides (system/, examples/)
// binds the fields:
//
//   // Next to the code that knows both io and the module (e.g. system/src/config_bindings.cc):
//   void Bind(const io::ConfigNode& node, backend::SmootherOptions* o) {
//     node.Get("window_size", &o->window_size);
//     node.Get("max_iterations", &o->max_iterations);
//     node.GetEnum("linear_solver", &o->linear_solver, &LinearSolverFromString);
//   }
//   const io::ConfigNode root = io::ConfigNode::Load("run.yaml");
//   SmootherOptions smoother = io::LoadOptions<SmootherOptions>(root.RequiredChild("smoother"),
//   Bind);
//
// Semantics:
//  - Get(key, &field) leaves `field` (its in-class default) unchanged when the key is absent or
//    null, and returns whether it was set. A value of the wrong type throws ParseError
//    "<file>:<line>: <key path>: expected <type>, found '<text>'" where <line> is the 1-based line
//    of the value and <key path> the dotted path from the document root (e.g.
//    "smoother.window_size", "cameras[1].model").
//  - Every key read through Get/GetEnum/Child/Has is marked as used; CheckAllKeysUsed() (called by
//    LoadOptions) walks the node and every child visited so far and throws ParseError
//    "<file>:<line>: unknown key '<path>' (known here: a, b, c)" for the first key never read, so a
//    typo in a configuration file never goes unnoticed.
//  - LoadOptions calls Options::Check() after binding and turns its std::invalid_argument into a
//    ParseError at the line of the field's key when the message names one ("<Owner>.<field> must
//    ...": "<file>:<line>: <key path>: must ..."), else at the node's line (FailCheck).
//  - Scalars: bool accepts true/false (also True, TRUE, yes, no, on, off); integers must be
//    integral and in range (no "1.5"); doubles are finite decimal numbers (".inf"/".nan" are
//    rejected); strings take the scalar text. Sequences give std::vector<>, with the element
//    index in messages.
//  - A key given twice in one map (anywhere in the file) throws ParseError at the second one:
//    "<file>:<line>: duplicate key 'window_size' (first at line 3)" (yaml-cpp would keep the
//    first silently).
//  - The OpenCV directive "%YAML:1.0" of EuRoC/Kalibr files (not valid YAML 1.2) is accepted:
//    a first line starting with "%YAML:" is ignored (line numbers stay those of the file).
//
// ConfigNode is a cheap handle (shared state); copies refer to the same node.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cairn/io/parse_error.h"

namespace cairn::io {

class ConfigNode {
 public:
  // Parses a YAML file; throws ParseError "<file>: cannot open ..." or "<file>:<line>: <YAML
  // syntax error>" or "<file>:<line>: duplicate key ...".
  static ConfigNode Load(const std::string& path);
  // Parses YAML text; `name` stands for the file name in messages.
  static ConfigNode Parse(const std::string& text, const std::string& name = "<string>");

  bool IsMap() const;
  bool IsSequence() const;
  bool IsScalar() const;
  // Absent or explicitly null ("~", "null", empty value).
  bool IsNull() const;

  // True when this node is a map holding `key` with a non-null value (marks the key used).
  bool Has(const std::string& key) const;

  // Optional keys: see the header comment. Throw ParseError when this node is not a map (unless
  // it is null) or the value has the wrong type.
  bool Get(const std::string& key, bool* field) const;
  bool Get(const std::string& key, int* field) const;
  bool Get(const std::string& key, std::int64_t* field) const;
  bool Get(const std::string& key, double* field) const;
  bool Get(const std::string& key, std::string* field) const;
  bool Get(const std::string& key, std::vector<double>* field) const;
  bool Get(const std::string& key, std::vector<int>* field) const;
  bool Get(const std::string& key, std::vector<std::string>* field) const;

  // Like Get but throws ParseError "<file>:<line>: <path>: required key '<key>' is missing"
  // (line of this map) when the key is absent.
  template <typename T>
  void GetRequired(const std::string& key, T* field) const {
    if (!Get(key, field)) FailMissing(key);
  }

  // Enums through their FromString (which throws std::invalid_argument listing the known names,
  // STYLE.md 8); the message is rethrown as a ParseError at the value's line.
  template <typename Enum>
  bool GetEnum(const std::string& key, Enum* field, Enum (*from_string)(const std::string&)) const {
    std::string name;
    if (!Get(key, &name)) return false;
    try {
      *field = from_string(name);
    } catch (const std::invalid_argument& e) {
      Child(key)->Fail(e.what());
    }
    return true;
  }

  // The value at `key` (a map, sequence or scalar), or std::nullopt when absent or null.
  std::optional<ConfigNode> Child(const std::string& key) const;
  // As Child, but a missing key throws ParseError like GetRequired.
  ConfigNode RequiredChild(const std::string& key) const;
  // The elements of a sequence (empty for null); throws ParseError when this is not a sequence.
  std::vector<ConfigNode> Elements() const;
  // The keys of a map in file order (does not mark them used).
  std::vector<std::string> Keys() const;

  // The node's own value (scalars and sequences; for elements of a sequence).
  void As(double* value) const;
  void As(int* value) const;
  void As(std::string* value) const;
  void As(std::vector<double>* value) const;

  // Dotted key path from the root ("" for the root).
  const std::string& path() const;
  // The file name given to Load/Parse.
  const std::string& file() const;
  // 1-based line of the node in the file (0 when unknown, e.g. a null node).
  std::size_t line() const;

  // Throws ParseError(file(), line(), "<path>: <what>") (just "<what>" for the root).
  [[noreturn]] void Fail(const std::string& what) const;
  // A Check() message "<Owner>.<field> must be ..." or "<Owner>::<field> must be ..." (STYLE.md
  // 8) as a ParseError at the line of this map's key <field> when it has one
  // ("run.yaml:3: smoother.window_size: must be >= 2"), else at this node (Fail(message)).
  [[noreturn]] void FailCheck(const std::string& message) const;

  // Throws ParseError for the first key of this map, or of any map below it that was reached
  // through Child/RequiredChild/Elements, that was never read. Sequences of scalars and
  // untouched child maps whose own key was read with Get are not descended into.
  void CheckAllKeysUsed() const;

  struct Impl;

 private:
  explicit ConfigNode(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}
  [[noreturn]] void FailMissing(const std::string& key) const;

  std::shared_ptr<Impl> impl_;
};

// Binds `node` into a copy of `defaults`, checks that every key was used, then calls Check().
// Options must have a `void Check() const` that throws std::invalid_argument (STYLE.md 8).
template <typename Options, typename BindFunction>
Options LoadOptions(const ConfigNode& node, BindFunction&& bind, Options defaults = Options()) {
  bind(node, &defaults);
  node.CheckAllKeysUsed();
  try {
    defaults.Check();
  } catch (const std::invalid_argument& e) {
    node.FailCheck(e.what());
  }
  return defaults;
}

}  // namespace cairn::io
