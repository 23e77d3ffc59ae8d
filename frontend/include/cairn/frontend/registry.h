// Plugin registry: feature extractors and matchers created by name from options.
//
// A plugin is a folder plugins/<name>/ whose library defines
//   namespace cairn::plugins { void Register<Name>Plugin(cairn::frontend::PluginRegistry*); }
// (<Name> is the CamelCase of the folder name: orb -> RegisterOrbPlugin) and registers its
// factories there. Build registration (cmake/CairnPlugins.cmake, docs/plugins.md): the plugin's
// CMakeLists.txt calls cairn_add_plugin(<name> SOURCES ...) and plugins/CMakeLists.txt has one
// add_subdirectory(<name>) line. The build then generates the library cairn::plugins, whose
// only source calls every Register<Name>Plugin explicitly (no static initialisers, which the
// linker drops from static libraries) and defines BuiltinPlugins() below. Nothing includes a
// plugin's headers; code that creates plugins includes this header and links cairn::plugins.
//
// Configuration: a plugin's options arrive as a PluginOptions map of strings (io/ fills it from
// a YAML mapping such as `orb: {num_features: 1000, scale_factor: 1.2}`), which the plugin parses
// into its own typed Options struct and Check()s. Unknown keys are errors (typos are caught).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cairn/frontend/feature_extractor.h"
#include "cairn/frontend/matcher.h"

namespace cairn::frontend {

// Key/value options of a plugin, all values stored as strings. Typed getters parse on access and
// throw std::invalid_argument naming the key and the value when it does not parse.
class PluginOptions {
 public:
  PluginOptions() = default;
  PluginOptions(std::initializer_list<std::pair<const std::string, std::string>> values)
      : values_(values) {}

  PluginOptions& Set(const std::string& key, const std::string& value);
  PluginOptions& Set(const std::string& key, const char* value);
  PluginOptions& Set(const std::string& key, double value);
  PluginOptions& Set(const std::string& key, int value);
  PluginOptions& Set(const std::string& key, bool value);

  bool Has(const std::string& key) const { return values_.count(key) != 0; }
  bool empty() const { return values_.empty(); }
  const std::map<std::string, std::string>& values() const { return values_; }

  // The value of `key`, or `fallback` when absent.
  std::string GetString(const std::string& key, const std::string& fallback) const;
  double GetDouble(const std::string& key, double fallback) const;
  int GetInt(const std::string& key, int fallback) const;
  bool GetBool(const std::string& key, bool fallback) const;  // true/false/1/0/yes/no/on/off

  // Throws std::invalid_argument naming `context` and the first key not in `known` (and listing
  // the known keys).
  void CheckKnownKeys(const std::vector<std::string>& known, const std::string& context) const;

 private:
  std::map<std::string, std::string> values_;
};

using FeatureExtractorFactory =
    std::function<std::unique_ptr<FeatureExtractor>(const PluginOptions& options)>;
using MatcherFactory = std::function<std::unique_ptr<Matcher>(const PluginOptions& options)>;

// What a plugin name provides.
struct PluginInfo {
  std::string name;
  bool has_extractor = false;
  bool has_matcher = false;
  std::string description;  // one line, for `cairn` help texts
};

class PluginRegistry {
 public:
  // Throws std::invalid_argument when `name` is empty or already has an extractor (matcher).
  void RegisterFeatureExtractor(const std::string& name, FeatureExtractorFactory factory,
                                const std::string& description = "");
  void RegisterMatcher(const std::string& name, MatcherFactory factory,
                       const std::string& description = "");

  // Creates the plugin `name` from `options`. Unknown name -> std::invalid_argument
  // "unknown feature extractor 'x' (known: a, b)"; bad options -> the plugin's
  // std::invalid_argument. Never returns nullptr.
  std::unique_ptr<FeatureExtractor> CreateFeatureExtractor(
      const std::string& name, const PluginOptions& options = PluginOptions()) const;
  std::unique_ptr<Matcher> CreateMatcher(const std::string& name,
                                         const PluginOptions& options = PluginOptions()) const;

  std::vector<std::string> FeatureExtractorNames() const;  // sorted
  std::vector<std::string> MatcherNames() const;           // sorted
  std::vector<PluginInfo> Plugins() const;                 // sorted by name

 private:
  struct Entry {
    FeatureExtractorFactory extractor;
    MatcherFactory matcher;
    std::string description;
  };
  std::map<std::string, Entry> entries_;
};

// The registry of every plugin built under plugins/ (filled on first call, thread-safe).
// DEFINED BY cairn::plugins (generated source): link cairn::plugins to use it and the three
// functions below.
const PluginRegistry& BuiltinPlugins();

inline std::unique_ptr<FeatureExtractor> CreateFeatureExtractor(
    const std::string& name, const PluginOptions& options = PluginOptions()) {
  return BuiltinPlugins().CreateFeatureExtractor(name, options);
}
inline std::unique_ptr<Matcher> CreateMatcher(const std::string& name,
                                              const PluginOptions& options = PluginOptions()) {
  return BuiltinPlugins().CreateMatcher(name, options);
}
inline std::vector<PluginInfo> RegisteredPlugins() { return BuiltinPlugins().Plugins(); }

}  // namespace cairn::frontend
