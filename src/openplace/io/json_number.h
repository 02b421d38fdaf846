#pragma once
// Integers read from JSON files, which are outside input. nlohmann's
// get<int>() converts a floating-point value with a plain cast, which is
// undefined behaviour when the value does not fit the integer type (1e300),
// and truncates one that is no integer (2.5, 1e-320 becomes 0); an integer
// that does not fit wraps. These check the kind and the range first and throw
// nlohmann's own type_error or out_of_range, which every reader already turns
// into a FileError naming the file.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace openplace {

// `what` names the value in the message (a key), when given.
template <typename T, typename Json>
T JsonInteger(const Json& j, const std::string& what = "") {
  static_assert(std::numeric_limits<T>::is_integer);
  constexpr T kMin = std::numeric_limits<T>::min();
  constexpr T kMax = std::numeric_limits<T>::max();
  const std::string name = what.empty() ? "integer" : "'" + what + "'";
  const auto out_of_range = [&] {
    return Json::out_of_range::create(
        406,
        name + " must be an integer in [" + std::to_string(kMin) + ", " + std::to_string(kMax) + "], not " + j.dump(),
        &j);
  };
  if (j.is_number_unsigned()) {
    const auto v = j.template get<uint64_t>();
    if (v > uint64_t(kMax)) throw out_of_range();
    return T(v);
  }
  if (j.is_number_integer()) {
    const auto v = j.template get<int64_t>();
    if ((kMin < 0 && v < int64_t(kMin)) || (kMin == 0 && v < 0) || (v > 0 && uint64_t(v) > uint64_t(kMax)))
      throw out_of_range();
    return T(v);
  }
  if (j.is_number_float()) {
    const double v = j.template get<double>();
    // 2.0 is an integer written as a float; 2.5, 1e300 and -1 for an unsigned type are not.
    if (v != std::floor(v) || v < double(kMin) || v >= std::ldexp(1.0, std::numeric_limits<T>::digits))
      throw out_of_range();
    return T(v);
  }
  throw Json::type_error::create(302, name + " must be an integer, not " + std::string(j.type_name()), &j);
}

// object.at(key) as JsonInteger (out_of_range 403 when the key is missing).
template <typename T, typename Json>
T JsonIntegerAt(const Json& object, const char* key) {
  return JsonInteger<T>(object.at(key), key);
}

// object.value(key, fallback) as JsonInteger.
template <typename T, typename Json>
T JsonIntegerOr(const Json& object, const char* key, T fallback) {
  if (!object.is_object()) return fallback;
  const auto it = object.find(key);
  return it == object.end() ? fallback : JsonInteger<T>(*it, key);
}

// An array of integers, each checked as JsonInteger.
template <typename T, typename Json>
std::vector<T> JsonIntegers(const Json& array, const std::string& what = "") {
  if (!array.is_array()) {
    throw Json::type_error::create(302,
                                   (what.empty() ? std::string("value") : "'" + what + "'") +
                                       " must be an array, not " + std::string(array.type_name()),
                                   &array);
  }
  std::vector<T> out;
  out.reserve(array.size());
  for (const auto& v : array) out.push_back(JsonInteger<T>(v, what));
  return out;
}

template <typename T, typename Json>
std::vector<T> JsonIntegersAt(const Json& object, const char* key) {
  return JsonIntegers<T>(object.at(key), key);
}

}  // namespace openplace
