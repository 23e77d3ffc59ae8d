#include "cairn/frontend/registry.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "cairn/core/strings.h"

namespace cairn::frontend {

bool PluginInfo::Provides(const std::string& kind) const {
  return std::find(kinds.begin(), kinds.end(), kind) != kinds.end();
}

void PluginRegistry::Fail(const std::string& what) {
  throw std::invalid_argument("PluginRegistry: " + what);
}

void PluginRegistry::Add(std::type_index kind, const char* kind_name, const std::string& name,
                         Entry entry) {
  if (name.empty()) Fail("empty plugin name");
  Kind& k = kinds_[kind];
  k.name = kind_name;
  if (!k.entries.emplace(name, std::move(entry)).second) {
    Fail(std::string(kind_name) + " '" + name + "' registered twice");
  }
}

const PluginRegistry::Entry& PluginRegistry::Find(std::type_index kind, const char* kind_name,
                                                  const std::string& name) const {
  const auto k = kinds_.find(kind);
  if (k != kinds_.end()) {
    const auto it = k->second.entries.find(name);
    if (it != k->second.entries.end()) return it->second;
  }
  throw std::invalid_argument("unknown " + std::string(kind_name) + " '" + name +
                              "' (known: " + core::Join(NamesOf(kind)) + ")");
}

std::vector<std::string> PluginRegistry::NamesOf(std::type_index kind) const {
  std::vector<std::string> names;
  const auto k = kinds_.find(kind);
  if (k == kinds_.end()) return names;
  for (const auto& [name, entry] : k->second.entries) names.push_back(name);
  return names;  // std::map: sorted
}

std::vector<PluginInfo> PluginRegistry::Plugins() const {
  // Kinds in name order, so that the description is that of the first kind ("feature
  // extractor" before "matcher") whatever the type_index order.
  std::vector<const Kind*> kinds;
  for (const auto& [type, kind] : kinds_) kinds.push_back(&kind);
  std::sort(kinds.begin(), kinds.end(),
            [](const Kind* a, const Kind* b) { return a->name < b->name; });
  std::map<std::string, PluginInfo> by_name;
  for (const Kind* kind : kinds) {
    for (const auto& [name, entry] : kind->entries) {
      PluginInfo& info = by_name[name];
      info.name = name;
      info.kinds.push_back(kind->name);
      if (info.description.empty()) info.description = entry.description;
    }
  }
  std::vector<PluginInfo> infos;
  infos.reserve(by_name.size());
  for (auto& [name, info] : by_name) infos.push_back(std::move(info));
  return infos;
}

}  // namespace cairn::frontend
