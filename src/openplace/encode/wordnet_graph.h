#pragma once
// WordNet as one graph for random walks: every synset is a node; every
// pointer of wndb(5) (hypernym, hyponym, meronym, derivation, similar-to, ...)
// links its two synsets both ways, and every synset is linked to the first
// senses of the nouns and verbs its definition uses ("kitchen: a room
// equipped for preparing meals" -> meal, prepare). A personalized PageRank
// from the senses of a text's words then says how related every concept of
// WordNet is to that text: the word-relatedness method of Agirre & Soroa
// (EACL 2009, "Personalizing PageRank for word sense disambiguation"), which
// reaches "I'm feeling hungry" -> food -> meal -> kitchen where one-hop
// expansions do not.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

#include "openplace/encode/wordnet.h"

namespace openplace {

struct WordNetGraphOptions {
  double gloss_edge_weight =
      0.3;                // weight of a definition-word edge against 1 for a pointer (0.1 and 1 measured worse)
  int gloss_senses = 2;   // senses of each definition word linked, most frequent first
  double damping = 0.85;  // probability of following an edge rather than jumping back to the text
  int iterations = 25;    // power iterations (the change per iteration is below 1e-3 by then)
  void Check() const;
};

class WordNetGraph {
 public:
  // Reads every synset once (about 1.5 s for WordNet 3.0 with its global
  // PageRank: 118k nodes, 3.1M directed edges).
  WordNetGraph(const WordNet& wordnet, WordNetGraphOptions options = {});

  // The graph of `wordnet` with `options`, read from `cache_dir` when a
  // cache file made from the same database and options is there (about
  // 30 MB, read in ~20 ms), else built and written there (temporary name,
  // then rename) for the next process. An empty `cache_dir`, or one that
  // cannot be read or written, only costs the build; a cache file that is
  // truncated or inconsistent is ignored and replaced.
  static std::unique_ptr<const WordNetGraph> Cached(const WordNet& wordnet, const WordNetGraphOptions& options,
                                                    const std::filesystem::path& cache_dir);
  // The cache file's name for this database and these options.
  static std::string CacheFileName(const WordNet& wordnet, const WordNetGraphOptions& options);

  size_t NodeCount() const { return synsets_.size(); }
  size_t EdgeCount() const { return sources_.size(); }
  // The node of a synset, or -1 when the database has no such synset.
  int64_t Node(SynsetId id) const;
  SynsetId SynsetOf(uint32_t node) const { return synsets_[node]; }

  // Personalized PageRank with the given teleport distribution (node,
  // weight; normalised here): v = (1 - d) t + d P^T v, iterated from v = t.
  // Returns one value per node, summing to at most 1 (mass that reaches a
  // node without edges is dropped, as in the plain power method).
  std::vector<float> PageRank(const std::vector<std::pair<uint32_t, float>>& teleport) const;
  // PageRank of several teleport distributions in one pass over the edges:
  // the same values as PageRank for each (to float rounding). The walk reads
  // one source value per edge at a random place, so carrying up to eight
  // vectors side by side costs little more than one.
  std::vector<std::vector<float>> PageRanks(
      const std::vector<std::vector<std::pair<uint32_t, float>>>& teleports) const;
  // PageRank with a uniform teleport: how central each concept is on its own,
  // the reference a personalized vector is divided by.
  const std::vector<float>& GlobalPageRank() const { return global_; }

 private:
  WordNetGraph() = default;
  // Returns false (and leaves the file alone) on any write error.
  bool Save(const std::filesystem::path& path) const;
  // nullptr when the file is missing, of another version, or inconsistent.
  static std::unique_ptr<WordNetGraph> Load(const std::filesystem::path& path, const WordNetGraphOptions& options);
  std::vector<float> Iterate(const std::vector<float>& teleport, int iterations) const;
  // Iterate for 1, 2, 4 or 8 interleaved vectors (node-major: teleport[j * width + b]).
  std::vector<float> IterateInterleaved(const std::vector<float>& teleport, int width, int iterations) const;
  std::vector<float> NormalizedTeleport(const std::vector<std::pair<uint32_t, float>>& teleport) const;

  WordNetGraphOptions options_;
  std::vector<SynsetId> synsets_;
  std::unordered_map<uint64_t, uint32_t> node_of_;
  // In-edges by destination (CSR): edges [offsets_[j], offsets_[j+1]) end at
  // node j, each from sources_[e] with transition probability weights_[e].
  std::vector<uint32_t> offsets_;
  std::vector<uint32_t> sources_;
  std::vector<float> weights_;
  std::vector<float> global_;
};

}  // namespace openplace
