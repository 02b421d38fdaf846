#pragma once
// Read access to a WordNet 3.0 database in its original file format
// (Princeton's wndb(5): index.<pos>, data.<pos>, <pos>.exc, cntlist.rev), as
// Debian's wordnet-base installs it in /usr/share/wordnet. The data files are
// memory-mapped and a synset is parsed from its byte offset when asked for, so
// opening the database costs only the index and exception tables.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace openplace {

enum class WordPos : uint8_t { kNoun = 0, kVerb = 1, kAdj = 2, kAdv = 3 };
inline constexpr int kWordPosCount = 4;
char WordPosChar(WordPos pos);  // 'n', 'v', 'a', 'r'

// A synset: its part of speech and byte offset in data.<pos>.
struct SynsetId {
  WordPos pos = WordPos::kNoun;
  uint32_t offset = 0;
  uint64_t Key() const { return (uint64_t(pos) << 32) | offset; }
  bool operator==(const SynsetId&) const = default;
};

struct WordNetPointer {
  std::string symbol;  // wndb(5) pointer symbol: "@" hypernym, "+" derivation, "#p" part holonym, ...
  SynsetId target;
};

struct Synset {
  SynsetId id;
  std::vector<std::string> words;  // lemmas, '_' between the words of a collocation
  std::vector<WordNetPointer> pointers;
  std::string gloss;  // definitions and quoted examples, as in the file
};

struct WordSense {
  SynsetId synset;
  int sense_number = 0;  // 1 = most frequent, as ordered by the index
  int tag_count = 0;     // times tagged in the semantic concordance (cntlist.rev)
};

class WordNet {
 public:
  // The directory holding index.noun, data.noun, ...; throws FileError naming
  // the first missing or malformed file.
  static std::shared_ptr<const WordNet> Open(const std::filesystem::path& dir);
  // $OPENPLACE_WORDNET_DIR, else $WNSEARCHDIR, else /usr/share/wordnet.
  static std::filesystem::path DefaultDirectory();

  ~WordNet();
  WordNet(const WordNet&) = delete;
  WordNet& operator=(const WordNet&) = delete;

  // Senses of a lemma in index form (lower case, '_' between words), most
  // frequent first; empty when the lemma is not in that part of speech.
  std::vector<WordSense> Senses(std::string_view lemma, WordPos pos) const;
  bool HasLemma(std::string_view lemma, WordPos pos) const;
  // WordNet's morphology ("morphy"): the exception list and the word itself
  // when it is a lemma; only when neither gives a lemma, the detachment rules
  // of its part of speech. Only lemmas are returned, without duplicates.
  std::vector<std::string> BaseForms(std::string_view word, WordPos pos) const;
  // Parses the synset at its offset; throws FileError when the offset does
  // not start a synset line.
  Synset ReadSynset(SynsetId id) const;

  // The synsets whose definition (gloss without its quoted examples) uses
  // the noun or verb `lemma` in any inflection: "kitchen" -> the stove ("a
  // kitchen appliance used for cooking food"), the kitchenette, ... Built on
  // first use from all glosses (about 0.2 s), then shared.
  const std::vector<SynsetId>& GlossMentions(std::string_view lemma) const;

  // Every synset of the database, nouns, verbs, adjectives, adverbs in file order.
  std::vector<SynsetId> AllSynsets() const;

  // 64-bit hash of every file the database was read from (identity of the data).
  uint64_t ContentHash() const { return content_hash_; }
  const std::filesystem::path& directory() const { return directory_; }
  size_t LemmaCount() const;

 private:
  WordNet();
  struct Tables;
  void BuildGlossIndex() const;
  std::unique_ptr<Tables> tables_;
  mutable std::once_flag gloss_once_;
  std::filesystem::path directory_;
  uint64_t content_hash_ = 0;
};

}  // namespace openplace
