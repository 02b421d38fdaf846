#include "openplace/io/scalar.h"

#include <charconv>
#include <string>

namespace openplace::io_internal {

const char* ScalarName(ScalarType t) {
  switch (t) {
    case ScalarType::kInt8:
      return "int8";
    case ScalarType::kUint8:
      return "uint8";
    case ScalarType::kInt16:
      return "int16";
    case ScalarType::kUint16:
      return "uint16";
    case ScalarType::kInt32:
      return "int32";
    case ScalarType::kUint32:
      return "uint32";
    case ScalarType::kFloat32:
      return "float32";
    case ScalarType::kFloat64:
      return "float64";
  }
  return "?";
}

std::optional<ScalarType> ParsePlyScalar(std::string_view n) {
  if (n == "char" || n == "int8") return ScalarType::kInt8;
  if (n == "uchar" || n == "uint8") return ScalarType::kUint8;
  if (n == "short" || n == "int16") return ScalarType::kInt16;
  if (n == "ushort" || n == "uint16") return ScalarType::kUint16;
  if (n == "int" || n == "int32") return ScalarType::kInt32;
  if (n == "uint" || n == "uint32") return ScalarType::kUint32;
  if (n == "float" || n == "float32") return ScalarType::kFloat32;
  if (n == "double" || n == "float64") return ScalarType::kFloat64;
  return std::nullopt;
}

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

std::optional<double> ParseNumber(std::string_view token) {
  if (token.empty()) return std::nullopt;
  if (token.front() == '+') token.remove_prefix(1);
  double value = 0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc::result_out_of_range) {
    // Overflowing literal: treat as infinity so that it is dropped as non-finite.
    return (token.front() == '-') ? -HUGE_VAL : HUGE_VAL;
  }
  if (ec != std::errc() || ptr != token.data() + token.size()) return std::nullopt;
  return value;
}

Field ClassifyField(std::string_view n) {
  if (n == "x") return Field::kX;
  if (n == "y") return Field::kY;
  if (n == "z") return Field::kZ;
  if (n == "red" || n == "r" || n == "diffuse_red") return Field::kRed;
  if (n == "green" || n == "g" || n == "diffuse_green") return Field::kGreen;
  if (n == "blue" || n == "b" || n == "diffuse_blue") return Field::kBlue;
  if (n == "label" || n == "category_id" || n == "class" || n == "semantic") return Field::kLabel;
  if (n == "instance" || n == "instance_id") return Field::kInstance;
  return Field::kNone;
}

}  // namespace openplace::io_internal
