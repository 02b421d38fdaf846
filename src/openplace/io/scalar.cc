#include "openplace/io/scalar.h"

#include <charconv>
#include <string>

#include "openplace/util/enum_names.h"

namespace openplace::io_internal {

namespace {
// The sized spellings come first: they are the names ScalarName gives.
constexpr EnumName<ScalarType> kScalarNames[] = {
    {ScalarType::kInt8, "int8"},       {ScalarType::kUint8, "uint8"},     {ScalarType::kInt16, "int16"},
    {ScalarType::kUint16, "uint16"},   {ScalarType::kInt32, "int32"},     {ScalarType::kUint32, "uint32"},
    {ScalarType::kFloat32, "float32"}, {ScalarType::kFloat64, "float64"}, {ScalarType::kInt8, "char"},
    {ScalarType::kUint8, "uchar"},     {ScalarType::kInt16, "short"},     {ScalarType::kUint16, "ushort"},
    {ScalarType::kInt32, "int"},       {ScalarType::kUint32, "uint"},     {ScalarType::kFloat32, "float"},
    {ScalarType::kFloat64, "double"}};
}  // namespace

std::string ScalarName(ScalarType t) { return std::string(NameOfEnum<ScalarType>(kScalarNames, t)); }

std::optional<ScalarType> ParsePlyScalar(std::string_view n) { return FindEnumName<ScalarType>(kScalarNames, n); }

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
