#include "openplace/encode/clip_tokenizer.h"

#define PCRE2_CODE_UNIT_WIDTH 8
#include <pcre2.h>

#include <locale.h>
#include <clocale>
#include <cwctype>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/io/json_number.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

// UTF-8 encoding of a code point.
std::string Utf8(uint32_t cp) {
  std::string s;
  if (cp < 0x80) {
    s += char(cp);
  } else if (cp < 0x800) {
    s += char(0xC0 | (cp >> 6));
    s += char(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    s += char(0xE0 | (cp >> 12));
    s += char(0x80 | ((cp >> 6) & 0x3F));
    s += char(0x80 | (cp & 0x3F));
  } else {
    s += char(0xF0 | (cp >> 18));
    s += char(0x80 | ((cp >> 12) & 0x3F));
    s += char(0x80 | ((cp >> 6) & 0x3F));
    s += char(0x80 | (cp & 0x3F));
  }
  return s;
}

// Decodes UTF-8 leniently (an invalid byte stands for U+FFFD).
std::vector<uint32_t> CodePoints(const std::string& s) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < s.size();) {
    const auto c = uint8_t(s[i]);
    int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (len == 0 || i + size_t(len) > s.size()) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    uint32_t cp = len == 1 ? c : c & (0x7F >> len);
    bool ok = true;
    for (int k = 1; k < len; ++k) {
      const auto n = uint8_t(s[i + size_t(k)]);
      ok = ok && (n >> 6) == 2;
      cp = (cp << 6) | (n & 0x3F);
    }
    out.push_back(ok ? cp : 0xFFFD);
    i += ok ? size_t(len) : 1;
  }
  return out;
}

// html.unescape for the entities that occur in captions and instructions.
std::string Unescape(const std::string& s) {
  static const std::map<std::string, uint32_t> named = {{"amp", '&'},  {"lt", '<'},    {"gt", '>'},
                                                        {"quot", '"'}, {"apos", '\''}, {"nbsp", 0xA0}};
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '&') {
      const size_t semi = s.find(';', i);
      if (semi != std::string::npos && semi - i <= 10) {
        const std::string name = s.substr(i + 1, semi - i - 1);
        uint32_t cp = 0;
        if (!name.empty() && name[0] == '#') {
          const bool hex = name.size() > 1 && (name[1] == 'x' || name[1] == 'X');
          try {
            cp = uint32_t(std::stoul(name.substr(hex ? 2 : 1), nullptr, hex ? 16 : 10));
          } catch (...) {
            cp = 0;
          }
        } else if (const auto it = named.find(name); it != named.end()) {
          cp = it->second;
        }
        if (cp > 0 && cp < 0x110000) {
          out += Utf8(cp);
          i = semi;
          continue;
        }
      }
    }
    out += s[i];
  }
  return out;
}

}  // namespace

struct ClipTokenizer::Regex {
  pcre2_code* code = nullptr;
  ~Regex() {
    if (code) pcre2_code_free(code);
  }
};

ClipTokenizer::ClipTokenizer(const std::filesystem::path& vocab_json, const std::filesystem::path& merges_txt)
    : regex_(std::make_unique<Regex>()) {
  try {
    const auto vocab = nlohmann::json::parse(ReadFileToString(vocab_json, size_t(1) << 28));
    for (const auto& [token, id] : vocab.items()) vocab_[token] = JsonInteger<int32_t>(id, token);
  } catch (const nlohmann::json::exception& e) {
    throw FileError(vocab_json.string(), std::string("not a token -> id JSON object: ") + e.what());
  }
  const auto find = [&](const char* token) {
    const auto it = vocab_.find(token);
    if (it == vocab_.end()) throw FileError(vocab_json.string(), std::string("no ") + token + " token");
    return it->second;
  };
  start_id_ = find("<|startoftext|>");
  end_id_ = find("<|endoftext|>");
  std::istringstream merges(ReadFileToString(merges_txt, size_t(1) << 28));
  std::string line;
  int rank = 0, number = 0;
  while (std::getline(merges, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || (number == 1 && line.rfind("#version", 0) == 0)) continue;
    const size_t space = line.find(' ');
    if (space == std::string::npos || space == 0 || space + 1 >= line.size()) {
      throw FileError(merges_txt.string() + ":" + std::to_string(number), "not a merge \"a b\"");
    }
    ranks_.emplace(std::make_pair(line.substr(0, space), line.substr(space + 1)), rank++);
  }
  // GPT-2's byte <-> printable character table.
  byte_to_unicode_.resize(256);
  int extra = 0;
  for (int b = 0; b < 256; ++b) {
    const bool printable = (b >= '!' && b <= '~') || (b >= 0xA1 && b <= 0xAC) || (b >= 0xAE && b <= 0xFF);
    byte_to_unicode_[size_t(b)] = Utf8(printable ? uint32_t(b) : uint32_t(256 + extra++));
  }
  int error = 0;
  PCRE2_SIZE offset = 0;
  const char* pattern =
      R"(<\|startoftext\|>|<\|endoftext\|>|'s|'t|'re|'ve|'m|'ll|'d|[\p{L}]+|[\p{N}]|[^\s\p{L}\p{N}]+)";
  regex_->code =
      pcre2_compile(reinterpret_cast<PCRE2_SPTR>(pattern), PCRE2_ZERO_TERMINATED,
                    PCRE2_UTF | PCRE2_UCP | PCRE2_CASELESS | PCRE2_MATCH_INVALID_UTF, &error, &offset, nullptr);
  if (regex_->code == nullptr)
    throw Error("CLIP tokenizer: the pattern did not compile (PCRE2 error " + std::to_string(error) + ")");
}

ClipTokenizer::~ClipTokenizer() = default;

std::string ClipTokenizer::Clean(const std::string& text) {
  // basic_clean (html.unescape twice), whitespace_clean, then lower().
  const std::string unescaped = Unescape(Unescape(text));
  static locale_t utf8 = newlocale(LC_CTYPE_MASK, "C.UTF-8", locale_t(0));
  std::string out;
  bool space = false;
  for (const uint32_t cp : CodePoints(unescaped)) {
    const bool ws = cp < 0x80 ? std::isspace(int(cp)) != 0 : (utf8 && iswspace_l(wint_t(cp), utf8));
    if (ws) {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    const uint32_t lower =
        utf8 ? uint32_t(towlower_l(wint_t(cp), utf8)) : (cp < 0x80 ? uint32_t(std::tolower(int(cp))) : cp);
    out += Utf8(lower);
  }
  return out;
}

std::vector<std::string> ClipTokenizer::Pieces(const std::string& cleaned) const {
  std::vector<std::string> pieces;
  pcre2_match_data* match = pcre2_match_data_create_from_pattern(regex_->code, nullptr);
  PCRE2_SIZE start = 0;
  while (start < cleaned.size()) {
    const int rc = pcre2_match(regex_->code, reinterpret_cast<PCRE2_SPTR>(cleaned.data()), cleaned.size(), start, 0,
                               match, nullptr);
    if (rc < 0) break;
    const PCRE2_SIZE* ov = pcre2_get_ovector_pointer(match);
    if (ov[1] == ov[0]) {
      start = ov[1] + 1;
      continue;
    }
    pieces.push_back(cleaned.substr(ov[0], ov[1] - ov[0]));
    start = ov[1];
  }
  pcre2_match_data_free(match);
  return pieces;
}

std::string ClipTokenizer::Bpe(const std::string& piece) const {
  // Symbols: the byte-mapped characters, the last one marked as a word end.
  std::vector<std::string> word;
  for (const uint8_t b : piece) word.push_back(byte_to_unicode_[b]);
  if (word.empty()) return "";
  word.back() += "</w>";
  while (word.size() > 1) {
    int best = -1;
    size_t at = 0;
    for (size_t i = 0; i + 1 < word.size(); ++i) {
      const auto it = ranks_.find({word[i], word[i + 1]});
      if (it != ranks_.end() && (best < 0 || it->second < best)) {
        best = it->second;
        at = i;
      }
    }
    if (best < 0) break;
    // Merge every occurrence of the best pair, left to right.
    const std::string a = word[at], b = word[at + 1];
    std::vector<std::string> merged;
    for (size_t i = 0; i < word.size();) {
      if (i + 1 < word.size() && word[i] == a && word[i + 1] == b) {
        merged.push_back(a + b);
        i += 2;
      } else {
        merged.push_back(word[i++]);
      }
    }
    word = std::move(merged);
  }
  std::string out;
  for (size_t i = 0; i < word.size(); ++i) out += (i ? " " : "") + word[i];
  return out;
}

std::vector<int32_t> ClipTokenizer::Encode(const std::string& text) const {
  std::vector<int32_t> ids;
  for (const std::string& piece : Pieces(Clean(text))) {
    std::istringstream symbols(Bpe(piece));
    std::string symbol;
    while (symbols >> symbol) {
      const auto it = vocab_.find(symbol);
      if (it == vocab_.end()) throw Error("CLIP tokenizer: '" + symbol + "' is not in the vocabulary");
      ids.push_back(it->second);
    }
  }
  return ids;
}

std::vector<int32_t> ClipTokenizer::EncodeForModel(const std::string& text, int context_length, int32_t pad_id) const {
  Require(context_length >= 2, "CLIP tokenizer: context length must be at least 2");
  std::vector<int32_t> ids = {start_id_};
  for (const int32_t id : Encode(text)) ids.push_back(id);
  ids.push_back(end_id_);
  if (int(ids.size()) > context_length) {
    ids.resize(size_t(context_length));
    ids.back() = end_id_;  // truncation keeps the end token, as CLIP's tokenize(truncate=True)
  }
  ids.resize(size_t(context_length), pad_id);
  return ids;
}

}  // namespace openplace
