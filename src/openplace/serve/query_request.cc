#include "openplace/serve/query_request.h"

#include <regex>
#include <set>

#include "openplace/select/conformal.h"
#include "openplace/util/error.h"

namespace openplace {

using json = nlohmann::json;

std::optional<size_t> Utf8Length(const std::string& text, size_t* bad_at) {
  size_t count = 0;
  const auto bad = [&](size_t i) {
    if (bad_at) *bad_at = i;
    return std::nullopt;
  };
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    size_t extra = 0;
    uint32_t code = 0;
    if (c < 0x80) {
      code = c;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1, code = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2, code = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3, code = c & 0x07;
    } else {
      return bad(i);
    }
    if (i + extra >= text.size() && extra > 0) return bad(i);  // cut short
    for (size_t k = 1; k <= extra; ++k) {
      const unsigned char d = static_cast<unsigned char>(text[i + k]);
      if ((d & 0xC0) != 0x80) return bad(i);
      code = (code << 6) | (d & 0x3F);
    }
    // Overlong forms, surrogates and values past U+10FFFF are not UTF-8.
    static constexpr uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
    if (code < kMin[extra] || (code >= 0xD800 && code <= 0xDFFF) || code > 0x10FFFF) return bad(i);
    i += extra + 1;
    ++count;
  }
  return count;
}

// A body that is not UTF-8 is refused naming the field whose value holds the
// first bad byte: the last key before it.
nlohmann::json ParseRequestBody(const std::string& text) {
  size_t at = 0;
  if (!Utf8Length(text, &at)) {
    std::string field;
    static const std::regex key(R"re("([^"\\]*)"\s*:)re");
    const std::string before = text.substr(0, at);
    for (auto it = std::sregex_iterator(before.begin(), before.end(), key); it != std::sregex_iterator(); ++it) {
      field = (*it)[1].str();
    }
    throw BadRequest{"the request body is not valid UTF-8" + (field.empty() ? "" : " (in '" + field + "')"), field};
  }
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw BadRequest{std::string("the request body is not valid JSON: ") + e.what(), ""};
  }
}

QueryOptions ParseQueryBody(const json& body, size_t max_chars, std::string& instruction) {
  if (!body.is_object()) throw BadRequest{"the request body must be a JSON object", ""};
  static const std::set<std::string> known = {"instruction", "method", "alpha",      "coverage",
                                              "randomized",  "sets",   "confidence", "seed"};
  for (const auto& [key, value] : body.items()) {
    if (!known.count(key)) throw BadRequest{"unknown field '" + key + "'", key};
  }
  if (!body.contains("instruction")) throw BadRequest{"'instruction' is required", "instruction"};
  if (!body["instruction"].is_string()) throw BadRequest{"'instruction' must be a string", "instruction"};
  instruction = body["instruction"].get<std::string>();
  const auto length = Utf8Length(instruction);
  if (!length) throw BadRequest{"'instruction' is not valid UTF-8", "instruction"};
  if (*length > max_chars) {
    throw BadRequest{"'instruction' is longer than " + std::to_string(max_chars) + " characters", "instruction"};
  }
  if (instruction.find_first_not_of(" \t\r\n") == std::string::npos)
    throw BadRequest{"'instruction' is empty", "instruction"};
  QueryOptions q;
  // A string field read by the library's own parser, whose error names the choices.
  const auto choice = [&](const char* field, const char* choices, auto parse, auto& into) {
    if (!body.contains(field)) return;
    if (!body[field].is_string()) throw BadRequest{std::string("'") + field + "' must be a string: " + choices, field};
    try {
      into = parse(body[field].get<std::string>());
    } catch (const Error& e) {
      throw BadRequest{e.what(), field};
    }
  };
  choice("method", "acp, raps, cp or top1", ParseConformalMethod, q.method);
  choice("coverage", "any or all", ParseCoverage, q.coverage);
  if (body.contains("alpha")) {
    const json& a = body["alpha"];
    if (a.is_string() && a.get<std::string>() == "best") {
      q.alpha_best = true;
    } else if (a.is_number()) {
      const double v = a.get<double>();
      if (!(v > 0 && v < 1)) throw BadRequest{"'alpha' must be in (0, 1)", "alpha"};
      q.alpha = v;
    } else {
      throw BadRequest{"'alpha' must be a number in (0, 1) or \"best\"", "alpha"};
    }
  }
  if (body.contains("randomized")) {
    if (!body["randomized"].is_boolean()) throw BadRequest{"'randomized' must be true or false", "randomized"};
    q.sets = body["randomized"].get<bool>() ? SetKind::kRandomized : SetKind::kConservative;
  }
  if (body.contains("sets")) {
    const std::optional<SetKind> from_randomized = q.sets;
    SetKind sets = SetKind::kConservative;
    choice("sets", "conservative, randomized or tight", ParseSetKind, sets);
    if (from_randomized && *from_randomized != sets)
      throw BadRequest{"'randomized' and 'sets' disagree; give one of them", "sets"};
    q.sets = sets;
  }
  if (body.contains("confidence")) {
    const json& c = body["confidence"];
    if (!c.is_number() || !IsConfidence(c.get<double>()))
      throw BadRequest{"'confidence' must be 0 (the plain conformal quantile) or a number in [0.5, 1)", "confidence"};
    q.confidence = c.get<double>();
  }
  if (body.contains("seed")) {
    if (!body["seed"].is_number_unsigned()) throw BadRequest{"'seed' must be a non-negative integer", "seed"};
    q.seed = body["seed"].get<uint64_t>();
  }
  return q;
}

QueryOptions ParseQueryRequest(const std::string& text, size_t max_chars, std::string& instruction) {
  return ParseQueryBody(ParseRequestBody(text), max_chars, instruction);
}

}  // namespace openplace
