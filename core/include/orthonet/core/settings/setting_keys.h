// Typed setting keys: one entry per key of a settings struct, which sets its field from text,
// prints it, and says what --help and the manuals say of it. A key is a number with its range, a
// bool, a word or enum from a named set, "auto" or a value, or text. The same entries serve
// orthonetd's configuration (file and flags) and the tools' flags, so that a setting has one name
// and one check everywhere (orthonet/core/encoders/encoder_keys.h: the encoder's).
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "orthonet/core/status.h"
#include "orthonet/core/status_macros.h"

namespace orthonet::settings {

template <typename T>
std::string Str(const T& v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

template <typename T>
Status ParseNumber(const std::string& key, const std::string& text, T& out) {
  std::istringstream is(text);
  T value{};
  // A leading '-' would wrap around for unsigned types instead of failing.
  if (text.empty() || text[0] == '-' || !(is >> value) || !is.eof() || value < T{}) {
    // A stream that failed on digits alone overflowed the type.
    if (std::is_integral_v<T> && !text.empty() &&
        text.find_first_not_of("0123456789") == std::string::npos) {
      return InvalidArgument("'" + key + "' is too large, got '" + text + "'");
    }
    return InvalidArgument("'" + key + "' needs a non-negative number, got '" + text + "'");
  }
  out = value;
  return Status::Ok();
}

template <typename T>
std::string RangeText(T min, T max) {
  if (max == std::numeric_limits<T>::max()) {
    return min == T{} ? "a number >= 0" : "a number >= " + Str(min);
  }
  return min == T{} ? "a number from 0 to " + Str(max)
                    : "a number from " + Str(min) + " to " + Str(max);
}

template <typename T>
Status CheckRange(const char* key, T value, T min, T max) {
  if (value >= min && value <= max) return Status::Ok();
  const std::string k = key;
  if (max == std::numeric_limits<T>::max()) {
    return InvalidArgument(k + " must be at least " + Str(min));
  }
  if (min == T{}) return InvalidArgument(k + " must be at most " + Str(max));
  return InvalidArgument(k + " must be between " + Str(min) + " and " + Str(max));
}

// An enum: parse gives its value or the error a person reads; name prints it.
template <typename E>
using EnumParse = std::function<StatusOr<E>(const std::string&)>;
template <typename E>
using EnumName = std::function<std::string(E)>;

// The parse of a core enum whose parser answers std::optional: "KEY must be VALUES" otherwise.
template <typename E, typename F>
EnumParse<E> OrSay(const char* key, const std::string& values, F parse) {
  return [=](const std::string& text) -> StatusOr<E> {
    std::optional<E> v = parse(text);
    if (!v) return InvalidArgument(std::string(key) + " must be " + values);
    return *v;
  };
}

// The parse of an "auto"-able number in [min, max].
template <typename T>
EnumParse<T> NumberBetween(const char* key, T min, T max) {
  return [=](const std::string& text) -> StatusOr<T> {
    T value{};
    ORTHONET_RETURN_IF_ERROR(ParseNumber(key, text, value));
    if (value < min || value > max) {
      return InvalidArgument(std::string(key) + " must be between " + Str(min) + " and " +
                             Str(max) + " (or auto)");
    }
    return value;
  };
}

// A key as a command-line flag, without the leading "--": '-' for '_' ("cnn_input" ->
// "cnn-input"), as orthonetd and the tools spell them.
inline std::string FlagOf(std::string key) {
  for (char& c : key) c = c == '_' ? '-' : c;
  return key;
}

// The entry of `keys` named `name`, or null.
template <typename Key>
const Key* FindKey(const std::vector<Key>& keys, const std::string& name) {
  for (const Key& k : keys) {
    if (name == k.key) return &k;
  }
  return nullptr;
}

// The kinds of key of one settings struct, `Config`.
template <typename Config>
struct KeysOf {
  struct Key {
    const char* key;
    std::string help;
    std::string values;  // what the value may be ("a number from 1 to 256", "chi2, js, l2 ...")
    std::function<Status(Config&, const std::string&)> set;
    std::function<std::string(const Config&)> get;
  };

  // Where a key's value lives in the struct (keys reach into nested settings).
  template <typename T>
  using Field = T& (*)(Config&);

  template <typename T>
  static const T& Read(Field<T> field, const Config& c) {
    return field(const_cast<Config&>(c));  // the field is only read
  }

  // A non-negative number in [min, max].
  template <typename T>
  static Key Number(const char* key, std::string help, Field<T> field, T min = T{},
                    T max = std::numeric_limits<T>::max()) {
    return {key, std::move(help), RangeText(min, max),
            [=](Config& c, const std::string& text) {
              T value{};
              ORTHONET_RETURN_IF_ERROR(ParseNumber(key, text, value));
              ORTHONET_RETURN_IF_ERROR(CheckRange(key, value, min, max));
              field(c) = value;
              return Status::Ok();
            },
            [=](const Config& c) { return Str(Read(field, c)); }};
  }

  // A number whose range core checks (with core's message).
  template <typename T>
  static Key CheckedNumber(const char* key, std::string help, Field<T> field, std::string values,
                           Status (*check)(T, const std::string&)) {
    return {key, std::move(help), std::move(values),
            [=](Config& c, const std::string& text) {
              T value{};
              ORTHONET_RETURN_IF_ERROR(ParseNumber(key, text, value));
              ORTHONET_RETURN_IF_ERROR(check(value, key));
              field(c) = value;
              return Status::Ok();
            },
            [=](const Config& c) { return Str(Read(field, c)); }};
  }

  static Key Bool(const char* key, std::string help, Field<bool> field) {
    return {key, std::move(help), "true or false",
            [=](Config& c, const std::string& text) {
              if (text != "true" && text != "false") {
                return InvalidArgument(std::string(key) + " must be true or false");
              }
              field(c) = text == "true";
              return Status::Ok();
            },
            [=](const Config& c) { return std::string(Read(field, c) ? "true" : "false"); }};
  }

  static Key Text(const char* key, std::string help, Field<std::string> field,
                  std::string values = "text") {
    return {key, std::move(help), std::move(values),
            [=](Config& c, const std::string& text) {
              field(c) = text;
              return Status::Ok();
            },
            [=](const Config& c) { return Read(field, c); }};
  }

  // One of a fixed set of words, kept as text (the log level, the encoder's name).
  static Key Word(const char* key, std::string help, Field<std::string> field,
                  std::vector<std::string> words, std::string values) {
    return {key, std::move(help), values,
            [=](Config& c, const std::string& text) {
              for (const std::string& w : words) {
                if (text == w) {
                  field(c) = text;
                  return Status::Ok();
                }
              }
              return InvalidArgument(std::string(key) + " must be " + values);
            },
            [=](const Config& c) { return Read(field, c); }};
  }

  template <typename E>
  static Key Enum(const char* key, std::string help, Field<E> field, std::string values,
                  EnumParse<E> parse, EnumName<E> name) {
    return {key, std::move(help), std::move(values),
            [=](Config& c, const std::string& text) {
              ORTHONET_ASSIGN_OR_RETURN(field(c), parse(text));
              return Status::Ok();
            },
            [=](const Config& c) { return name(Read(field, c)); }};
  }

  // "auto" (unset: the encoder's default) or a value parsed by `parse`.
  template <typename T>
  static Key Auto(const char* key, std::string help, Field<std::optional<T>> field,
                  std::string values, EnumParse<T> parse, EnumName<T> name) {
    return {key, std::move(help), "auto or " + values,
            [=](Config& c, const std::string& text) {
              if (text == "auto") {
                field(c).reset();
                return Status::Ok();
              }
              ORTHONET_ASSIGN_OR_RETURN(field(c), parse(text));
              return Status::Ok();
            },
            [=](const Config& c) {
              const std::optional<T>& v = Read(field, c);
              return v ? name(*v) : std::string("auto");
            }};
  }

  // Every key of a part of Config (its encoder's settings, say), as keys of Config, onto `out`.
  template <typename Part>
  static void LiftInto(std::vector<Key>& out,
                       const std::vector<typename KeysOf<Part>::Key>& part_keys, Field<Part> part) {
    for (const auto& k : part_keys) out.push_back(Lift<Part>(k, part));
  }

  // A key of a part of Config (its encoder's settings, say) as a key of Config.
  template <typename Part>
  static Key Lift(const typename KeysOf<Part>::Key& k, Field<Part> part) {
    return {k.key, k.help, k.values,
            [set = k.set, part](Config& c, const std::string& text) { return set(part(c), text); },
            [get = k.get, part](const Config& c) { return get(Read(part, c)); }};
  }
};

}  // namespace orthonet::settings
