#include "cairn/io/config.h"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace cairn::io {

struct ConfigNode::Impl {
  YAML::Node node;
  std::shared_ptr<const std::string> file;
  std::string path;
  std::size_t line = 0;
  mutable std::set<std::string> used;
  mutable std::map<std::string, std::shared_ptr<Impl>> children;
  mutable std::vector<std::shared_ptr<Impl>> elements;
  mutable bool elements_made = false;
};

namespace {

std::size_t LineOf(const YAML::Node& node, std::size_t fallback) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : fallback;
}

// Map keys are scalars in every file this reads; a complex key ("? [a, b]") is shown as
// "<non-scalar key>", which matches no known key and so is reported as unknown.
std::string KeyText(const YAML::Node& key) {
  return key.IsScalar() ? key.Scalar() : std::string("<non-scalar key>");
}

std::string Describe(const YAML::Node& node) {
  if (node.IsMap()) return "a map";
  if (node.IsSequence()) return "a sequence";
  if (node.IsNull()) return "null";
  return "'" + node.Scalar() + "'";
}

// Throws ParseError at the second of two equal keys of a map anywhere in `node` (yaml-cpp keeps
// both and lookups find the first, so a repeated key would otherwise be ignored silently).
// Collections are visited once, by their position in the text: an alias shares its anchor's node.
void RejectDuplicateKeys(const YAML::Node& node, const std::string& file,
                         std::set<std::size_t>* visited) {
  if (!node.IsMap() && !node.IsSequence()) return;
  if (!visited->insert(static_cast<std::size_t>(node.Mark().pos)).second) return;
  if (node.IsSequence()) {
    for (const YAML::Node& element : node) RejectDuplicateKeys(element, file, visited);
    return;
  }
  std::map<std::string, std::size_t> first_line;
  for (const auto& kv : node) {
    if (kv.first.IsScalar()) {
      const std::size_t line = LineOf(kv.first, 0);
      const auto [it, inserted] = first_line.emplace(kv.first.Scalar(), line);
      if (!inserted) {
        throw ParseError(file, line,
                         "duplicate key '" + kv.first.Scalar() + "' (first at line " +
                             std::to_string(it->second) + ")");
      }
    }
    RejectDuplicateKeys(kv.second, file, visited);
  }
}

}  // namespace

ConfigNode ConfigNode::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ParseError(path, 0,
                     std::string("cannot open for reading (") + std::strerror(errno) + ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ParseError(path, 0, "read error");
  return Parse(text.str(), path);
}

ConfigNode ConfigNode::Parse(const std::string& text, const std::string& name) {
  std::string yaml = text;
  // OpenCV's "%YAML:1.0" directive (EuRoC, Kalibr, ORB-SLAM files) is not YAML 1.2: blank it.
  if (yaml.rfind("%YAML:", 0) == 0) {
    const std::size_t eol = yaml.find('\n');
    yaml.erase(0, eol == std::string::npos ? yaml.size() : eol);
  }
  auto impl = std::make_shared<Impl>();
  impl->file = std::make_shared<const std::string>(name);
  try {
    impl->node = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ParseError(name, e.mark.line >= 0 ? static_cast<std::size_t>(e.mark.line) + 1 : 0,
                     "YAML syntax error: " + e.msg);
  }
  std::set<std::size_t> visited;
  RejectDuplicateKeys(impl->node, name, &visited);
  impl->line = LineOf(impl->node, 1);
  return ConfigNode(impl);
}

bool ConfigNode::IsMap() const { return impl_->node.IsMap(); }
bool ConfigNode::IsSequence() const { return impl_->node.IsSequence(); }
bool ConfigNode::IsScalar() const { return impl_->node.IsScalar(); }
bool ConfigNode::IsNull() const { return !impl_->node.IsDefined() || impl_->node.IsNull(); }

const std::string& ConfigNode::path() const { return impl_->path; }
const std::string& ConfigNode::file() const { return *impl_->file; }
std::size_t ConfigNode::line() const { return impl_->line; }

void ConfigNode::Fail(const std::string& what) const {
  throw ParseError(file(), line(), impl_->path.empty() ? what : impl_->path + ": " + what);
}

void ConfigNode::FailCheck(const std::string& message) const {
  // The first word, "<Owner>.<field>" or "<Owner>::<field>", names the field.
  const std::size_t space = message.find(' ');
  const std::string word = message.substr(0, space);
  const std::size_t dot = word.find_last_of(".:");
  if (space != std::string::npos && dot != std::string::npos && dot + 1 < word.size() && IsMap()) {
    const std::string field = word.substr(dot + 1);
    const YAML::Node& map = impl_->node;
    if (map[field]) {
      if (const std::optional<ConfigNode> child = Child(field)) {
        child->Fail(message.substr(space + 1));
      }
    }
  }
  Fail(message);
}

void ConfigNode::FailMissing(const std::string& key) const {
  Fail("required key '" + key + "' is missing");
}

std::optional<ConfigNode> ConfigNode::Child(const std::string& key) const {
  if (IsNull()) return std::nullopt;
  if (!IsMap()) Fail("expected a map (to look up '" + key + "'), found " + Describe(impl_->node));
  impl_->used.insert(key);
  const auto cached = impl_->children.find(key);
  if (cached != impl_->children.end()) {
    if (cached->second->node.IsNull()) return std::nullopt;
    return ConfigNode(cached->second);
  }
  const YAML::Node& map = impl_->node;
  const YAML::Node value = map[key];
  if (!value.IsDefined()) return std::nullopt;
  auto child = std::make_shared<Impl>();
  child->node = value;
  child->file = impl_->file;
  child->path = impl_->path.empty() ? key : impl_->path + "." + key;
  child->line = LineOf(value, impl_->line);
  impl_->children.emplace(key, child);
  if (value.IsNull()) return std::nullopt;
  return ConfigNode(child);
}

ConfigNode ConfigNode::RequiredChild(const std::string& key) const {
  std::optional<ConfigNode> child = Child(key);
  if (!child) FailMissing(key);
  return *child;
}

bool ConfigNode::Has(const std::string& key) const { return Child(key).has_value(); }

std::vector<ConfigNode> ConfigNode::Elements() const {
  if (IsNull()) return {};
  if (!IsSequence()) Fail("expected a sequence, found " + Describe(impl_->node));
  if (!impl_->elements_made) {
    std::size_t index = 0;
    for (const YAML::Node& element : impl_->node) {
      auto child = std::make_shared<Impl>();
      child->node = element;
      child->file = impl_->file;
      child->path = impl_->path + "[" + std::to_string(index++) + "]";
      child->line = LineOf(element, impl_->line);
      impl_->elements.push_back(child);
    }
    impl_->elements_made = true;
  }
  std::vector<ConfigNode> out;
  for (const auto& e : impl_->elements) out.push_back(ConfigNode(e));
  return out;
}

std::vector<std::string> ConfigNode::Keys() const {
  std::vector<std::string> keys;
  if (!IsMap()) return keys;
  for (const auto& kv : impl_->node) keys.push_back(KeyText(kv.first));
  return keys;
}

void ConfigNode::As(std::string* value) const {
  if (!IsScalar()) Fail("expected a string, found " + Describe(impl_->node));
  *value = impl_->node.Scalar();
}

void ConfigNode::As(double* value) const {
  if (!IsScalar()) Fail("expected a number, found " + Describe(impl_->node));
  std::string_view s = impl_->node.Scalar();
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v)) {
    Fail("expected a finite number, found " + Describe(impl_->node));
  }
  *value = v;
}

namespace {
template <typename Int>
bool ParseInteger(std::string_view s, Int* value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  long long v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) return false;
  if (v < static_cast<long long>(std::numeric_limits<Int>::min()) ||
      v > static_cast<long long>(std::numeric_limits<Int>::max())) {
    return false;
  }
  *value = static_cast<Int>(v);
  return true;
}
}  // namespace

void ConfigNode::As(int* value) const {
  if (!IsScalar() || !ParseInteger(impl_->node.Scalar(), value)) {
    Fail("expected an integer, found " + Describe(impl_->node));
  }
}

void ConfigNode::As(std::vector<double>* value) const {
  std::vector<double> out;
  for (const ConfigNode& e : Elements()) {
    out.emplace_back();
    e.As(&out.back());
  }
  *value = std::move(out);
}

bool ConfigNode::Get(const std::string& key, bool* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  std::string s;
  if (c->IsScalar()) s = c->impl_->node.Scalar();
  if (s == "true" || s == "True" || s == "TRUE" || s == "yes" || s == "Yes" || s == "on") {
    *field = true;
  } else if (s == "false" || s == "False" || s == "FALSE" || s == "no" || s == "No" || s == "off") {
    *field = false;
  } else {
    c->Fail("expected true or false, found " + Describe(c->impl_->node));
  }
  return true;
}

bool ConfigNode::Get(const std::string& key, int* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  c->As(field);
  return true;
}

bool ConfigNode::Get(const std::string& key, std::int64_t* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  if (!c->IsScalar() || !ParseInteger(c->impl_->node.Scalar(), field)) {
    c->Fail("expected an integer, found " + Describe(c->impl_->node));
  }
  return true;
}

bool ConfigNode::Get(const std::string& key, double* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  c->As(field);
  return true;
}

bool ConfigNode::Get(const std::string& key, std::string* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  c->As(field);
  return true;
}

bool ConfigNode::Get(const std::string& key, std::vector<double>* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  c->As(field);
  return true;
}

bool ConfigNode::Get(const std::string& key, std::vector<int>* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  std::vector<int> out;
  for (const ConfigNode& e : c->Elements()) {
    out.emplace_back();
    e.As(&out.back());
  }
  *field = std::move(out);
  return true;
}

bool ConfigNode::Get(const std::string& key, std::vector<std::string>* field) const {
  const std::optional<ConfigNode> c = Child(key);
  if (!c) return false;
  std::vector<std::string> out;
  for (const ConfigNode& e : c->Elements()) {
    out.emplace_back();
    e.As(&out.back());
  }
  *field = std::move(out);
  return true;
}

void ConfigNode::CheckAllKeysUsed() const {
  if (IsMap()) {
    for (const auto& kv : impl_->node) {
      const std::string key = KeyText(kv.first);
      if (impl_->used.count(key) != 0) continue;
      std::string known;
      for (const std::string& k : impl_->used) known += (known.empty() ? "" : ", ") + k;
      const std::string full = impl_->path.empty() ? key : impl_->path + "." + key;
      throw ParseError(file(), LineOf(kv.first, line()),
                       "unknown key '" + full +
                           "' (known here: " + (known.empty() ? std::string("none") : known) + ")");
    }
    for (const auto& [key, child] : impl_->children) ConfigNode(child).CheckAllKeysUsed();
  }
  for (const auto& e : impl_->elements) ConfigNode(e).CheckAllKeysUsed();
}

}  // namespace cairn::io
