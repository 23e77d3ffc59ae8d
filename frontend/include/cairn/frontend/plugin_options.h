// Plugin options: the values a plugin is configured with (PluginOptions) and the one declaration
// of a plugin's options (OptionSchema) from which parsing, the unknown-key check, defaults,
// checks and documentation are derived (STYLE.md 19).
//
// A plugin declares each option once, next to its typed Options struct (whose in-class
// initialisers are the defaults):
//
//   const OptionSchema<OrbMatcherOptions>& OrbMatcherOptions::Schema() {
//     static const OptionSchema<OrbMatcherOptions> schema = [] {
//       OptionSchema<OrbMatcherOptions> s("OrbMatcherOptions");
//       s.Add("ratio", &OrbMatcherOptions::ratio, "Lowe ratio for brute force (1 = off)",
//             InRangeOpenClosed(0.0f, 1.0f));
//       s.AddCheck([](const OrbMatcherOptions& o) { return o.histogram_keep <= o.histogram_bins; },
//                  "histogram_keep must be <= histogram_bins");
//       return s;
//     }();
//     return schema;
//   }
//   void OrbMatcherOptions::Check() const { Schema().Check(*this); }
//
// and registers it with its factory (registry.h); the configuration loader (system/) reads each
// option with its type from the file, rejects unknown keys at load time with "<file>:<line>",
// and validates the values through the same schema before any plugin is built.
//
// Errors: a value that came from a file carries its OptionOrigin, and errors about it are
// core::ParseError "<file>:<line>: <key path>: <what>"; values set in code give
// std::invalid_argument "plugin option '<key>': <what>". Field checks read
// "<Owner>.<key> must be ..., got <value>".
#pragma once

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "cairn/core/enum_names.h"
#include "cairn/core/strings.h"

namespace cairn::frontend {

// Where an option value was written: a configuration file and line, and its key path there.
struct OptionOrigin {
  std::string file;  // empty: set in code
  std::size_t line = 0;
  std::string path;  // "tracker.extractor.num_features"
  bool known() const { return !file.empty(); }
};

// A plugin option value keeps its type: set from a file through the schema it is bool, int,
// double or string as declared; set in code it is what was passed (strings are parsed on access).
using PluginValue = std::variant<bool, int, double, std::string>;

// Key/value options of a plugin. Typed getters convert on access (a string "12" reads as the int
// 12; an int reads as a double, not the reverse) and fail (see the header comment) naming the key
// and the value when it does not convert.
class PluginOptions {
 public:
  PluginOptions() = default;
  PluginOptions(std::initializer_list<std::pair<const std::string, std::string>> values);

  PluginOptions& Set(const std::string& key, const std::string& value);
  PluginOptions& Set(const std::string& key, const char* value);
  PluginOptions& Set(const std::string& key, double value);
  PluginOptions& Set(const std::string& key, int value);
  PluginOptions& Set(const std::string& key, bool value);
  // A value with the place it was read from.
  PluginOptions& Set(const std::string& key, PluginValue value, OptionOrigin origin);

  bool Has(const std::string& key) const { return values_.count(key) != 0; }
  bool empty() const { return values_.empty(); }
  std::vector<std::string> Keys() const;  // sorted
  // The value's text ("12", "true", "1.5", "abc"); "" when absent.
  std::string Text(const std::string& key) const;
  // Where `key` was read from (an unknown origin when set in code or absent).
  const OptionOrigin& OriginOf(const std::string& key) const;

  // The place of the whole option map (the YAML mapping), for errors about no single key.
  void set_origin(OptionOrigin origin) { origin_ = std::move(origin); }
  const OptionOrigin& origin() const { return origin_; }

  // The value of `key`, or `fallback` when absent.
  std::string GetString(const std::string& key, const std::string& fallback) const;
  double GetDouble(const std::string& key, double fallback) const;  // finite
  int GetInt(const std::string& key, int fallback) const;
  bool GetBool(const std::string& key, bool fallback) const;  // true/false/1/0/yes/no/on/off

  // Fails (at the first unknown key's origin) naming `context` and the first key not in `known`,
  // listing the known keys sorted.
  void CheckKnownKeys(const std::vector<std::string>& known, const std::string& context) const;

  // Throws about `key`: core::ParseError at its origin, or std::invalid_argument
  // "plugin option '<key>': <what>". A key without an origin falls back to the map's origin.
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  // Throws about the map as a whole: core::ParseError at origin(), or std::invalid_argument(what).
  [[noreturn]] void FailMap(const std::string& what) const;

 private:
  struct Entry {
    PluginValue value;
    OptionOrigin origin;
  };
  std::map<std::string, Entry> values_;
  OptionOrigin origin_;
};

// How the configuration loader reads an option from a file.
enum class OptionType { kBool, kInt, kNumber, kString };

// One option of a plugin, for documentation and for the configuration loader.
struct OptionDoc {
  std::string key;
  OptionType type = OptionType::kString;
  std::string type_name;      // "int", "number", "bool", "string", "auto|end2end|raw"
  std::string default_value;  // text of the default
  std::string doc;            // one line
  std::string rule;           // "must be >= 1", or empty
};

// The options of one plugin of one kind, type-erased (what the registry stores).
struct PluginOptionsInfo {
  std::vector<OptionDoc> options;
  // Parses and checks `options` as the plugin's factory would (throws like OptionSchema::Parse).
  std::function<void(const PluginOptions&)> validate;
  bool declared() const { return static_cast<bool>(validate); }
};

// "  key (type, default D): doc; rule" lines, one per option.
std::string FormatOptionsHelp(const std::vector<OptionDoc>& options);

// A check of one option value: `ok` and the rule it states ("must be >= 1").
template <typename T>
struct OptionRule {
  std::function<bool(const T&)> ok;
  std::string text;
};

// Common rules. Comparisons are false for NaN, so non-finite numbers fail every range.
template <typename T>
OptionRule<T> AtLeast(T lo) {
  return {[lo](const T& v) { return v >= lo; }, core::StrCat("must be >= ", lo)};
}
template <typename T>
OptionRule<T> GreaterThan(T lo) {
  return {[lo](const T& v) { return v > lo; }, core::StrCat("must be > ", lo)};
}
template <typename T>
OptionRule<T> InRange(T lo, T hi) {  // [lo, hi]
  return {[lo, hi](const T& v) { return v >= lo && v <= hi; },
          core::StrCat("must be in [", lo, ", ", hi, "]")};
}
template <typename T>
OptionRule<T> InRangeOpenClosed(T lo, T hi) {  // (lo, hi]
  return {[lo, hi](const T& v) { return v > lo && v <= hi; },
          core::StrCat("must be in (", lo, ", ", hi, "]")};
}
template <typename T>
OptionRule<T> InRangeClosedOpen(T lo, T hi) {  // [lo, hi)
  return {[lo, hi](const T& v) { return v >= lo && v < hi; },
          core::StrCat("must be in [", lo, ", ", hi, ")")};
}
template <typename T>
OptionRule<T> OneOf(std::vector<T> values) {
  std::ostringstream text;
  text << "must be one of ";
  for (std::size_t i = 0; i < values.size(); ++i) text << (i ? ", " : "") << values[i];
  return {[values](const T& v) {
            for (const T& x : values) {
              if (v == x) return true;
            }
            return false;
          },
          text.str()};
}
inline OptionRule<std::string> NotEmpty(std::string what = "is required") {
  return {[](const std::string& v) { return !v.empty(); }, std::move(what)};
}

namespace internal {
template <typename T>
std::string ValueText(const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return value ? "true" : "false";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return value.empty() ? "\"\"" : value;
  } else {
    return core::StrCat(value);
  }
}
template <typename T>
constexpr OptionType TypeOf() {
  if constexpr (std::is_same_v<T, bool>) {
    return OptionType::kBool;
  } else if constexpr (std::is_same_v<T, int>) {
    return OptionType::kInt;
  } else if constexpr (std::is_floating_point_v<T>) {
    return OptionType::kNumber;
  } else {
    return OptionType::kString;
  }
}
const char* TypeName(OptionType type);
template <typename T>
T Read(const PluginOptions& options, const std::string& key, const T& fallback) {
  static_assert(std::is_same_v<T, bool> || std::is_same_v<T, int> || std::is_floating_point_v<T> ||
                    std::is_same_v<T, std::string>,
                "plugin options are bool, int, float, double, std::string or enums");
  if constexpr (std::is_same_v<T, bool>) {
    return options.GetBool(key, fallback);
  } else if constexpr (std::is_same_v<T, int>) {
    return options.GetInt(key, fallback);
  } else if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(options.GetDouble(key, static_cast<double>(fallback)));
  } else {
    return options.GetString(key, fallback);
  }
}
}  // namespace internal

// The declaration of a plugin's options (see the header comment).
template <typename Options>
class OptionSchema {
 public:
  // `owner` prefixes messages ("OrbExtractorOptions" -> "OrbExtractorOptions.num_features ...").
  explicit OptionSchema(std::string owner) : owner_(std::move(owner)) {}

  // Option `key` stored in `field` (bool, int, float, double or std::string); the default is
  // the field's value in Options().
  template <typename T>
  OptionSchema& Add(std::string key, T Options::*field, std::string doc, OptionRule<T> rule = {}) {
    Field f;
    f.doc = {key,
             internal::TypeOf<T>(),
             internal::TypeName(internal::TypeOf<T>()),
             internal::ValueText(Options().*field),
             std::move(doc),
             rule.text};
    f.read = [key, field](const PluginOptions& options, Options* o) {
      o->*field = internal::Read<T>(options, key, o->*field);
    };
    if (rule.ok) {
      f.violation = [field, rule](const Options& o) {
        return rule.ok(o.*field) ? std::string()
                                 : rule.text + ", got " + internal::ValueText(o.*field);
      };
    }
    fields_.push_back(std::move(f));
    return *this;
  }

  // An enum option written by name (core::EnumNames gives the names and the error listing them).
  template <typename Enum, std::size_t N>
  OptionSchema& AddEnum(std::string key, Enum Options::*field,
                        const core::EnumNames<Enum, N>& names, std::string doc) {
    Field f;
    f.doc = {key,
             OptionType::kString,
             core::Join(names.Names(), "|"),
             names.ToString(Options().*field),
             std::move(doc),
             ""};
    f.read = [key, field, names](const PluginOptions& options, Options* o) {
      if (!options.Has(key)) return;
      try {
        o->*field = names.FromString(options.GetString(key, ""));
      } catch (const std::invalid_argument& e) {
        options.Fail(key, e.what());
      }
    };
    fields_.push_back(std::move(f));
    return *this;
  }

  // A check across fields; `message` follows the owner prefix ("min must be <= max").
  OptionSchema& AddCheck(std::function<bool(const Options&)> ok, std::string message) {
    checks_.push_back({std::move(ok), std::move(message)});
    return *this;
  }
  // A check that throws std::invalid_argument itself (e.g. a nested Options::Check()).
  OptionSchema& AddValidator(std::function<void(const Options&)> validate) {
    validators_.push_back(std::move(validate));
    return *this;
  }
  // Runs after the options are read, before the checks (fields derived from others).
  OptionSchema& AddFixup(std::function<void(Options*)> fixup) {
    fixups_.push_back(std::move(fixup));
    return *this;
  }

  // Options() with the values of `options`; unknown keys, values of the wrong type and failed
  // checks throw (see the header comment).
  Options Parse(const PluginOptions& options) const {
    options.CheckKnownKeys(Keys(), owner_);
    Options o;
    for (const Field& f : fields_) f.read(options, &o);
    for (const auto& fixup : fixups_) fixup(&o);
    for (const Field& f : fields_) {
      const std::string violation = f.violation ? f.violation(o) : std::string();
      if (!violation.empty()) options.Fail(f.doc.key, Prefix() + f.doc.key + " " + violation);
    }
    const std::string cross = CrossViolation(o);
    if (!cross.empty()) options.FailMap(cross);
    return o;
  }

  // Throws std::invalid_argument "<Owner>.<key> must ..., got ..." for the first failed check
  // (for Options::Check()).
  void Check(const Options& o) const {
    for (const Field& f : fields_) {
      const std::string violation = f.violation ? f.violation(o) : std::string();
      if (!violation.empty()) throw std::invalid_argument(Prefix() + f.doc.key + " " + violation);
    }
    const std::string cross = CrossViolation(o);
    if (!cross.empty()) throw std::invalid_argument(cross);
  }

  std::vector<std::string> Keys() const {
    std::vector<std::string> keys;
    for (const Field& f : fields_) keys.push_back(f.doc.key);
    return keys;
  }
  std::vector<OptionDoc> Docs() const {
    std::vector<OptionDoc> docs;
    for (const Field& f : fields_) docs.push_back(f.doc);
    return docs;
  }
  // What the registry stores: the docs and a validator that parses (a copy of) this schema.
  PluginOptionsInfo Info() const {
    return {Docs(), [schema = *this](const PluginOptions& options) { schema.Parse(options); }};
  }
  const std::string& owner() const { return owner_; }

 private:
  struct Field {
    OptionDoc doc;
    std::function<void(const PluginOptions&, Options*)> read;
    std::function<std::string(const Options&)> violation;  // "" when the value passes
  };
  struct CrossCheck {
    std::function<bool(const Options&)> ok;
    std::string message;
  };

  std::string Prefix() const { return owner_.empty() ? std::string() : owner_ + "."; }
  // The message of the first failed cross-field check or validator, "" when all pass.
  std::string CrossViolation(const Options& o) const {
    for (const CrossCheck& c : checks_) {
      if (!c.ok(o)) return Prefix() + c.message;
    }
    for (const auto& validate : validators_) {
      try {
        validate(o);
      } catch (const std::invalid_argument& e) {
        return e.what();
      }
    }
    return "";
  }

  std::string owner_;
  std::vector<Field> fields_;
  std::vector<CrossCheck> checks_;
  std::vector<std::function<void(const Options&)>> validators_;
  std::vector<std::function<void(Options*)>> fixups_;
};

}  // namespace cairn::frontend
