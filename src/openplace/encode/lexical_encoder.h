#pragma once
// The embedded default encoder: texts and labelled views as weighted WordNet
// concept vectors, with no model weights (see docs/DETECTION.md).
//
// A text maps to its content words (lemmatised by WordNet's morphology, multi-
// word collocations such as "living room" matched first). By default a text
// becomes a personalized PageRank over the whole WordNet graph started from
// the senses of its lemmas (WordNetGraph); a view becomes a bag of concepts:
// the class names of the labelled points it shows, each weighted by its pixel
// share, each name adding its senses' synsets, hypernyms (decaying per level),
// related synsets (derivationally related forms, part and member holonyms,
// attributes, similar-to, pertainyms) and the words of their definitions.
// Both live in one space of synsets, hashed with a sign into a fixed number
// of dimensions (feature hashing keeps inner products unbiased), then
// L2-normalised.
#include <filesystem>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "openplace/encode/encoder.h"
#include "openplace/encode/wordnet.h"
#include "openplace/encode/wordnet_graph.h"

namespace openplace {

struct LexicalEncoderOptions {
  std::filesystem::path wordnet_dir;  // empty: WordNet::DefaultDirectory()
  int dimension = 4096;               // hashed concept space
  // How a text becomes concepts. "pagerank" (default): a personalized
  // PageRank over the whole WordNet graph from the senses of the text's
  // words (WordNetGraph), each concept weighted by log(1 + its PageRank /
  // its global PageRank). "concepts": the senses' own synsets, hypernyms,
  // related synsets and definition words (the options below). On the
  // instruction bank, typing by prototypes: 0.778 against 0.650 (4 folds).
  std::string representation = "pagerank";
  WordNetGraphOptions graph;              // the graph and the walk ("pagerank")
  std::filesystem::path graph_cache_dir;  // where the graph is cached between processes; empty: rebuilt each time
  int pagerank_top = 8000;                // strongest concepts kept per text ("pagerank"; 2000 measured 0.06 worse)
  // A text's walk is the weighted sum of its lemmas' walks (PageRank is
  // linear in the teleport distribution), and each lemma's walk (one float
  // per synset, 0.47 MB) is kept for the next text that uses the lemma, up
  // to this many MB in all (least recently used dropped first): a new text of
  // known words then costs a sum instead of a walk. 0: every text is walked
  // as one teleport (the same vectors to float rounding). Not part of the
  // identity: it does not change the vectors.
  size_t walk_cache_mb = 256;
  // How a view's class names become concepts: "pagerank" or "concepts"
  // (both in the same hashed space of synsets, so a text's walk can be
  // compared with a view's bag of concepts).
  std::string view_representation = "concepts";
  // The options below shape the "concepts" representation.
  int hypernym_depth = 1;        // hypernym levels added above each sense (3 measured worse for typing)
  double hypernym_decay = 0.5;   // weight factor per hypernym level
  double relation_weight = 0.5;  // related synsets, split over their number (1/sqrt n)
  double gloss_weight = 0.5;     // definition words, split over their number (1/sqrt n)
  int gloss_hypernym_depth = 2;  // hypernym levels added above a definition word's senses
  double mention_weight =
      0;  // synsets whose definition uses the word, split over their number (1/sqrt n); off: measured no gain
  int mention_hypernym_depth = 1;     // hypernym levels added above those synsets
  double sense_rank_decay = 0.7;      // sense i's prior is (tag_count + 1) * decay^i
  bool frequency_weighting = true;    // weight a word by 1 / log2(2 + its tag count): "need" < "toilet"
  bool specificity_weighting = true;  // weight a concept by 1 / (1 + ln(1 + its hyponym count)): "room" < "kitchen"
  double view_share_exponent = 1.0;   // a class's weight in a view is (pixel share)^exponent
  // The weight of the building's own surfaces in a view against its contents:
  // every room shows walls, floor and ceiling (three quarters of a view's
  // pixels), which say nothing about its type. Classes named in
  // `structural_classes` (any case) count `structural_weight` times their share.
  // 0.3 (against 1, 0.1 and 0): zero-shot room types on 12 synthetic
  // buildings 0.567 -> 0.593; held out, with the calibration refitted, room
  // types 0.807 -> 0.871 (synthetic) and instruction top-1 0.719 -> 0.729,
  // 0.707 -> 0.747 (R2V), 0.682 -> 0.746 (CubiCasa), docs/DETECTION.md.
  double structural_weight = 0.3;
  std::vector<std::string> structural_classes = {"wall", "floor", "ceiling", "door", "door frame", "window", "unknown"};
  double logit_scale = 40;  // default softmax temperature over rooms
  void Check() const;
};

class LexicalEncoder final : public Encoder {
 public:
  // Opens WordNet; throws FileError when its files are missing.
  explicit LexicalEncoder(LexicalEncoderOptions options = {});
  LexicalEncoder(std::shared_ptr<const WordNet> wordnet, LexicalEncoderOptions options);

  std::string Name() const override { return "lexical"; }
  std::string Identity() const override;
  int Dimension() const override { return options_.dimension; }
  double DefaultLogitScale() const override { return options_.logit_scale; }
  nlohmann::json Options() const override;
  bool NeedsLabels() const override { return true; }
  EmbeddingMatrix EncodeViews(const std::vector<const View*>& views) const override;
  EmbeddingMatrix EncodeTexts(const std::vector<std::string>& texts) const override;
  // Each text as one class name of a view (view_representation).
  EmbeddingMatrix EncodeViewTexts(const std::vector<std::string>& texts) const override;

  // The content words of a text after collocation matching, in order (for
  // explanations and tests): "I'm in the living room" -> {"living_room"}.
  std::vector<std::string> ContentWords(const std::string& text) const;
  // The strongest concepts of a text, best first, as "lemma.pos" strings.
  std::vector<std::pair<std::string, double>> TopConcepts(const std::string& text, int count) const;
  // The concepts an instruction `a` shares with a view's class name `b`
  // (each in its representation), by the product of their weights, best
  // first: why a view's classes match an instruction.
  std::vector<std::pair<std::string, double>> SharedConcepts(const std::string& a, const std::string& b,
                                                             int count) const;
  const WordNet& wordnet() const { return *wordnet_; }

 private:
  using SparseVector = std::vector<std::pair<uint32_t, float>>;  // (hashed dimension, value)
  using ConceptMap = std::unordered_map<uint64_t, double>;       // synset key -> weight

  void AddSynset(SynsetId id, double weight, int hypernym_depth, bool expand, ConceptMap& concepts) const;
  // Returns false when no part of speech knows the word.
  bool AddWord(const std::string& word, double weight, int hypernym_depth, bool expand, ConceptMap& concepts,
               bool nouns_and_verbs_only = false) const;
  ConceptMap PhraseConcepts(const std::string& text, const std::string& representation) const;
  ConceptMap PageRankConcepts(const std::string& text) const;
  // The kept concepts of a text's walk: graph nodes in increasing order and
  // their weights (unit L2 norm); both empty when the text has no lemma.
  void WalkConcepts(const std::string& text, std::vector<uint32_t>& kept_nodes, std::vector<float>& kept_weights) const;
  // A lemma's senses as a teleport distribution (rank-decayed priors) and
  // the lemma's weight in a text (1 / log2(2 + its tag count)).
  struct LemmaTeleport {
    std::string lemma;
    double weight = 0;                               // per use
    int uses = 1;                                    // how often the text uses the lemma
    std::vector<std::pair<uint32_t, float>> senses;  // summing to 1
  };
  std::vector<LemmaTeleport> TextLemmas(const std::string& text) const;
  // A content word's lemmas (each used once), kept for the next text.
  std::shared_ptr<const std::vector<LemmaTeleport>> WordLemmas(const std::string& word) const;
  // The vectors whose weighted sum is the text's PR / PR_global: its lemmas'
  // kept walks, or (walk_cache_mb 0) one walk from the whole text.
  void TextWalkParts(const std::vector<LemmaTeleport>& lemmas,
                     std::vector<std::shared_ptr<const std::vector<float>>>& parts,
                     std::vector<float>& coefficients) const;
  // PR / PR_global in place, 0 where PR_global is 0.
  void ToRatio(std::vector<float>& rank) const;
  // Each lemma's walk as PR / PR_global, from the walk cache or walked now.
  std::vector<std::shared_ptr<const std::vector<float>>> LemmaWalks(const std::vector<LemmaTeleport>& lemmas) const;
  bool IsStructural(const std::string& class_name) const;  // one of structural_classes (any case)
  const WordNetGraph& Graph() const;                       // read from the cache or built on first use (about 1.5 s)
  std::shared_ptr<const SparseVector> CachedPhrase(const std::string& text, const std::string& representation) const;
  void Accumulate(const SparseVector& sparse, double weight, float* dense) const;
  // "lemma.pos" names of the first `count` (synset key, weight) pairs.
  std::vector<std::pair<std::string, double>> NamedConcepts(const std::vector<std::pair<uint64_t, double>>& sorted,
                                                            int count) const;

  std::shared_ptr<const WordNet> wordnet_;
  LexicalEncoderOptions options_;
  mutable std::once_flag identity_once_, graph_once_;
  mutable std::string identity_;
  mutable std::unique_ptr<const WordNetGraph> graph_;
  // Set with the graph: 1 / global PageRank (0 where it is 0), and each
  // node's hashed dimension with its sign in the top bit.
  mutable std::vector<float> inverse_global_;
  mutable std::vector<uint32_t> node_hash_;
  mutable std::mutex cache_mutex_;
  mutable std::unordered_map<std::string, std::shared_ptr<const SparseVector>> phrase_cache_;
  mutable size_t cached_entries_ = 0;
  // Per-lemma walks, most recently used first, and each word's lemmas.
  using WalkList = std::list<std::pair<std::string, std::shared_ptr<const std::vector<float>>>>;
  mutable std::mutex walk_mutex_;
  mutable WalkList walk_lru_;
  mutable std::unordered_map<std::string, WalkList::iterator> walk_of_;
  mutable std::unordered_map<std::string, std::shared_ptr<const std::vector<LemmaTeleport>>> word_lemmas_;
};

// Lower-cased alphabetic tokens of a text ("I'm" -> "i", "m").
std::vector<std::string> Tokenize(const std::string& text);
// The definitions of a WordNet gloss without its quoted examples.
std::string GlossDefinitions(const std::string& gloss);
// English function words (pronouns, articles, prepositions, auxiliaries):
// grammar, not domain knowledge; every meaning comes from WordNet.
bool IsStopWord(std::string_view word);

}  // namespace openplace
