#pragma once
// One table per enum that maps each value to the name it has in files and on
// the command line, and the two lookups every such enum needs. Keeping the
// names in one table means a new value cannot be parsable but unprintable.
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "openplace/util/error.h"

namespace openplace {

template <typename Enum>
struct EnumName {
  Enum value;
  std::string_view name;
};

// "a", "a or b", "a, b or c": the names of a table, for error messages.
template <typename Enum>
std::string ListEnumNames(std::span<const EnumName<Enum>> table) {
  std::string list;
  for (size_t i = 0; i < table.size(); ++i) {
    if (i > 0) list += i + 1 == table.size() ? " or " : ", ";
    list += table[i].name;
  }
  return list;
}

// The value named `name`, or nullopt.
template <typename Enum>
std::optional<Enum> FindEnumName(std::span<const EnumName<Enum>> table, std::string_view name) {
  for (const auto& entry : table) {
    if (entry.name == name) return entry.value;
  }
  return std::nullopt;
}

// The value named `name`; throws Error("unknown <what> '<name>' (<names>)").
template <typename Enum>
Enum ParseEnumName(std::span<const EnumName<Enum>> table, std::string_view name, std::string_view what) {
  if (const auto value = FindEnumName(table, name)) return *value;
  throw Error("unknown " + std::string(what) + " '" + std::string(name) + "' (" + ListEnumNames(table) + ")");
}

// The name of `value`, or `fallback` for a value the table does not hold.
template <typename Enum>
std::string_view NameOfEnum(std::span<const EnumName<Enum>> table, Enum value, std::string_view fallback = "?") {
  for (const auto& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return fallback;
}

}  // namespace openplace
