// Plugin registry: plugins of every interface kind created by name from options.
//
// Kinds: a plugin interface is any abstract class with a virtual destructor that names its kind,
//   class PlaceRecognizer {
//    public:
//     static constexpr const char* kPluginKind = "place recognizer";  // for messages and lists
//     virtual ~PlaceRecognizer() = default;
//     ...
//   };
// FeatureExtractor and Matcher are two such kinds; a new kind is its own header, and this
// registry serves it without any edit (Register<PlaceRecognizer>, Create<PlaceRecognizer>).
//
// A plugin is a folder plugins/<name>/ whose library defines
//   namespace cairn::plugins { void Register<Name>Plugin(cairn::frontend::PluginRegistry*); }
// (<Name> is the CamelCase of the folder name: orb -> RegisterOrbPlugin) and registers its
// factories there, one per kind it provides. Build registration (cmake/CairnPlugins.cmake,
// docs/plugins.md): the plugin's CMakeLists.txt calls cairn_add_plugin(<name> SOURCES ...) and
// plugins/CMakeLists.txt has one add_subdirectory(<name>) line. The build then generates the
// library cairn::plugins, whose only source calls every Register<Name>Plugin explicitly (no
// static initialisers, which the linker drops from static libraries) and defines
// BuiltinPlugins() below. Nothing includes a plugin's headers; code that creates plugins
// includes this header and links cairn::plugins.
//
// Options: a plugin registers with the OptionSchema of its Options struct (plugin_options.h);
// its factory then receives typed, checked Options, and the registry keeps the schema's
// documentation and validator so that configuration loaders check a plugin's keys and values
// when the file loads (CheckOptions) and help texts list them (OptionsOf).
#pragma once

#include <any>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <typeindex>
#include <utility>
#include <vector>

#include "cairn/frontend/feature_extractor.h"
#include "cairn/frontend/matcher.h"
#include "cairn/frontend/plugin_options.h"

namespace cairn::frontend {

template <typename Interface>
using PluginFactory = std::function<std::unique_ptr<Interface>(const PluginOptions& options)>;
using FeatureExtractorFactory = PluginFactory<FeatureExtractor>;
using MatcherFactory = PluginFactory<Matcher>;

// What a plugin name provides.
struct PluginInfo {
  std::string name;
  std::vector<std::string> kinds;  // kPluginKind of each interface it implements, sorted
  std::string description;         // one line, for `cairn` help texts
  bool Provides(const std::string& kind) const;
};

class PluginRegistry {
 public:
  // Registers `factory` as the `Interface` plugin `name`. Throws std::invalid_argument when
  // `name` is empty, the factory is null, or `name` already has a plugin of this kind.
  // `options` documents and validates its options (undeclared: checked only by the factory).
  template <typename Interface>
  void Register(const std::string& name, PluginFactory<Interface> factory,
                const std::string& description = "", PluginOptionsInfo options = {}) {
    if (!factory) Fail("null factory for '" + name + "'");
    Add(std::type_index(typeid(Interface)), Interface::kPluginKind, name,
        {std::any(std::move(factory)), description, std::move(options)});
  }

  // Registers a plugin whose options `schema` declares: the factory is make(schema.Parse(o)).
  template <typename Interface, typename Options, typename Make>
  void Register(const std::string& name, const OptionSchema<Options>& schema, Make make,
                const std::string& description = "") {
    PluginFactory<Interface> factory =
        [schema, make](const PluginOptions& options) -> std::unique_ptr<Interface> {
      return make(schema.Parse(options));
    };
    Register<Interface>(name, std::move(factory), description, schema.Info());
  }

  // Creates the `Interface` plugin `name` from `options`. Unknown name -> std::invalid_argument
  // "unknown <kind> 'x' (known: a, b)"; bad options -> the plugin's error. Never returns nullptr.
  template <typename Interface>
  std::unique_ptr<Interface> Create(const std::string& name,
                                    const PluginOptions& options = PluginOptions()) const {
    const Entry& entry = Find(std::type_index(typeid(Interface)), Interface::kPluginKind, name);
    std::unique_ptr<Interface> plugin =
        std::any_cast<const PluginFactory<Interface>&>(entry.factory)(options);
    if (!plugin)
      Fail(std::string(Interface::kPluginKind) + " plugin '" + name + "' returned nothing");
    return plugin;
  }

  // Names of the plugins of kind `Interface`, sorted.
  template <typename Interface>
  std::vector<std::string> Names() const {
    return NamesOf(std::type_index(typeid(Interface)));
  }

  // The declared options of the `Interface` plugin `name` (unknown name: the error of Create;
  // undeclared options: an empty PluginOptionsInfo).
  template <typename Interface>
  const PluginOptionsInfo& OptionsOf(const std::string& name) const {
    return Find(std::type_index(typeid(Interface)), Interface::kPluginKind, name).options;
  }
  // Checks `options` as Create would, without building the plugin (declared options only).
  template <typename Interface>
  void CheckOptions(const std::string& name, const PluginOptions& options) const {
    const PluginOptionsInfo& info = OptionsOf<Interface>(name);
    if (info.declared()) info.validate(options);
  }

  std::vector<PluginInfo> Plugins() const;  // sorted by name

  // The two kinds the tracker uses, spelled out.
  void RegisterFeatureExtractor(const std::string& name, FeatureExtractorFactory factory,
                                const std::string& description = "") {
    Register<FeatureExtractor>(name, std::move(factory), description);
  }
  void RegisterMatcher(const std::string& name, MatcherFactory factory,
                       const std::string& description = "") {
    Register<Matcher>(name, std::move(factory), description);
  }
  std::unique_ptr<FeatureExtractor> CreateFeatureExtractor(
      const std::string& name, const PluginOptions& options = PluginOptions()) const {
    return Create<FeatureExtractor>(name, options);
  }
  std::unique_ptr<Matcher> CreateMatcher(const std::string& name,
                                         const PluginOptions& options = PluginOptions()) const {
    return Create<Matcher>(name, options);
  }
  std::vector<std::string> FeatureExtractorNames() const { return Names<FeatureExtractor>(); }
  std::vector<std::string> MatcherNames() const { return Names<Matcher>(); }

 private:
  struct Entry {
    std::any factory;  // PluginFactory<Interface>
    std::string description;
    PluginOptionsInfo options;
  };
  struct Kind {
    std::string name;  // Interface::kPluginKind
    std::map<std::string, Entry> entries;
  };

  [[noreturn]] static void Fail(const std::string& what);
  void Add(std::type_index kind, const char* kind_name, const std::string& name, Entry entry);
  const Entry& Find(std::type_index kind, const char* kind_name, const std::string& name) const;
  std::vector<std::string> NamesOf(std::type_index kind) const;

  std::map<std::type_index, Kind> kinds_;
};

// The registry of every plugin built under plugins/ (filled on first call, thread-safe).
// DEFINED BY cairn::plugins (generated source): link cairn::plugins to use it and the functions
// below.
const PluginRegistry& BuiltinPlugins();

template <typename Interface>
std::unique_ptr<Interface> CreatePlugin(const std::string& name,
                                        const PluginOptions& options = PluginOptions()) {
  return BuiltinPlugins().Create<Interface>(name, options);
}
inline std::unique_ptr<FeatureExtractor> CreateFeatureExtractor(
    const std::string& name, const PluginOptions& options = PluginOptions()) {
  return CreatePlugin<FeatureExtractor>(name, options);
}
inline std::unique_ptr<Matcher> CreateMatcher(const std::string& name,
                                              const PluginOptions& options = PluginOptions()) {
  return CreatePlugin<Matcher>(name, options);
}
inline std::vector<PluginInfo> RegisteredPlugins() { return BuiltinPlugins().Plugins(); }

}  // namespace cairn::frontend
