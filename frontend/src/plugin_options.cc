#include "cairn/frontend/plugin_options.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "cairn/core/parse_error.h"

namespace cairn::frontend {
namespace {

const OptionOrigin kNoOrigin;

constexpr core::EnumNames<OptionType, 4> kTypeNames("option type",
                                                    {{{OptionType::kBool, "bool"},
                                                      {OptionType::kInt, "int"},
                                                      {OptionType::kNumber, "number"},
                                                      {OptionType::kString, "string"}}});

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string TextOf(const PluginValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>) {
          return v;
        } else if constexpr (std::is_same_v<T, double>) {
          return core::FormatDouble(v);
        } else {
          return internal::ValueText(v);
        }
      },
      value);
}

[[noreturn]] void Throw(const OptionOrigin& origin, const std::string& what,
                        const std::string& plain) {
  if (origin.known()) {
    throw core::ParseError(origin.file, origin.line,
                           origin.path.empty() ? what : origin.path + ": " + what);
  }
  throw std::invalid_argument(plain);
}

bool ParseDouble(const std::string& s, double* v) {
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && errno != ERANGE && std::isfinite(*v);
}

bool ParseInt(const std::string& s, int* v) {
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE ||
      x < std::numeric_limits<int>::min() || x > std::numeric_limits<int>::max()) {
    return false;
  }
  *v = static_cast<int>(x);
  return true;
}

}  // namespace

const char* internal::TypeName(OptionType type) { return kTypeNames.ToString(type); }

PluginOptions::PluginOptions(
    std::initializer_list<std::pair<const std::string, std::string>> values) {
  for (const auto& [key, value] : values) Set(key, value);
}

PluginOptions& PluginOptions::Set(const std::string& key, PluginValue value, OptionOrigin origin) {
  values_[key] = {std::move(value), std::move(origin)};
  return *this;
}
PluginOptions& PluginOptions::Set(const std::string& key, const std::string& value) {
  return Set(key, PluginValue(value), OptionOrigin());
}
PluginOptions& PluginOptions::Set(const std::string& key, const char* value) {
  return Set(key, std::string(value));
}
PluginOptions& PluginOptions::Set(const std::string& key, double value) {
  return Set(key, PluginValue(value), OptionOrigin());
}
PluginOptions& PluginOptions::Set(const std::string& key, int value) {
  return Set(key, PluginValue(value), OptionOrigin());
}
PluginOptions& PluginOptions::Set(const std::string& key, bool value) {
  return Set(key, PluginValue(value), OptionOrigin());
}

std::vector<std::string> PluginOptions::Keys() const {
  std::vector<std::string> keys;
  for (const auto& [key, entry] : values_) keys.push_back(key);
  return keys;
}

std::string PluginOptions::Text(const std::string& key) const {
  const auto it = values_.find(key);
  return it == values_.end() ? std::string() : TextOf(it->second.value);
}

const OptionOrigin& PluginOptions::OriginOf(const std::string& key) const {
  const auto it = values_.find(key);
  return it == values_.end() ? kNoOrigin : it->second.origin;
}

void PluginOptions::Fail(const std::string& key, const std::string& what) const {
  const OptionOrigin& origin = OriginOf(key);
  Throw(origin.known() ? origin : origin_, what, "plugin option '" + key + "': " + what);
}

void PluginOptions::FailMap(const std::string& what) const { Throw(origin_, what, what); }

std::string PluginOptions::GetString(const std::string& key, const std::string& fallback) const {
  return Has(key) ? Text(key) : fallback;
}

double PluginOptions::GetDouble(const std::string& key, double fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  const PluginValue& v = it->second.value;
  if (const double* d = std::get_if<double>(&v)) return *d;
  if (const int* i = std::get_if<int>(&v)) return *i;
  double parsed = 0.0;
  const std::string* s = std::get_if<std::string>(&v);
  if (s == nullptr || !ParseDouble(*s, &parsed)) {
    Fail(key, "'" + TextOf(v) + "' is not a finite number");
  }
  return parsed;
}

int PluginOptions::GetInt(const std::string& key, int fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  const PluginValue& v = it->second.value;
  if (const int* i = std::get_if<int>(&v)) return *i;
  int parsed = 0;
  const std::string* s = std::get_if<std::string>(&v);
  if (s == nullptr || !ParseInt(*s, &parsed)) Fail(key, "'" + TextOf(v) + "' is not an integer");
  return parsed;
}

bool PluginOptions::GetBool(const std::string& key, bool fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  const PluginValue& v = it->second.value;
  if (const bool* b = std::get_if<bool>(&v)) return *b;
  if (const std::string* s = std::get_if<std::string>(&v)) {
    const std::string word = Lower(*s);
    if (word == "true" || word == "1" || word == "yes" || word == "on") return true;
    if (word == "false" || word == "0" || word == "no" || word == "off") return false;
  }
  Fail(key, "'" + TextOf(v) + "' is not a boolean (true/false)");
}

void PluginOptions::CheckKnownKeys(const std::vector<std::string>& known,
                                   const std::string& context) const {
  for (const auto& [key, entry] : values_) {
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::vector<std::string> sorted = known;
    std::sort(sorted.begin(), sorted.end());
    const std::string what =
        core::StrCat("unknown option '", key, "' (known: ", core::Join(sorted), ")");
    if (entry.origin.known()) Throw(entry.origin, core::StrCat(context, ": ", what), what);
    throw std::invalid_argument(core::StrCat(context, ": ", what));
  }
}

std::string FormatOptionsHelp(const std::vector<OptionDoc>& options) {
  std::string out;
  for (const OptionDoc& o : options) {
    out += "  " + o.key + " (" + o.type_name + ", default " + o.default_value + "): " + o.doc;
    if (!o.rule.empty()) out += "; " + o.rule;
    out += "\n";
  }
  return out;
}

}  // namespace cairn::frontend
