#pragma once
// Fields read from JSON the project did not write itself, checked (each found wanting by the
// fuzzer): nlohmann's get<int>() casts a double such as 1e60 without a check (undefined
// behaviour), so jsonWhole<T> refuses it with the json::out_of_range the readers already turn into
// a DataError naming the file; value("format", "") throws a type_error for a format that is not
// a string, where jsonFormatIs says "not this kind of file".

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

namespace thead::core {

/// The value as an integer of type T: an integer in T's range, or a finite whole double in it.
/// Throws nlohmann::json::type_error for a non-number, out_of_range for anything else.
template <class T>
T jsonWhole(const nlohmann::json& v) {
  static_assert(std::numeric_limits<T>::is_integer);
  auto refuse = [&](const char* what) {
    throw nlohmann::json::out_of_range::create(406, std::string(what) + ": " + v.dump(), &v);
  };
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u > static_cast<uint64_t>(std::numeric_limits<T>::max())) refuse("a whole number too large");
    return static_cast<T>(u);
  }
  if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    if (i < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
        (i > 0 && static_cast<uint64_t>(i) > static_cast<uint64_t>(std::numeric_limits<T>::max())))
      refuse("a whole number out of range");
    return static_cast<T>(i);
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d) || d != std::floor(d)) refuse("not a whole number");
    if (d < static_cast<double>(std::numeric_limits<T>::min()) || d >= std::ldexp(1.0, std::numeric_limits<T>::digits))
      refuse("a whole number out of range");
    return static_cast<T>(d);
  }
  return v.get<T>();  // not a number: nlohmann's type_error
}

/// obj[key] as jsonWhole<T>, or fallback when the object has no such key (the checked
/// counterpart of obj.value(key, fallback)).
template <class T>
T jsonWholeOr(const nlohmann::json& obj, const char* key, T fallback) {
  if (!obj.is_object()) throw nlohmann::json::type_error::create(306, "not an object: " + obj.dump(), &obj);
  const auto it = obj.find(key);
  return it == obj.end() ? fallback : jsonWhole<T>(*it);
}

/// Whether the JSON is an object whose "format" is the string `format` (never throws).
inline bool jsonFormatIs(const nlohmann::json& j, const char* format) {
  if (!j.is_object()) return false;
  const auto it = j.find("format");
  return it != j.end() && it->is_string() && it->get_ref<const std::string&>() == format;
}

}  // namespace thead::core
