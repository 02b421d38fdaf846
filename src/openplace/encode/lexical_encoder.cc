#include "openplace/encode/lexical_encoder.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>
#include <unordered_set>

#include "openplace/encode/walk_sum.h"
#include "openplace/util/error.h"
#include "openplace/util/parallel.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {

// Closed-class English words. They carry grammar, not meaning, and several of
// them are also WordNet lemmas with unwanted senses ("i" = iodine, "am" =
// americium, "can" = a container), which is why they are dropped before lookup.
const std::unordered_set<std::string_view>& StopWords() {
  static const std::unordered_set<std::string_view> words = {
      "a",         "about",    "above",   "after",     "again",      "against",    "all",     "am",     "an",
      "and",       "any",      "are",     "as",        "at",         "be",         "because", "been",   "before",
      "being",     "below",    "between", "both",      "but",        "by",         "can",     "could",  "d",
      "did",       "do",       "does",    "doing",     "don",        "down",       "during",  "each",   "few",
      "for",       "from",     "further", "had",       "has",        "have",       "having",  "he",     "her",
      "here",      "hers",     "herself", "him",       "himself",    "his",        "how",     "i",      "if",
      "in",        "into",     "is",      "it",        "its",        "itself",     "just",    "ll",     "m",
      "me",        "might",    "more",    "most",      "must",       "my",         "myself",  "no",     "nor",
      "not",       "now",      "o",       "of",        "off",        "on",         "once",    "only",   "or",
      "other",     "our",      "ours",    "ourselves", "out",        "over",       "own",     "re",     "s",
      "same",      "shall",    "she",     "should",    "so",         "some",       "such",    "t",      "than",
      "that",      "the",      "their",   "theirs",    "them",       "themselves", "then",    "there",  "these",
      "they",      "this",     "those",   "through",   "to",         "too",        "under",   "until",  "up",
      "us",        "ve",       "very",    "was",       "we",         "were",       "what",    "when",   "where",
      "which",     "while",    "who",     "whom",      "why",        "will",       "with",    "would",  "y",
      "you",       "your",     "yours",   "yourself",  "yourselves", "let",        "lets",    "please", "somewhere",
      "something", "anything", "someone", "anyone",    "everything", "also",       "yet",     "be",     "ll",
      "gonna",     "wanna",    "gotta",   "ok",        "okay",       "oh",         "hey",     "hi",     "bit",
      "lot",       "really",   "maybe",   "quite",     "rather",     "even",       "still",   "ever",   "never",
      "always",    "often",    "one",     "thing",     "things"};
  return words;
}

constexpr WordPos kAllPos[] = {WordPos::kNoun, WordPos::kVerb, WordPos::kAdj, WordPos::kAdv};

bool IsRelation(const std::string& symbol) {
  // wndb(5): + derivationally related form, #p part holonym, #m member
  // holonym, = attribute, & similar to, \ pertainym.
  return symbol == "+" || symbol == "#p" || symbol == "#m" || symbol == "=" || symbol == "&" || symbol == "\\";
}

// Per-thread buffers of LexicalEncoder::WalkConcepts.
struct WalkScratch {
  std::vector<float> ratio, sample, values;
  std::vector<uint32_t> nodes, select;
};

}  // namespace

std::string GlossDefinitions(const std::string& gloss) {
  std::string out;
  std::stringstream parts(gloss);
  std::string part;
  while (std::getline(parts, part, ';')) {
    const auto first = part.find_first_not_of(' ');
    if (first == std::string::npos || part[first] == '"') continue;
    out += part;
    out += ' ';
  }
  return out;
}

std::vector<std::string> Tokenize(const std::string& text) {
  std::vector<std::string> tokens;
  std::string current;
  for (const char raw : text) {
    const auto c = static_cast<unsigned char>(raw);
    if (std::isalpha(c)) {
      current += char(std::tolower(c));
    } else if (!current.empty()) {
      tokens.push_back(std::move(current));
      current.clear();
    }
  }
  if (!current.empty()) tokens.push_back(std::move(current));
  return tokens;
}

bool IsStopWord(std::string_view word) { return StopWords().count(word) > 0; }

void LexicalEncoderOptions::Check() const {
  Require(dimension >= 64 && dimension <= (1 << 20), "lexical encoder: dimension must be in [64, 2^20]");
  Require(hypernym_depth >= 0 && hypernym_depth <= 12, "lexical encoder: hypernym_depth must be in [0, 12]");
  Require(gloss_hypernym_depth >= 0 && gloss_hypernym_depth <= 12,
          "lexical encoder: gloss_hypernym_depth must be in [0, 12]");
  Require(hypernym_decay >= 0 && hypernym_decay <= 1, "lexical encoder: hypernym_decay must be in [0, 1]");
  Require(relation_weight >= 0 && gloss_weight >= 0 && mention_weight >= 0, "lexical encoder: weights must be >= 0");
  Require(mention_hypernym_depth >= 0 && mention_hypernym_depth <= 12,
          "lexical encoder: mention_hypernym_depth must be in [0, 12]");
  Require(sense_rank_decay > 0 && sense_rank_decay <= 1, "lexical encoder: sense_rank_decay must be in (0, 1]");
  Require(view_share_exponent > 0 && view_share_exponent <= 4,
          "lexical encoder: view_share_exponent must be in (0, 4]");
  Require(logit_scale > 0 && logit_scale <= 1000, "lexical encoder: logit_scale must be in (0, 1000]");
  Require(structural_weight >= 0 && structural_weight <= 1, "lexical encoder: structural_weight must be in [0, 1]");
  for (const auto& [name, value] :
       {std::pair{"representation", representation}, {"view_representation", view_representation}}) {
    Require(value == "pagerank" || value == "concepts",
            std::string("lexical encoder: ") + name + " must be 'pagerank' or 'concepts', not '" + value + "'");
  }
  Require(pagerank_top >= 1 && pagerank_top <= (1 << 22), "lexical encoder: pagerank_top must be in [1, 2^22]");
  graph.Check();
}

LexicalEncoder::LexicalEncoder(LexicalEncoderOptions options)
    : LexicalEncoder(WordNet::Open(options.wordnet_dir.empty() ? WordNet::DefaultDirectory() : options.wordnet_dir),
                     options) {}

LexicalEncoder::LexicalEncoder(std::shared_ptr<const WordNet> wordnet, LexicalEncoderOptions options)
    : wordnet_(std::move(wordnet)), options_(std::move(options)) {
  options_.Check();
  Require(wordnet_ != nullptr, "lexical encoder: no WordNet database");
}

std::string LexicalEncoder::Identity() const {
  // The options change the embeddings, so they are part of the identity.
  // Computed once: a server asks for it on every query.
  std::call_once(identity_once_, [this] {
    uint64_t h = wordnet_->ContentHash();
    const std::string options = Options().dump();
    for (const char c : options) h = (h ^ uint8_t(c)) * 0x100000001B3ull;
    std::ostringstream out;
    out << "lexical/wordnet-3.0/" << std::hex << h;
    identity_ = out.str();
  });
  return identity_;
}

nlohmann::json LexicalEncoder::Options() const {
  // Only what shapes the vectors: each representation's options are named
  // when a side (texts or views) uses it.
  nlohmann::json options = {{"dimension", options_.dimension},
                            {"representation", options_.representation},
                            {"view_representation", options_.view_representation},
                            {"sense_rank_decay", options_.sense_rank_decay},
                            {"frequency_weighting", options_.frequency_weighting},
                            {"view_share_exponent", options_.view_share_exponent},
                            {"logit_scale", options_.logit_scale}};
  // Named only when it changes the vectors, so the default identity stays that of earlier maps.
  if (options_.structural_weight != 1.0) {
    options["structural_weight"] = options_.structural_weight;
    options["structural_classes"] = options_.structural_classes;
  }
  const auto uses = [&](const char* representation) {
    return options_.representation == representation || options_.view_representation == representation;
  };
  if (uses("pagerank")) {
    options["pagerank_top"] = options_.pagerank_top;
    options["graph"] = {{"gloss_edge_weight", options_.graph.gloss_edge_weight},
                        {"gloss_senses", options_.graph.gloss_senses},
                        {"damping", options_.graph.damping},
                        {"iterations", options_.graph.iterations}};
  }
  if (uses("concepts")) {
    options.update(nlohmann::json{{"hypernym_depth", options_.hypernym_depth},
                                  {"hypernym_decay", options_.hypernym_decay},
                                  {"relation_weight", options_.relation_weight},
                                  {"gloss_weight", options_.gloss_weight},
                                  {"gloss_hypernym_depth", options_.gloss_hypernym_depth},
                                  {"specificity_weighting", options_.specificity_weighting},
                                  {"mention_weight", options_.mention_weight},
                                  {"mention_hypernym_depth", options_.mention_hypernym_depth}});
  }
  return options;
}

const WordNetGraph& LexicalEncoder::Graph() const {
  std::call_once(graph_once_, [this] {
    graph_ = WordNetGraph::Cached(*wordnet_, options_.graph, options_.graph_cache_dir);
    const std::vector<float>& global = graph_->GlobalPageRank();
    inverse_global_.resize(global.size());
    node_hash_.resize(global.size());
    for (size_t i = 0; i < global.size(); ++i) {
      inverse_global_[i] = global[i] > 0 ? 1.0f / global[i] : 0.0f;
      uint64_t state = graph_->SynsetOf(uint32_t(i)).Key();
      const uint64_t h = SplitMix64(state);
      node_hash_[i] = uint32_t(h % uint64_t(options_.dimension)) | (uint32_t(h >> 63) << 31);
    }
  });
  return *graph_;
}

std::shared_ptr<const std::vector<LexicalEncoder::LemmaTeleport>> LexicalEncoder::WordLemmas(
    const std::string& word) const {
  {
    std::lock_guard<std::mutex> lock(walk_mutex_);
    if (const auto it = word_lemmas_.find(word); it != word_lemmas_.end()) return it->second;
  }
  const WordNetGraph& graph = Graph();
  // Every lemma of the word weighs 1 / log2(2 + its SemCor tag count),
  // spread over its senses (all parts of speech) by rank, sense i getting
  // decay^(i - 1).
  std::vector<std::string> lemmas;
  for (const WordPos pos : kAllPos) {
    for (auto& form : wordnet_->BaseForms(word, pos)) {
      if (std::find(lemmas.begin(), lemmas.end(), form) == lemmas.end()) lemmas.push_back(std::move(form));
    }
  }
  auto out = std::make_shared<std::vector<LemmaTeleport>>();
  for (auto& lemma : lemmas) {
    LemmaTeleport entry;
    double total = 0, tags = 0;
    for (const WordPos pos : kAllPos) {
      for (const auto& sense : wordnet_->Senses(lemma, pos)) {
        tags += sense.tag_count;
        const int64_t node = graph.Node(sense.synset);
        if (node < 0) continue;
        const double prior = std::pow(options_.sense_rank_decay, double(sense.sense_number - 1));
        entry.senses.emplace_back(uint32_t(node), float(prior));
        total += prior;
      }
    }
    if (entry.senses.empty()) continue;
    for (auto& [node, prior] : entry.senses) prior = float(prior / total);
    // A frequent lemma ("need", "want", "go") says less than a rare one.
    entry.weight = options_.frequency_weighting ? 1.0 / std::log2(2.0 + tags) : 1.0;
    entry.lemma = std::move(lemma);
    out->push_back(std::move(entry));
  }
  std::lock_guard<std::mutex> lock(walk_mutex_);
  if (word_lemmas_.size() >= 100000) word_lemmas_.clear();  // a bound for endless streams of new words
  return word_lemmas_.emplace(word, std::move(out)).first->second;
}

std::vector<LexicalEncoder::LemmaTeleport> LexicalEncoder::TextLemmas(const std::string& text) const {
  // The lemmas of every content word; a lemma used twice counts twice.
  std::vector<LemmaTeleport> out;
  for (const auto& word : ContentWords(text)) {
    for (const LemmaTeleport& lemma : *WordLemmas(word)) {
      if (const auto seen = std::find_if(out.begin(), out.end(), [&](const auto& l) { return l.lemma == lemma.lemma; });
          seen != out.end()) {
        ++seen->uses;
      } else {
        out.push_back(lemma);
      }
    }
  }
  return out;
}

std::vector<std::shared_ptr<const std::vector<float>>> LexicalEncoder::LemmaWalks(
    const std::vector<LemmaTeleport>& lemmas) const {
  std::vector<std::shared_ptr<const std::vector<float>>> walks(lemmas.size());
  std::vector<size_t> missing;
  {
    std::lock_guard<std::mutex> lock(walk_mutex_);
    for (size_t i = 0; i < lemmas.size(); ++i) {
      const auto it = walk_of_.find(lemmas[i].lemma);
      if (it == walk_of_.end()) {
        missing.push_back(i);
        continue;
      }
      walk_lru_.splice(walk_lru_.begin(), walk_lru_, it->second);
      walks[i] = it->second->second;
    }
  }
  if (missing.empty()) return walks;
  // The new lemmas of a text in one pass (two threads may walk the same new
  // lemma at once; both get the same vector, one is kept).
  std::vector<std::vector<std::pair<uint32_t, float>>> teleports;
  for (const size_t i : missing) teleports.push_back(lemmas[i].senses);
  std::vector<std::vector<float>> ranks = Graph().PageRanks(teleports);
  for (auto& rank : ranks) ToRatio(rank);
  const size_t walk_bytes = Graph().NodeCount() * sizeof(float);
  const size_t budget = options_.walk_cache_mb << 20;
  std::lock_guard<std::mutex> lock(walk_mutex_);
  for (size_t m = 0; m < missing.size(); ++m) {
    const size_t i = missing[m];
    walks[i] = std::make_shared<const std::vector<float>>(std::move(ranks[m]));
    if (walk_of_.count(lemmas[i].lemma) > 0) continue;
    walk_lru_.emplace_front(lemmas[i].lemma, walks[i]);
    walk_of_[lemmas[i].lemma] = walk_lru_.begin();
  }
  while (!walk_lru_.empty() && walk_lru_.size() * walk_bytes > budget) {
    walk_of_.erase(walk_lru_.back().first);
    walk_lru_.pop_back();
  }
  return walks;
}

void LexicalEncoder::ToRatio(std::vector<float>& rank) const {
  const float* inverse = inverse_global_.data();  // set by Graph()
  for (size_t j = 0; j < rank.size(); ++j) rank[j] *= inverse[j];
}

void LexicalEncoder::TextWalkParts(const std::vector<LemmaTeleport>& lemmas,
                                   std::vector<std::shared_ptr<const std::vector<float>>>& parts,
                                   std::vector<float>& coefficients) const {
  double total = 0;
  for (const auto& lemma : lemmas) total += lemma.weight * lemma.uses;
  if (options_.walk_cache_mb == 0) {
    // One walk from the whole teleport distribution.
    std::vector<std::pair<uint32_t, float>> teleport;
    for (const auto& lemma : lemmas) {
      for (const auto& [node, prior] : lemma.senses) {
        teleport.emplace_back(node, float(lemma.weight * lemma.uses * prior));
      }
    }
    std::vector<float> rank = Graph().PageRank(teleport);
    ToRatio(rank);
    parts = {std::make_shared<const std::vector<float>>(std::move(rank))};
    coefficients = {1.0f};
    return;
  }
  // PageRank is linear in its teleport distribution:
  // PR(sum_l c_l t_l) = sum_l c_l PR(t_l), with c_l = w_l / sum w.
  parts = LemmaWalks(lemmas);
  coefficients.clear();
  for (const auto& lemma : lemmas) coefficients.push_back(float(lemma.weight * lemma.uses / total));
}

namespace {

// Sums the parts into scratch.ratio and gathers into scratch.nodes/values,
// in node order, at least the `top` nodes of largest sums (all nodes when
// fewer are positive); returns how many were gathered. Rather than ordering
// 118k values, a bound is guessed from a sample (16 blocks of 512 nodes
// spread over the graph, about twice as many candidates expected as are
// kept), and every node at or above it is gathered in the same pass as the
// sum (SumAndGather). The top ones are among those whenever at least `top`
// were gathered (the top's threshold is then at or above the bound);
// otherwise every positive node is gathered (rare: a sample far off the
// text's tail).
size_t GatherStrongest(std::span<const float* const> walks, std::span<const float> coefficients, size_t n, size_t top,
                       WalkScratch& scratch) {
  scratch.ratio.resize(n);
  scratch.nodes.resize(n + 8);
  scratch.values.resize(n + 8);
  float* q = scratch.ratio.data();
  const auto sum_and_gather = [&](size_t first, size_t count, float bound) {
    return SumAndGather(walks, coefficients, first, count, bound, q, scratch.nodes.data(), scratch.values.data(), 0);
  };
  constexpr size_t kSampleBlocks = 16, kSampleBlock = 512;
  const float smallest = std::numeric_limits<float>::min();  // normal: 0 and subnormal ratios are never kept
  float bound = smallest;
  if (n >= 4 * kSampleBlocks * kSampleBlock) {
    std::vector<float>& sample = scratch.sample;
    sample.clear();
    for (size_t k = 0; k < kSampleBlocks; ++k) {
      const size_t first = k * (n / kSampleBlocks);
      sum_and_gather(first, kSampleBlock, std::numeric_limits<float>::infinity());
      sample.insert(sample.end(), q + first, q + first + kSampleBlock);
    }
    const size_t rank = std::min(sample.size(), size_t(2.0 * double(top) / double(n) * double(sample.size())) + 17);
    bound = std::max(bound, KthLargestNonNegative(sample, rank, scratch.select));
  }
  const size_t gathered = sum_and_gather(0, n, bound);
  return gathered < top && bound > smallest ? sum_and_gather(0, n, smallest) : gathered;
}

}  // namespace

void LexicalEncoder::WalkConcepts(const std::string& text, std::vector<uint32_t>& kept_nodes,
                                  std::vector<float>& kept_weights) const {
  kept_nodes.clear();
  kept_weights.clear();
  const std::vector<LemmaTeleport> lemmas = TextLemmas(text);
  if (lemmas.empty()) return;
  // A concept counts by log(1 + PR / PR_global): how much more the walk from
  // the text visits it than a walk from anywhere, so that central concepts
  // ("entity", "act") say nothing. The strongest pagerank_top are kept
  // (ties: the lowest nodes). The buffers are kept per thread.
  std::vector<std::shared_ptr<const std::vector<float>>> parts;  // PR / PR_global, one per lemma (or the text)
  std::vector<float> coefficients;
  TextWalkParts(lemmas, parts, coefficients);
  std::vector<const float*> walks;
  for (const auto& part : parts) walks.push_back(part->data());
  thread_local WalkScratch scratch;
  const size_t gathered =
      GatherStrongest(walks, coefficients, Graph().NodeCount(), size_t(options_.pagerank_top), scratch);
  KeepLargest(std::span<const uint32_t>(scratch.nodes.data(), gathered),
              std::span<const float>(scratch.values.data(), gathered), size_t(options_.pagerank_top), kept_nodes,
              kept_weights, scratch.select);
  // log(1 + x), four at a time (Eigen's packet log1p), then unit L2 norm.
  Eigen::Map<Eigen::ArrayXf> lifted(kept_weights.data(), Eigen::Index(kept_weights.size()));
  lifted = lifted.log1p();
  const double norm = std::sqrt(lifted.cast<double>().square().sum());
  if (norm <= 0) {
    kept_nodes.clear();
    kept_weights.clear();
    return;
  }
  lifted = (lifted.cast<double>() / norm).cast<float>();
}

LexicalEncoder::ConceptMap LexicalEncoder::PageRankConcepts(const std::string& text) const {
  ConceptMap concepts;
  std::vector<uint32_t> nodes;
  std::vector<float> weights;
  WalkConcepts(text, nodes, weights);
  const WordNetGraph& graph = Graph();
  for (size_t k = 0; k < nodes.size(); ++k) concepts[graph.SynsetOf(nodes[k]).Key()] = weights[k];
  return concepts;
}

void LexicalEncoder::AddSynset(SynsetId id, double weight, int hypernym_depth, bool expand,
                               ConceptMap& concepts) const {
  if (weight <= 1e-6) return;
  const Synset synset = wordnet_->ReadSynset(id);
  // Specificity: a concept with many hyponyms ("room", "device") says less
  // than a leaf ("kitchen", "toilet"), like an inverse document frequency
  // taken from WordNet's own hierarchy.
  int hyponyms = 0;
  for (const auto& ptr : synset.pointers) hyponyms += (ptr.symbol == "~" || ptr.symbol == "~i") ? 1 : 0;
  const double specificity = options_.specificity_weighting ? 1.0 / (1.0 + std::log(1.0 + double(hyponyms))) : 1.0;
  concepts[id.Key()] += weight * specificity;
  if (hypernym_depth == 0 && !expand) return;
  int relations = 0;
  for (const auto& ptr : synset.pointers) relations += IsRelation(ptr.symbol) ? 1 : 0;
  for (const auto& ptr : synset.pointers) {
    if (hypernym_depth > 0 && (ptr.symbol == "@" || ptr.symbol == "@i")) {
      AddSynset(ptr.target, weight * options_.hypernym_decay, hypernym_depth - 1, false, concepts);
    } else if (expand && IsRelation(ptr.symbol)) {
      AddSynset(ptr.target, weight * options_.relation_weight / std::sqrt(double(relations)), 1, false, concepts);
    }
  }
  if (!expand || options_.gloss_weight <= 0) return;
  std::vector<std::string> words;
  for (auto& token : Tokenize(GlossDefinitions(synset.gloss))) {
    if (!IsStopWord(token)) words.push_back(std::move(token));
  }
  if (words.empty()) return;
  const double each = weight * options_.gloss_weight / std::sqrt(double(words.size()));
  // Definition words count as nouns and verbs only: the definitions' adverbs
  // and adjectives ("usually", "particular") are how WordNet phrases things,
  // not what the thing is.
  for (const auto& word : words) AddWord(word, each, options_.gloss_hypernym_depth, false, concepts, true);
}

bool LexicalEncoder::AddWord(const std::string& word, double weight, int hypernym_depth, bool expand,
                             ConceptMap& concepts, bool nouns_and_verbs_only) const {
  struct PosSenses {
    std::vector<WordSense> senses;
    double tag_total = 0;
  };
  std::vector<PosSenses> by_pos;
  double pos_total = 0;
  for (const WordPos pos : kAllPos) {
    if (nouns_and_verbs_only && pos != WordPos::kNoun && pos != WordPos::kVerb) continue;
    PosSenses entry;
    for (const auto& form : wordnet_->BaseForms(word, pos)) {
      for (const auto& sense : wordnet_->Senses(form, pos)) {
        entry.senses.push_back(sense);
        entry.tag_total += sense.tag_count;
      }
    }
    if (entry.senses.empty()) continue;
    pos_total += entry.tag_total + 1;
    by_pos.push_back(std::move(entry));
  }
  if (by_pos.empty()) return false;
  // Each part of speech by how often the word was tagged in it, each sense by
  // its own tag count and its rank (WordNet orders senses by frequency).
  for (const auto& entry : by_pos) {
    const double pos_weight = weight * (entry.tag_total + 1) / pos_total;
    std::vector<double> prior(entry.senses.size());
    double prior_total = 0;
    for (size_t i = 0; i < entry.senses.size(); ++i) {
      prior[i] = (entry.senses[i].tag_count + 1) *
                 std::pow(options_.sense_rank_decay, double(entry.senses[i].sense_number - 1));
      prior_total += prior[i];
    }
    for (size_t i = 0; i < entry.senses.size(); ++i) {
      AddSynset(entry.senses[i].synset, pos_weight * prior[i] / prior_total, hypernym_depth, expand, concepts);
    }
  }
  return true;
}

std::vector<std::string> LexicalEncoder::ContentWords(const std::string& text) const {
  const std::vector<std::string> tokens = Tokenize(text);
  const auto known = [&](const std::string& candidate) {
    for (const WordPos pos : kAllPos) {
      if (!wordnet_->BaseForms(candidate, pos).empty()) return true;
    }
    return false;
  };
  std::vector<std::string> words;
  size_t i = 0;
  while (i < tokens.size()) {
    if (IsStopWord(tokens[i])) {
      ++i;
      continue;
    }
    // Longest collocation first ("washing machine", "living room"); a
    // two-word compound may also be written as one ("door frame" -> "doorframe").
    bool matched = false;
    for (size_t len = std::min<size_t>(3, tokens.size() - i); len >= 2 && !matched; --len) {
      if (IsStopWord(tokens[i + len - 1])) continue;
      std::string joined = tokens[i];
      std::string glued = tokens[i];
      for (size_t k = 1; k < len; ++k) {
        joined += "_" + tokens[i + k];
        glued += tokens[i + k];
      }
      for (const std::string& candidate : {joined, glued}) {
        if ((len == 2 || candidate == joined) && known(candidate)) {
          words.push_back(candidate);
          i += len;
          matched = true;
          break;
        }
      }
    }
    if (!matched) words.push_back(tokens[i++]);
  }
  return words;
}

LexicalEncoder::ConceptMap LexicalEncoder::PhraseConcepts(const std::string& text,
                                                          const std::string& representation) const {
  if (representation == "pagerank") return PageRankConcepts(text);
  ConceptMap concepts;
  for (const auto& word : ContentWords(text)) {
    double weight = 1;
    if (options_.frequency_weighting) {
      double tags = 0;
      for (const WordPos pos : kAllPos) {
        for (const auto& form : wordnet_->BaseForms(word, pos)) {
          for (const auto& sense : wordnet_->Senses(form, pos)) tags += sense.tag_count;
        }
      }
      weight = 1.0 / std::log2(2.0 + tags);
    }
    AddWord(word, weight, options_.hypernym_depth, true, concepts);
    if (options_.mention_weight <= 0) continue;
    // What WordNet defines in terms of the word: the synsets whose gloss
    // uses it ("sleep" -> bed, "kitchen" -> stove). Split over their number,
    // so a word every other gloss uses ("food") spreads thin.
    std::vector<std::string> forms = wordnet_->BaseForms(word, WordPos::kNoun);
    for (auto& f : wordnet_->BaseForms(word, WordPos::kVerb)) {
      if (std::find(forms.begin(), forms.end(), f) == forms.end()) forms.push_back(std::move(f));
    }
    for (const auto& form : forms) {
      const auto& mentions = wordnet_->GlossMentions(form);
      if (mentions.empty()) continue;
      const double each = weight * options_.mention_weight / std::sqrt(double(mentions.size()) * double(forms.size()));
      for (const SynsetId& id : mentions) AddSynset(id, each, options_.mention_hypernym_depth, false, concepts);
    }
  }
  return concepts;
}

std::shared_ptr<const LexicalEncoder::SparseVector> LexicalEncoder::CachedPhrase(
    const std::string& text, const std::string& representation) const {
  // Walks are not kept per text: a new text of known lemmas costs a sum of
  // their kept walks (a fraction of a millisecond), and a server keeps its
  // own cache of whole embeddings. Class names and bags of concepts are.
  const bool keep = representation != "pagerank";
  const std::string key = representation.substr(0, 1) + ":" + text;
  if (keep) {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (const auto it = phrase_cache_.find(key); it != phrase_cache_.end()) return it->second;
  }
  std::shared_ptr<SparseVector> sparse;
  if (representation == "pagerank") {
    // A walk keeps thousands of concepts: hashed through a dense row.
    thread_local std::vector<uint32_t> nodes;
    thread_local std::vector<float> weights;
    WalkConcepts(text, nodes, weights);
    thread_local std::vector<float> dense;
    dense.assign(size_t(options_.dimension), 0.0f);
    for (size_t k = 0; k < nodes.size(); ++k) {
      const uint32_t h = node_hash_[nodes[k]];  // set with the graph, before any walk
      dense[h & 0x7FFFFFFFu] += (h >> 31) ? -weights[k] : weights[k];
    }
    sparse = std::make_shared<SparseVector>();
    sparse->reserve(size_t(std::count_if(dense.begin(), dense.end(), [](float v) { return v != 0; })));
    for (uint32_t i = 0; i < dense.size(); ++i) {
      if (dense[i] != 0) sparse->emplace_back(i, dense[i]);
    }
  } else {
    std::unordered_map<uint32_t, float> hashed;
    for (const auto& [key, weight] : PhraseConcepts(text, representation)) {
      uint64_t state = key;
      const uint64_t h = SplitMix64(state);
      const uint32_t index = uint32_t(h % uint64_t(options_.dimension));
      hashed[index] += (h >> 63) ? -float(weight) : float(weight);
    }
    sparse = std::make_shared<SparseVector>(hashed.begin(), hashed.end());
    std::sort(sparse->begin(), sparse->end());
  }
  if (!keep) return sparse;
  std::lock_guard<std::mutex> lock(cache_mutex_);
  // Bound memory for endless streams of new texts: at most 16M cached
  // entries (128 MB; a class name or a bag-of-concepts word holds ~100).
  if (phrase_cache_.size() > 200000 || cached_entries_ + sparse->size() > (size_t(1) << 24)) {
    phrase_cache_.clear();
    cached_entries_ = 0;
  }
  const auto [it, inserted] = phrase_cache_.emplace(key, std::move(sparse));
  if (inserted) cached_entries_ += it->second->size();
  return it->second;
}

void LexicalEncoder::Accumulate(const SparseVector& sparse, double weight, float* dense) const {
  for (const auto& [index, value] : sparse) dense[index] += float(weight) * value;
}

namespace {
void NormalizeRows(EmbeddingMatrix& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    const float norm = m.row(r).norm();
    if (norm > 0) m.row(r) /= norm;
  }
}
}  // namespace

EmbeddingMatrix LexicalEncoder::EncodeTexts(const std::vector<std::string>& texts) const {
  EmbeddingMatrix out = EmbeddingMatrix::Zero(Eigen::Index(texts.size()), options_.dimension);
  const bool whole_text = options_.representation == "pagerank";
  if (whole_text && !texts.empty()) Graph();  // build it once, not in every thread
  ParallelFor(texts.size(), texts.size() >= 8 ? DefaultThreadCount() : 1, [&](size_t i) {
    // One walk from all the words of a text: its words disambiguate each
    // other where their walks meet ("dryer" with "clothes").
    if (whole_text) {
      Accumulate(*CachedPhrase(texts[i], "pagerank"), 1.0, out.row(Eigen::Index(i)).data());
      return;
    }
    for (const auto& word : ContentWords(texts[i])) {
      Accumulate(*CachedPhrase(word, "concepts"), 1.0, out.row(Eigen::Index(i)).data());
    }
  });
  NormalizeRows(out);
  return out;
}

EmbeddingMatrix LexicalEncoder::EncodeViewTexts(const std::vector<std::string>& texts) const {
  EmbeddingMatrix out = EmbeddingMatrix::Zero(Eigen::Index(texts.size()), options_.dimension);
  if (options_.view_representation == "pagerank" && !texts.empty()) Graph();
  ParallelFor(texts.size(), texts.size() >= 8 ? DefaultThreadCount() : 1, [&](size_t i) {
    Accumulate(*CachedPhrase(texts[i], options_.view_representation), 1.0, out.row(Eigen::Index(i)).data());
  });
  NormalizeRows(out);
  return out;
}

bool LexicalEncoder::IsStructural(const std::string& class_name) const {
  if (options_.structural_weight == 1.0) return false;
  std::string lower = class_name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  for (const auto& s : options_.structural_classes) {
    if (lower == s) return true;
  }
  return false;
}

EmbeddingMatrix LexicalEncoder::EncodeViews(const std::vector<const View*>& views) const {
  EmbeddingMatrix out = EmbeddingMatrix::Zero(Eigen::Index(views.size()), options_.dimension);
  ParallelFor(views.size(), DefaultThreadCount(), [&](size_t i) {
    const View& view = *views[i];
    if (view.labels.empty() || view.class_names == nullptr) return;
    std::unordered_map<int32_t, size_t> pixels;
    size_t total = 0;
    for (const int32_t label : view.labels) {
      if (label < 0) continue;
      ++pixels[label];
      ++total;
    }
    if (total == 0) return;
    for (const auto& [label, count] : pixels) {
      const auto name = view.class_names->find(label);
      if (name == view.class_names->end()) continue;
      const double share = double(count) / double(total);
      const double weight = IsStructural(name->second) ? options_.structural_weight : 1.0;
      if (weight == 0) continue;
      Accumulate(*CachedPhrase(name->second, options_.view_representation),
                 weight * std::pow(share, options_.view_share_exponent), out.row(Eigen::Index(i)).data());
    }
  });
  NormalizeRows(out);
  return out;
}

std::vector<std::pair<std::string, double>> LexicalEncoder::NamedConcepts(
    const std::vector<std::pair<uint64_t, double>>& sorted, int count) const {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [key, weight] : sorted) {
    if (int(out.size()) >= count) break;
    const SynsetId id{WordPos(key >> 32), uint32_t(key & 0xFFFFFFFFu)};
    out.emplace_back(wordnet_->ReadSynset(id).words.front() + "." + WordPosChar(id.pos), weight);
  }
  return out;
}

std::vector<std::pair<std::string, double>> LexicalEncoder::TopConcepts(const std::string& text, int count) const {
  const ConceptMap concepts = PhraseConcepts(text, options_.representation);
  std::vector<std::pair<uint64_t, double>> sorted(concepts.begin(), concepts.end());
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  return NamedConcepts(sorted, count);
}

std::vector<std::pair<std::string, double>> LexicalEncoder::SharedConcepts(const std::string& a, const std::string& b,
                                                                           int count) const {
  const ConceptMap ca = PhraseConcepts(a, options_.representation),
                   cb = PhraseConcepts(b, options_.view_representation);
  std::vector<std::pair<uint64_t, double>> shared;
  for (const auto& [key, weight] : ca) {
    if (const auto it = cb.find(key); it != cb.end()) shared.emplace_back(key, weight * it->second);
  }
  std::sort(shared.begin(), shared.end(), [](const auto& x, const auto& y) {
    return x.second != y.second ? x.second > y.second : x.first < y.first;
  });
  return NamedConcepts(shared, count);
}

}  // namespace openplace
