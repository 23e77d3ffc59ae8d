#include "cairn/frontend/registry.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace cairn::frontend {
namespace {

std::string Join(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

std::invalid_argument BadValue(const std::string& key, const std::string& value,
                               const char* expected) {
  return std::invalid_argument("plugin option '" + key + "': '" + value + "' is not " + expected);
}

}  // namespace

PluginOptions& PluginOptions::Set(const std::string& key, const std::string& value) {
  values_[key] = value;
  return *this;
}
PluginOptions& PluginOptions::Set(const std::string& key, const char* value) {
  return Set(key, std::string(value));
}
PluginOptions& PluginOptions::Set(const std::string& key, double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return Set(key, out.str());
}
PluginOptions& PluginOptions::Set(const std::string& key, int value) {
  return Set(key, std::to_string(value));
}
PluginOptions& PluginOptions::Set(const std::string& key, bool value) {
  return Set(key, std::string(value ? "true" : "false"));
}

std::string PluginOptions::GetString(const std::string& key, const std::string& fallback) const {
  const auto it = values_.find(key);
  return it == values_.end() ? fallback : it->second;
}

double PluginOptions::GetDouble(const std::string& key, double fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v)) {
    throw BadValue(key, s, "a finite number");
  }
  return v;
}

int PluginOptions::GetInt(const std::string& key, int fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE ||
      v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    throw BadValue(key, s, "an integer");
  }
  return static_cast<int>(v);
}

bool PluginOptions::GetBool(const std::string& key, bool fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  std::string s = it->second;
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (s == "true" || s == "1" || s == "yes" || s == "on") return true;
  if (s == "false" || s == "0" || s == "no" || s == "off") return false;
  throw BadValue(key, it->second, "a boolean (true/false)");
}

void PluginOptions::CheckKnownKeys(const std::vector<std::string>& known,
                                   const std::string& context) const {
  for (const auto& [key, value] : values_) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::vector<std::string> sorted = known;
      std::sort(sorted.begin(), sorted.end());
      throw std::invalid_argument(context + ": unknown option '" + key +
                                  "' (known: " + Join(sorted) + ")");
    }
  }
}

void PluginRegistry::RegisterFeatureExtractor(const std::string& name,
                                              FeatureExtractorFactory factory,
                                              const std::string& description) {
  if (name.empty()) throw std::invalid_argument("PluginRegistry: empty plugin name");
  if (!factory) throw std::invalid_argument("PluginRegistry: null factory for '" + name + "'");
  Entry& entry = entries_[name];
  if (entry.extractor) {
    throw std::invalid_argument("PluginRegistry: feature extractor '" + name +
                                "' registered twice");
  }
  entry.extractor = std::move(factory);
  if (!description.empty()) entry.description = description;
}

void PluginRegistry::RegisterMatcher(const std::string& name, MatcherFactory factory,
                                     const std::string& description) {
  if (name.empty()) throw std::invalid_argument("PluginRegistry: empty plugin name");
  if (!factory) throw std::invalid_argument("PluginRegistry: null factory for '" + name + "'");
  Entry& entry = entries_[name];
  if (entry.matcher) {
    throw std::invalid_argument("PluginRegistry: matcher '" + name + "' registered twice");
  }
  entry.matcher = std::move(factory);
  if (!description.empty() && entry.description.empty()) entry.description = description;
}

std::unique_ptr<FeatureExtractor> PluginRegistry::CreateFeatureExtractor(
    const std::string& name, const PluginOptions& options) const {
  const auto it = entries_.find(name);
  if (it == entries_.end() || !it->second.extractor) {
    throw std::invalid_argument("unknown feature extractor '" + name +
                                "' (known: " + Join(FeatureExtractorNames()) + ")");
  }
  std::unique_ptr<FeatureExtractor> extractor = it->second.extractor(options);
  if (!extractor) {
    throw std::invalid_argument("feature extractor plugin '" + name + "' returned nothing");
  }
  return extractor;
}

std::unique_ptr<Matcher> PluginRegistry::CreateMatcher(const std::string& name,
                                                       const PluginOptions& options) const {
  const auto it = entries_.find(name);
  if (it == entries_.end() || !it->second.matcher) {
    throw std::invalid_argument("unknown matcher '" + name + "' (known: " + Join(MatcherNames()) +
                                ")");
  }
  std::unique_ptr<Matcher> matcher = it->second.matcher(options);
  if (!matcher) throw std::invalid_argument("matcher plugin '" + name + "' returned nothing");
  return matcher;
}

std::vector<std::string> PluginRegistry::FeatureExtractorNames() const {
  std::vector<std::string> names;
  for (const auto& [name, entry] : entries_) {
    if (entry.extractor) names.push_back(name);
  }
  return names;  // std::map: already sorted
}

std::vector<std::string> PluginRegistry::MatcherNames() const {
  std::vector<std::string> names;
  for (const auto& [name, entry] : entries_) {
    if (entry.matcher) names.push_back(name);
  }
  return names;
}

std::vector<PluginInfo> PluginRegistry::Plugins() const {
  std::vector<PluginInfo> infos;
  for (const auto& [name, entry] : entries_) {
    infos.push_back({name, static_cast<bool>(entry.extractor), static_cast<bool>(entry.matcher),
                     entry.description});
  }
  return infos;
}

}  // namespace cairn::frontend
