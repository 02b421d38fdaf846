#pragma once
// The body of POST /maps/NAME/query, checked field by field: what the server
// accepts and the 400 it answers otherwise (docs/API.md).
#include <cstddef>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "openplace/select/query.h"

namespace openplace {

// A request the client got wrong: 400 with the field it concerns (empty when
// the request as a whole is wrong).
struct BadRequest {
  std::string message;
  std::string field;
};

// The number of code points of valid UTF-8, or nullopt when `text` is not
// UTF-8 (then `bad_at`, when given, receives the offset of the first bad byte).
std::optional<size_t> Utf8Length(const std::string& text, size_t* bad_at = nullptr);

// The request body as JSON. Throws BadRequest when it is not UTF-8 (naming the
// field whose value holds the first bad byte) or not JSON.
nlohmann::json ParseRequestBody(const std::string& text);

// The query's options and instruction from a parsed body: unknown fields,
// wrong types, an instruction over `max_chars` code points, not UTF-8 or
// blank, alpha outside (0, 1) throw BadRequest naming the field.
QueryOptions ParseQueryBody(const nlohmann::json& body, size_t max_chars, std::string& instruction);

// ParseQueryBody(ParseRequestBody(text), ...).
QueryOptions ParseQueryRequest(const std::string& text, size_t max_chars, std::string& instruction);

}  // namespace openplace
