#include "openplace/encode/wordnet_graph.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>

#include "openplace/encode/lexical_encoder.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/mapped_file.h"

namespace openplace {

void WordNetGraphOptions::Check() const {
  Require(gloss_edge_weight >= 0 && gloss_edge_weight <= 10, "WordNet graph: gloss_edge_weight must be in [0, 10]");
  Require(gloss_senses >= 1 && gloss_senses <= 100, "WordNet graph: gloss_senses must be in [1, 100]");
  Require(damping > 0 && damping < 1, "WordNet graph: damping must be in (0, 1)");
  Require(iterations >= 1 && iterations <= 1000, "WordNet graph: iterations must be in [1, 1000]");
}

WordNetGraph::WordNetGraph(const WordNet& wordnet, WordNetGraphOptions options) : options_(options) {
  options_.Check();
  synsets_ = wordnet.AllSynsets();
  node_of_.reserve(synsets_.size());
  for (uint32_t i = 0; i < synsets_.size(); ++i) node_of_.emplace(synsets_[i].Key(), i);

  struct Edge {
    uint32_t from, to;
    float weight;
  };
  std::vector<Edge> edges;
  edges.reserve(3'500'000);
  const auto link = [&](uint32_t a, uint32_t b, float weight) {
    edges.push_back({a, b, weight});
    edges.push_back({b, a, weight});
  };
  // Definition tokens repeat across glosses (~60k distinct): their senses are looked up once.
  std::unordered_map<std::string, std::vector<uint32_t>> token_senses;
  const auto senses_of = [&](const std::string& token) -> const std::vector<uint32_t>& {
    auto it = token_senses.find(token);
    if (it != token_senses.end()) return it->second;
    std::vector<uint32_t> nodes;
    for (const WordPos pos : {WordPos::kNoun, WordPos::kVerb}) {
      for (const auto& base : wordnet.BaseForms(token, pos)) {
        const auto senses = wordnet.Senses(base, pos);
        for (size_t k = 0; k < senses.size() && int(k) < options_.gloss_senses; ++k) {
          const int64_t node = Node(senses[k].synset);
          if (node >= 0) nodes.push_back(uint32_t(node));
        }
      }
    }
    return token_senses.emplace(token, std::move(nodes)).first->second;
  };
  std::vector<uint32_t> gloss_targets;
  for (uint32_t i = 0; i < synsets_.size(); ++i) {
    const Synset synset = wordnet.ReadSynset(synsets_[i]);
    for (const auto& ptr : synset.pointers) {
      const int64_t j = Node(ptr.target);
      if (j >= 0) link(i, uint32_t(j), 1.0f);
    }
    if (options_.gloss_edge_weight <= 0) continue;
    gloss_targets.clear();
    for (const auto& token : Tokenize(GlossDefinitions(synset.gloss))) {
      if (IsStopWord(token)) continue;
      for (const uint32_t j : senses_of(token)) gloss_targets.push_back(j);
    }
    std::sort(gloss_targets.begin(), gloss_targets.end());
    gloss_targets.erase(std::unique(gloss_targets.begin(), gloss_targets.end()), gloss_targets.end());
    for (const uint32_t j : gloss_targets) link(i, j, float(options_.gloss_edge_weight));
  }

  // Transition probabilities P_ij = w_ij / sum_k w_ik, stored by destination.
  const size_t n = synsets_.size();
  std::vector<double> out_weight(n, 0.0);
  for (const Edge& e : edges) out_weight[e.from] += e.weight;
  offsets_.assign(n + 1, 0);
  for (const Edge& e : edges) ++offsets_[e.to + 1];
  for (size_t j = 0; j < n; ++j) offsets_[j + 1] += offsets_[j];
  sources_.resize(edges.size());
  weights_.resize(edges.size());
  std::vector<uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (const Edge& e : edges) {
    const uint32_t slot = fill[e.to]++;
    sources_[slot] = e.from;
    weights_[slot] = float(e.weight / out_weight[e.from]);
  }
  global_ = Iterate(std::vector<float>(n, 1.0f / float(n)), options_.iterations + 5);
}

int64_t WordNetGraph::Node(SynsetId id) const {
  const auto it = node_of_.find(id.Key());
  return it == node_of_.end() ? -1 : int64_t(it->second);
}

std::vector<float> WordNetGraph::NormalizedTeleport(const std::vector<std::pair<uint32_t, float>>& teleport) const {
  std::vector<float> t(synsets_.size(), 0.0f);
  double total = 0;
  for (const auto& [node, weight] : teleport) {
    Require(node < synsets_.size(), "WordNet graph: teleport node out of range");
    Require(weight >= 0, "WordNet graph: teleport weights must be >= 0");
    t[node] += weight;
    total += weight;
  }
  if (total <= 0) return {};
  for (float& x : t) x = float(x / total);
  return t;
}

std::vector<float> WordNetGraph::PageRank(const std::vector<std::pair<uint32_t, float>>& teleport) const {
  const std::vector<float> t = NormalizedTeleport(teleport);
  if (t.empty()) return std::vector<float>(synsets_.size(), 0.0f);
  return Iterate(t, options_.iterations);
}

namespace {

// The walk for W interleaved vectors (node-major: v[j * W + b]). W is a
// compile-time constant so that the per-edge update of the W values
// vectorises; with a run-time width the loop over them did not, and eight
// vectors cost 4.7 single walks.
template <int W>
std::vector<float> IterateBlock(const std::vector<float>& teleport, const std::vector<uint32_t>& offsets,
                                const std::vector<uint32_t>& sources, const std::vector<float>& weights, float d,
                                int iterations) {
  const size_t n = offsets.size() - 1;
  std::vector<float> v = teleport, next(teleport.size());
  for (int it = 0; it < iterations; ++it) {
    for (size_t j = 0; j < n; ++j) {
      float sum[W] = {};
      for (uint32_t e = offsets[j]; e < offsets[j + 1]; ++e) {
        const float w = weights[e];
        const float* source = &v[size_t(sources[e]) * W];
        for (int b = 0; b < W; ++b) sum[b] += w * source[b];
      }
      for (int b = 0; b < W; ++b) next[j * W + size_t(b)] = (1 - d) * teleport[j * W + size_t(b)] + d * sum[b];
    }
    v.swap(next);
  }
  return v;
}

}  // namespace

std::vector<float> WordNetGraph::IterateInterleaved(const std::vector<float>& teleport, int width,
                                                    int iterations) const {
  const float d = float(options_.damping);
  switch (width) {
    case 1:
      return IterateBlock<1>(teleport, offsets_, sources_, weights_, d, iterations);
    case 2:
      return IterateBlock<2>(teleport, offsets_, sources_, weights_, d, iterations);
    case 4:
      return IterateBlock<4>(teleport, offsets_, sources_, weights_, d, iterations);
    case 8:
      return IterateBlock<8>(teleport, offsets_, sources_, weights_, d, iterations);
  }
  throw Error("WordNet graph: interleaved walks come 1, 2, 4 or 8 at a time");
}

std::vector<float> WordNetGraph::Iterate(const std::vector<float>& teleport, int iterations) const {
  return IterateInterleaved(teleport, 1, iterations);
}

std::vector<std::vector<float>> WordNetGraph::PageRanks(
    const std::vector<std::vector<std::pair<uint32_t, float>>>& teleports) const {
  const size_t n = synsets_.size();
  std::vector<std::vector<float>> ranks(teleports.size());
  constexpr size_t kMaxWidth = 8;
  for (size_t first = 0; first < teleports.size(); first += kMaxWidth) {
    const size_t count = std::min(kMaxWidth, teleports.size() - first);
    if (count == 1) {
      ranks[first] = PageRank(teleports[first]);
      continue;
    }
    // 2, 4 or 8 columns; a column without a teleport stays zero.
    const size_t width = count <= 2 ? 2 : count <= 4 ? 4 : 8;
    std::vector<float> interleaved(n * width, 0.0f);
    for (size_t b = 0; b < count; ++b) {
      const std::vector<float> t = NormalizedTeleport(teleports[first + b]);
      for (size_t j = 0; j < t.size(); ++j) interleaved[j * width + b] = t[j];
    }
    const std::vector<float> v = IterateInterleaved(interleaved, int(width), options_.iterations);
    for (size_t b = 0; b < count; ++b) {
      std::vector<float>& rank = ranks[first + b];
      rank.resize(n);
      for (size_t j = 0; j < n; ++j) rank[j] = v[j * width + b];
    }
  }
  return ranks;
}

namespace {

// Cache file: "OPWNGRF1", then uint64 node count n and edge count m, then
// n (pos, offset) uint32 pairs, n + 1 uint32 CSR offsets, m uint32 sources,
// m float weights, n float global PageRank values (native byte order: a
// cache is read only on the machine that wrote it).
constexpr char kMagic[8] = {'O', 'P', 'W', 'N', 'G', 'R', 'F', '1'};

template <typename T>
void Append(std::string& out, const std::vector<T>& values) {
  out.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

template <typename T>
bool Take(std::string_view& in, size_t count, std::vector<T>& values) {
  if (count > in.size() / sizeof(T)) return false;
  const T* first = reinterpret_cast<const T*>(in.data());  // mmap'd pages are page-aligned
  values.assign(first, first + count);
  in.remove_prefix(count * sizeof(T));
  return true;
}

}  // namespace

std::string WordNetGraph::CacheFileName(const WordNet& wordnet, const WordNetGraphOptions& options) {
  std::ostringstream key;
  key.precision(17);
  key << std::string(kMagic, 8) << ' ' << wordnet.ContentHash() << ' ' << options.gloss_edge_weight << ' '
      << options.gloss_senses << ' ' << options.damping << ' ' << options.iterations;
  uint64_t h = 0xCBF29CE484222325ull;
  for (const char c : key.str()) h = (h ^ uint8_t(c)) * 0x100000001B3ull;
  char name[64];
  std::snprintf(name, sizeof name, "wordnet-graph-%016llx.bin", static_cast<unsigned long long>(h));
  return name;
}

bool WordNetGraph::Save(const std::filesystem::path& path) const {
  try {
    std::string out(kMagic, 8);
    const uint64_t counts[2] = {synsets_.size(), sources_.size()};
    out.append(reinterpret_cast<const char*>(counts), sizeof counts);
    std::vector<uint32_t> ids;
    ids.reserve(2 * synsets_.size());
    for (const SynsetId& id : synsets_) {
      ids.push_back(uint32_t(id.pos));
      ids.push_back(id.offset);
    }
    Append(out, ids);
    Append(out, offsets_);
    Append(out, sources_);
    Append(out, weights_);
    Append(out, global_);
    std::filesystem::create_directories(path.parent_path());
    WriteFileAtomically(path, out);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::unique_ptr<WordNetGraph> WordNetGraph::Load(const std::filesystem::path& path,
                                                 const WordNetGraphOptions& options) {
  std::unique_ptr<MappedFile> file;
  try {
    if (!std::filesystem::is_regular_file(path)) return nullptr;
    file = std::make_unique<MappedFile>(path);
  } catch (const std::exception&) {
    return nullptr;
  }
  std::string_view in = file->view();
  if (in.size() < 24 || std::memcmp(in.data(), kMagic, 8) != 0) return nullptr;
  uint64_t counts[2];
  std::memcpy(counts, in.data() + 8, sizeof counts);
  in.remove_prefix(24);
  const uint64_t n = counts[0], m = counts[1];
  // The sizes must account for every byte before anything is allocated.
  if (n == 0 || n > (uint64_t(1) << 24) || m > (uint64_t(1) << 28) ||
      in.size() != (2 * n + (n + 1) + m) * 4 + m * 4 + n * 4) {
    return nullptr;
  }
  auto graph = std::unique_ptr<WordNetGraph>(new WordNetGraph());
  graph->options_ = options;
  std::vector<uint32_t> ids;
  if (!Take(in, 2 * n, ids) || !Take(in, n + 1, graph->offsets_) || !Take(in, m, graph->sources_) ||
      !Take(in, m, graph->weights_) || !Take(in, n, graph->global_)) {
    return nullptr;
  }
  // Consistent or ignored: a damaged cache must not send a walk out of bounds.
  if (graph->offsets_.front() != 0 || graph->offsets_.back() != m) return nullptr;
  for (size_t j = 0; j < n; ++j) {
    if (graph->offsets_[j] > graph->offsets_[j + 1]) return nullptr;
  }
  for (const uint32_t source : graph->sources_) {
    if (source >= n) return nullptr;
  }
  for (const float w : graph->weights_) {
    if (!(w >= 0 && w <= 1)) return nullptr;
  }
  graph->synsets_.resize(n);
  graph->node_of_.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (ids[2 * i] >= uint32_t(kWordPosCount)) return nullptr;
    graph->synsets_[i] = {WordPos(ids[2 * i]), ids[2 * i + 1]};
    graph->node_of_.emplace(graph->synsets_[i].Key(), uint32_t(i));
  }
  if (graph->node_of_.size() != n) return nullptr;
  return graph;
}

std::unique_ptr<const WordNetGraph> WordNetGraph::Cached(const WordNet& wordnet, const WordNetGraphOptions& options,
                                                         const std::filesystem::path& cache_dir) {
  options.Check();
  if (cache_dir.empty()) return std::make_unique<const WordNetGraph>(wordnet, options);
  const std::filesystem::path path = cache_dir / CacheFileName(wordnet, options);
  if (auto loaded = Load(path, options)) return loaded;
  auto built = std::make_unique<const WordNetGraph>(wordnet, options);
  built->Save(path);
  return built;
}

}  // namespace openplace
