#include "openplace/encode/wordnet.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <unordered_map>

#include "openplace/util/error.h"
#include "openplace/util/mapped_file.h"

namespace openplace {
namespace {

constexpr std::array<const char*, kWordPosCount> kPosNames = {"noun", "verb", "adj", "adv"};

// Splits `text` at single spaces (WordNet's field separator), skipping empties.
std::vector<std::string_view> Fields(std::string_view text) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && text[i] == ' ') ++i;
    size_t j = i;
    while (j < text.size() && text[j] != ' ') ++j;
    if (j > i) fields.push_back(text.substr(i, j - i));
    i = j;
  }
  return fields;
}

// Calls fn(line, offset_of_line) for every line of `text` (without the newline).
template <typename Fn>
void ForEachLine(std::string_view text, Fn fn) {
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    fn(text.substr(pos, end - pos), pos);
    pos = end + 1;
  }
}

bool ParseInt(std::string_view field, int base, long& value) {
  const auto result = std::from_chars(field.data(), field.data() + field.size(), value, base);
  return result.ec == std::errc() && result.ptr == field.data() + field.size();
}

bool PosFromChar(char c, WordPos& pos) {
  switch (c) {
    case 'n':
      pos = WordPos::kNoun;
      return true;
    case 'v':
      pos = WordPos::kVerb;
      return true;
    case 'a':
    case 's':
      pos = WordPos::kAdj;
      return true;
    case 'r':
      pos = WordPos::kAdv;
      return true;
    default:
      return false;
  }
}

// 64-bit multiply-xorshift hash over 8-byte words: fast enough to hash the
// 28 MB database at every open (FNV-1a byte by byte would take 5x longer).
uint64_t HashBytes(std::string_view bytes, uint64_t h) {
  constexpr uint64_t kMul = 0x9E3779B97F4A7C15ull;
  size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    uint64_t word;
    std::memcpy(&word, bytes.data() + i, 8);
    h = (h ^ word) * kMul;
    h ^= h >> 29;
  }
  for (; i < bytes.size(); ++i) h = (h ^ uint8_t(bytes[i])) * 0x100000001B3ull;
  return h ^ (h >> 32) ^ bytes.size();
}

struct StringHash {
  using is_transparent = void;
  size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
};

}  // namespace

char WordPosChar(WordPos pos) { return "nvar"[int(pos)]; }

struct WordNet::Tables {
  std::array<MappedFile, kWordPosCount> index, data;
  // lemma -> its index line (views into the mapped index files)
  std::array<std::unordered_map<std::string_view, std::string_view, StringHash, std::equal_to<>>, kWordPosCount> lines;
  // "lemma%<pos>" + sense number -> tag count
  std::unordered_map<std::string, std::vector<int>, StringHash, std::equal_to<>> counts;
  std::array<std::unordered_map<std::string, std::vector<std::string>, StringHash, std::equal_to<>>, kWordPosCount>
      exceptions;
  std::unordered_map<std::string, std::vector<SynsetId>, StringHash, std::equal_to<>> gloss_mentions;
};

WordNet::WordNet() : tables_(std::make_unique<Tables>()) {}
WordNet::~WordNet() = default;

std::filesystem::path WordNet::DefaultDirectory() {
  if (const char* dir = std::getenv("OPENPLACE_WORDNET_DIR"); dir != nullptr && *dir) return dir;
  if (const char* dir = std::getenv("WNSEARCHDIR"); dir != nullptr && *dir) return dir;
  return "/usr/share/wordnet";
}

std::shared_ptr<const WordNet> WordNet::Open(const std::filesystem::path& dir) {
  std::shared_ptr<WordNet> wn(new WordNet());
  wn->directory_ = dir;
  Tables& t = *wn->tables_;
  if (!std::filesystem::is_directory(dir)) {
    throw FileError(dir.string(),
                    "not a WordNet directory (install Debian's wordnet-base, or set OPENPLACE_WORDNET_DIR)");
  }
  uint64_t hash = 0x243F6A8885A308D3ull;
  for (int p = 0; p < kWordPosCount; ++p) {
    const auto index_path = dir / (std::string("index.") + kPosNames[p]);
    const auto data_path = dir / (std::string("data.") + kPosNames[p]);
    t.index[p] = MappedFile(index_path);
    t.data[p] = MappedFile(data_path);
    hash = HashBytes(t.index[p].view(), hash);
    hash = HashBytes(t.data[p].view(), hash);
    ForEachLine(t.index[p].view(), [&](std::string_view line, size_t) {
      if (line.empty() || line[0] == ' ') return;  // licence header lines start with two spaces
      const size_t space = line.find(' ');
      if (space == std::string_view::npos || space + 2 > line.size() || line[space + 1] != WordPosChar(WordPos(p))) {
        throw FileError(index_path.string(), "malformed index line '" + std::string(line.substr(0, 60)) + "'");
      }
      t.lines[p].emplace(line.substr(0, space), line);
    });
    if (t.lines[p].empty()) throw FileError(index_path.string(), "no index entries");

    const auto exc_path = dir / (std::string(kPosNames[p]) + ".exc");
    if (std::filesystem::exists(exc_path)) {
      MappedFile exc(exc_path);
      hash = HashBytes(exc.view(), hash);
      ForEachLine(exc.view(), [&](std::string_view line, size_t) {
        const auto fields = Fields(line);
        if (fields.size() < 2) return;
        auto& bases = t.exceptions[p][std::string(fields[0])];
        for (size_t i = 1; i < fields.size(); ++i) bases.emplace_back(fields[i]);
      });
    }
  }
  const auto cnt_path = dir / "cntlist.rev";
  if (std::filesystem::exists(cnt_path)) {
    MappedFile cnt(cnt_path);
    hash = HashBytes(cnt.view(), hash);
    ForEachLine(cnt.view(), [&](std::string_view line, size_t) {
      const auto fields = Fields(line);
      // sense_key sense_number tag_cnt, sense_key = lemma%ss_type:lex_filenum:lex_id:head_word:head_id
      if (fields.size() != 3) return;
      const size_t percent = fields[0].find('%');
      if (percent == std::string_view::npos || percent + 1 >= fields[0].size()) return;
      static constexpr char kSsTypeToPos[] = {'?', 'n', 'v', 'a', 'r', 'a'};
      const int ss_type = fields[0][percent + 1] - '0';
      long sense = 0, count = 0;
      if (ss_type < 1 || ss_type > 5 || !ParseInt(fields[1], 10, sense) || !ParseInt(fields[2], 10, count) ||
          sense < 1 || sense > 1000) {
        return;
      }
      std::string key(fields[0].substr(0, percent));
      key += '%';
      key += kSsTypeToPos[ss_type];
      auto& list = t.counts[key];
      if (list.size() < size_t(sense)) list.resize(size_t(sense), 0);
      list[size_t(sense - 1)] += int(count);
    });
  }
  wn->content_hash_ = hash;
  return wn;
}

size_t WordNet::LemmaCount() const {
  size_t n = 0;
  for (const auto& map : tables_->lines) n += map.size();
  return n;
}

bool WordNet::HasLemma(std::string_view lemma, WordPos pos) const {
  return tables_->lines[int(pos)].find(lemma) != tables_->lines[int(pos)].end();
}

std::vector<WordSense> WordNet::Senses(std::string_view lemma, WordPos pos) const {
  const auto& lines = tables_->lines[int(pos)];
  const auto it = lines.find(lemma);
  if (it == lines.end()) return {};
  const auto fields = Fields(it->second);
  const auto bad = [&] {
    return FileError((directory_ / (std::string("index.") + kPosNames[int(pos)])).string(),
                     "malformed entry for '" + std::string(lemma) + "'");
  };
  // lemma pos synset_cnt p_cnt [ptr_symbol...] sense_cnt tagsense_cnt synset_offset...
  long synset_cnt = 0, p_cnt = 0;
  if (fields.size() < 4 || !ParseInt(fields[2], 10, synset_cnt) || !ParseInt(fields[3], 10, p_cnt) || p_cnt < 0) {
    throw bad();
  }
  const size_t first_offset = 4 + size_t(p_cnt) + 2;
  if (synset_cnt < 1 || fields.size() != first_offset + size_t(synset_cnt)) throw bad();
  std::string key(lemma);
  key += '%';
  key += WordPosChar(pos);
  const auto counts = tables_->counts.find(key);
  std::vector<WordSense> senses;
  senses.reserve(size_t(synset_cnt));
  for (long i = 0; i < synset_cnt; ++i) {
    long offset = 0;
    if (!ParseInt(fields[first_offset + size_t(i)], 10, offset) || offset < 0) throw bad();
    WordSense sense;
    sense.synset = {pos, uint32_t(offset)};
    sense.sense_number = int(i + 1);
    if (counts != tables_->counts.end() && size_t(i) < counts->second.size())
      sense.tag_count = counts->second[size_t(i)];
    senses.push_back(sense);
  }
  return senses;
}

std::vector<std::string> WordNet::BaseForms(std::string_view word, WordPos pos) const {
  // Detachment rules of morphy(7WN), per part of speech.
  struct Rule {
    const char* suffix;
    const char* ending;
  };
  static const std::vector<Rule> kRules[kWordPosCount] = {
      {{"s", ""},
       {"ses", "s"},
       {"xes", "x"},
       {"zes", "z"},
       {"ches", "ch"},
       {"shes", "sh"},
       {"men", "man"},
       {"ies", "y"}},
      {{"s", ""}, {"ies", "y"}, {"es", "e"}, {"es", ""}, {"ed", "e"}, {"ed", ""}, {"ing", "e"}, {"ing", ""}},
      {{"er", ""}, {"est", ""}, {"er", "e"}, {"est", "e"}},
      {}};
  std::vector<std::string> forms;
  const auto add = [&](std::string form) {
    for (const auto& f : forms) {
      if (f == form) return;
    }
    if (HasLemma(form, pos)) forms.push_back(std::move(form));
  };
  const auto& exceptions = tables_->exceptions[int(pos)];
  if (const auto it = exceptions.find(word); it != exceptions.end()) {
    for (const auto& base : it->second) add(base);
  }
  add(std::string(word));
  // A word that is a lemma (or an exception) is taken as it is: "bed" is not
  // "be" + "d". A noun ending in "ss" is not a plural ("glass", "dress").
  const bool skip_rules =
      !forms.empty() || (pos == WordPos::kNoun && word.size() > 2 && word.substr(word.size() - 2) == "ss");
  if (!skip_rules) {
    for (const Rule& rule : kRules[int(pos)]) {
      const std::string_view suffix = rule.suffix;
      if (word.size() > suffix.size() && word.substr(word.size() - suffix.size()) == suffix) {
        add(std::string(word.substr(0, word.size() - suffix.size())) + rule.ending);
      }
    }
  }
  return forms;
}

std::vector<SynsetId> WordNet::AllSynsets() const {
  std::vector<SynsetId> ids;
  for (int p = 0; p < kWordPosCount; ++p) {
    ForEachLine(tables_->data[p].view(), [&](std::string_view line, size_t line_start) {
      // The license header lines start with a space; a synset line with its offset.
      if (!line.empty() && line[0] != ' ') ids.push_back({WordPos(p), uint32_t(line_start)});
    });
  }
  return ids;
}

void WordNet::BuildGlossIndex() const {
  Tables& t = *tables_;
  // Distinct gloss tokens are few (~60k): their base forms are looked up once.
  std::unordered_map<std::string, std::vector<std::string>, StringHash, std::equal_to<>> bases;
  std::string token;
  for (int p = 0; p < kWordPosCount; ++p) {
    ForEachLine(t.data[p].view(), [&](std::string_view line, size_t line_start) {
      if (line.empty() || line[0] == ' ') return;
      const size_t bar = line.find(" | ");
      if (bar == std::string_view::npos) return;
      const SynsetId id{WordPos(p), uint32_t(line_start)};
      std::string_view gloss = line.substr(bar + 3);
      // Definitions only: stop at the first quoted example.
      if (const size_t quote = gloss.find('"'); quote != std::string_view::npos) gloss = gloss.substr(0, quote);
      std::vector<std::string_view> seen;
      size_t i = 0;
      while (i < gloss.size()) {
        while (i < gloss.size() && !std::isalpha(static_cast<unsigned char>(gloss[i]))) ++i;
        size_t j = i;
        token.clear();
        while (j < gloss.size() && std::isalpha(static_cast<unsigned char>(gloss[j]))) {
          token += char(std::tolower(static_cast<unsigned char>(gloss[j])));
          ++j;
        }
        i = j;
        if (token.size() < 3) continue;
        auto it = bases.find(token);
        if (it == bases.end()) {
          std::vector<std::string> forms = BaseForms(token, WordPos::kNoun);
          for (auto& f : BaseForms(token, WordPos::kVerb)) {
            if (std::find(forms.begin(), forms.end(), f) == forms.end()) forms.push_back(std::move(f));
          }
          it = bases.emplace(token, std::move(forms)).first;
        }
        for (const auto& base : it->second) {
          if (std::find(seen.begin(), seen.end(), std::string_view(base)) != seen.end()) continue;  // once per gloss
          seen.push_back(base);
          t.gloss_mentions[base].push_back(id);
        }
      }
    });
  }
}

const std::vector<SynsetId>& WordNet::GlossMentions(std::string_view lemma) const {
  std::call_once(gloss_once_, [this] { BuildGlossIndex(); });
  static const std::vector<SynsetId> kNone;
  const auto it = tables_->gloss_mentions.find(lemma);
  return it == tables_->gloss_mentions.end() ? kNone : it->second;
}

Synset WordNet::ReadSynset(SynsetId id) const {
  const MappedFile& file = tables_->data[int(id.pos)];
  const auto bad = [&](const std::string& what) {
    return FileError(file.path().string(), "synset at offset " + std::to_string(id.offset) + ": " + what);
  };
  const std::string_view text = file.view();
  if (id.offset >= text.size()) throw bad("offset past the end of the file");
  size_t end = text.find('\n', id.offset);
  if (end == std::string_view::npos) end = text.size();
  const std::string_view line = text.substr(id.offset, end - id.offset);
  const size_t bar = line.find(" | ");
  Synset synset;
  synset.id = id;
  if (bar != std::string_view::npos) {
    synset.gloss = std::string(line.substr(bar + 3));
    while (!synset.gloss.empty() && synset.gloss.back() == ' ') synset.gloss.pop_back();
  }
  const auto fields = Fields(bar == std::string_view::npos ? line : line.substr(0, bar));
  // synset_offset lex_filenum ss_type w_cnt word lex_id [word lex_id...] p_cnt [ptr...] [frames...]
  long offset = -1, w_cnt = 0, p_cnt = 0;
  if (fields.size() < 4 || !ParseInt(fields[0], 10, offset) || offset != long(id.offset)) {
    throw bad("the line there does not start with this offset");
  }
  if (!ParseInt(fields[3], 16, w_cnt) || w_cnt < 1 || fields.size() < 4 + 2 * size_t(w_cnt) + 1) {
    throw bad("bad word count");
  }
  for (long i = 0; i < w_cnt; ++i) {
    std::string_view word = fields[4 + 2 * size_t(i)];
    if (const size_t paren = word.find('('); paren != std::string_view::npos)
      word = word.substr(0, paren);  // "(a)", "(ip)" markers
    std::string lower(word);
    for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
    synset.words.push_back(std::move(lower));
  }
  size_t f = 4 + 2 * size_t(w_cnt);
  if (!ParseInt(fields[f], 10, p_cnt) || p_cnt < 0 || fields.size() < f + 1 + 4 * size_t(p_cnt)) {
    throw bad("bad pointer count");
  }
  ++f;
  for (long i = 0; i < p_cnt; ++i, f += 4) {
    WordNetPointer ptr;
    ptr.symbol = std::string(fields[f]);
    long target = 0;
    if (!ParseInt(fields[f + 1], 10, target) || target < 0 || fields[f + 2].size() != 1 ||
        !PosFromChar(fields[f + 2][0], ptr.target.pos)) {
      throw bad("bad pointer " + std::to_string(i));
    }
    ptr.target.offset = uint32_t(target);
    synset.pointers.push_back(std::move(ptr));
  }
  return synset;
}

}  // namespace openplace
