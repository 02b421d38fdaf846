#include "openplace/encode/lexical_encoder.h"

#include <gtest/gtest.h>

#include "openplace/testing/wordnet.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "openplace/encode/encoder.h"
#include "openplace/encode/wordnet_graph.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {

// These tests read the installed WordNet 3.0 (Debian's wordnet-base, which
// `make deps` installs); without it they skip.
using testing_util::HaveWordNet;

const LexicalEncoder& Encoder() {
  static const LexicalEncoder encoder;
  return encoder;
}

// A view whose pixels show the given classes in the given proportions.
View LabelledView(const std::vector<std::pair<std::string, int>>& classes) {
  auto names = std::make_shared<std::map<int32_t, std::string>>();
  View view;
  view.rgb = Image8(10, 10, 3);
  int id = 0;
  for (const auto& [name, pixels] : classes) {
    (*names)[id] = name;
    for (int k = 0; k < pixels; ++k) view.labels.push_back(id);
    ++id;
  }
  view.labels.resize(100, -1);
  view.class_names = names;
  return view;
}

double Cosine(const EmbeddingMatrix& a, int i, const EmbeddingMatrix& b, int j) { return a.row(i).dot(b.row(j)); }

TEST(LexicalEncoder, FindsCollocationsAndDropsFunctionWords) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  EXPECT_EQ(Encoder().ContentWords("I'm in the living room"), std::vector<std::string>{"living_room"});
  EXPECT_EQ(Encoder().ContentWords("Where is the washing machine?"), std::vector<std::string>{"washing_machine"});
  EXPECT_EQ(Encoder().ContentWords("a door frame"), std::vector<std::string>{"doorframe"});
  EXPECT_EQ(Encoder().ContentWords("I need to use the toilet"), (std::vector<std::string>{"need", "use", "toilet"}));
  EXPECT_TRUE(Encoder().ContentWords("  ... ").empty());
}

// The text side of the default representation computed as written in
// docs/DETECTION.md, with none of the encoder's shortcuts: one walk from the
// whole teleport distribution, the ratio to the global walk, a full sort for
// the strongest concepts, log(1 + ratio), unit norm, signed feature hashing.
Eigen::VectorXf ReferenceWalkEmbedding(const std::string& text, const WordNet& wordnet, const WordNetGraph& graph,
                                       const LexicalEncoder& encoder, const LexicalEncoderOptions& options) {
  std::vector<std::pair<uint32_t, float>> teleport;
  for (const auto& word : encoder.ContentWords(text)) {
    std::vector<std::string> lemmas;
    for (const WordPos pos : {WordPos::kNoun, WordPos::kVerb, WordPos::kAdj, WordPos::kAdv}) {
      for (auto& form : wordnet.BaseForms(word, pos)) {
        if (std::find(lemmas.begin(), lemmas.end(), form) == lemmas.end()) lemmas.push_back(form);
      }
    }
    for (const auto& lemma : lemmas) {
      std::vector<std::pair<uint32_t, double>> senses;
      double total = 0, tags = 0;
      for (const WordPos pos : {WordPos::kNoun, WordPos::kVerb, WordPos::kAdj, WordPos::kAdv}) {
        for (const auto& sense : wordnet.Senses(lemma, pos)) {
          tags += sense.tag_count;
          const int64_t node = graph.Node(sense.synset);
          if (node < 0) continue;
          senses.emplace_back(uint32_t(node), std::pow(options.sense_rank_decay, sense.sense_number - 1));
          total += senses.back().second;
        }
      }
      const double weight = 1.0 / std::log2(2.0 + tags);
      for (const auto& [node, prior] : senses) teleport.emplace_back(node, float(weight * prior / total));
    }
  }
  Eigen::VectorXf out = Eigen::VectorXf::Zero(options.dimension);
  if (teleport.empty()) return out;
  const std::vector<float> rank = graph.PageRank(teleport);
  const std::vector<float>& global = graph.GlobalPageRank();
  std::vector<std::pair<double, uint32_t>> ratios;
  for (uint32_t i = 0; i < rank.size(); ++i) {
    if (rank[i] > 0 && global[i] > 0) ratios.emplace_back(double(rank[i]) / global[i], i);
  }
  std::sort(ratios.begin(), ratios.end(),
            [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  ratios.resize(std::min(ratios.size(), size_t(options.pagerank_top)));
  double norm = 0;
  for (const auto& [ratio, node] : ratios) norm += std::log1p(ratio) * std::log1p(ratio);
  for (const auto& [ratio, node] : ratios) {
    uint64_t state = graph.SynsetOf(node).Key();
    const uint64_t h = SplitMix64(state);
    const float value = float(std::log1p(ratio) / std::sqrt(norm));
    out[Eigen::Index(h % uint64_t(options.dimension))] += (h >> 63) ? -value : value;
  }
  out.normalize();
  return out;
}

TEST(LexicalEncoder, ATextsWalkIsTheSumOfItsLemmasWalksAndKeepsItsStrongestConcepts) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const auto wordnet = WordNet::Open(WordNet::DefaultDirectory());
  LexicalEncoderOptions cached;
  cached.graph_cache_dir = std::filesystem::path(::testing::TempDir()) / "openplace-walk-sum-test";
  LexicalEncoderOptions whole = cached;
  whole.walk_cache_mb = 0;  // one walk per text
  const LexicalEncoder by_lemmas(wordnet, cached), by_text(wordnet, whole);
  EXPECT_EQ(by_lemmas.Identity(), by_text.Identity());  // the cache does not change what the vectors are
  const auto graph = WordNetGraph::Cached(*wordnet, cached.graph, cached.graph_cache_dir);
  const std::vector<std::string> texts = {"I'm feeling hungry", "where can I wash my clothes",
                                          "a room, a room and a toilet",  // lemmas used twice count twice
                                          "the of and"};
  const EmbeddingMatrix a = by_lemmas.EncodeTexts(texts), b = by_text.EncodeTexts(texts);
  // Again, now from walks kept by the first texts: the same vectors.
  const EmbeddingMatrix again = by_lemmas.EncodeTexts({"hungry, I'm feeling", "my clothes: where can I wash them"});
  for (size_t t = 0; t < texts.size(); ++t) {
    SCOPED_TRACE(texts[t]);
    const Eigen::VectorXf reference = ReferenceWalkEmbedding(texts[t], *wordnet, *graph, by_lemmas, cached);
    if (reference.norm() == 0) {
      EXPECT_EQ(a.row(Eigen::Index(t)).norm(), 0);
      EXPECT_EQ(b.row(Eigen::Index(t)).norm(), 0);
      continue;
    }
    // Float sums in another order can swap a concept or two at the 8,000th
    // place (each about 1e-4 of the vector's weight): equal to 1e-6 in cosine.
    EXPECT_GT(a.row(Eigen::Index(t)).dot(reference), 1 - 1e-6);
    EXPECT_GT(b.row(Eigen::Index(t)).dot(reference), 1 - 1e-6);
    EXPECT_LT((a.row(Eigen::Index(t)).transpose() - reference).cwiseAbs().maxCoeff(), 1e-3);
  }
  EXPECT_LT((again.row(0) - a.row(0)).norm(), 1e-6);
  EXPECT_LT((again.row(1) - a.row(1)).norm(), 1e-6);
}

TEST(LexicalEncoder, EmbeddingsAreUnitLengthDeterministicAndBatchIndependent) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const std::vector<std::string> texts = {"I'm feeling hungry", "time to sleep", "the of and", "xyzzy plugh"};
  const EmbeddingMatrix batch = Encoder().EncodeTexts(texts);
  ASSERT_EQ(batch.rows(), 4);
  ASSERT_EQ(batch.cols(), Encoder().Dimension());
  EXPECT_NEAR(batch.row(0).norm(), 1, 1e-5);
  EXPECT_NEAR(batch.row(1).norm(), 1, 1e-5);
  EXPECT_EQ(batch.row(2).norm(), 0);  // nothing WordNet knows: a zero vector, not noise
  EXPECT_EQ(batch.row(3).norm(), 0);
  const EmbeddingMatrix single = Encoder().EncodeTexts({texts[1]});
  EXPECT_LT((single.row(0) - batch.row(1)).norm(), 1e-6);
  // A fresh encoder gives the same vector (no state leaks into embeddings).
  const LexicalEncoder other;
  EXPECT_LT((other.EncodeTexts({texts[0]}).row(0) - batch.row(0)).norm(), 1e-6);
  EXPECT_EQ(other.Identity(), Encoder().Identity());
}

TEST(LexicalEncoder, IdentityNamesTheDataAndTheOptions) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  EXPECT_EQ(Encoder().Identity().rfind("lexical/wordnet-3.0/", 0), 0u);
  LexicalEncoderOptions options;
  options.graph.damping = 0.8;
  EXPECT_NE(LexicalEncoder(options).Identity(), Encoder().Identity());
  // The views' bag of concepts has its own options...
  options = {};
  options.gloss_weight = 0.25;
  EXPECT_NE(LexicalEncoder(options).Identity(), Encoder().Identity());
  // ... which leave walks alone: with views as walks too they are not named.
  options.view_representation = "pagerank";
  const std::string walks = LexicalEncoder(options).Identity();
  options.gloss_weight = 0.5;
  EXPECT_EQ(LexicalEncoder(options).Identity(), walks);
  options.representation = "concepts";
  EXPECT_NE(LexicalEncoder(options).Identity(), walks);
  options.representation = "bag";
  EXPECT_THROW(LexicalEncoder{options}, Error);
  options = {};
  options.dimension = 10;
  EXPECT_THROW(LexicalEncoder{options}, Error);
}

TEST(LexicalEncoder, InstructionsMeetTheObjectsTheyNeed) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  // Views of three rooms: the same walls and floor, different furniture.
  const View bath = LabelledView({{"wall", 40}, {"floor", 20}, {"toilet", 15}, {"washbasin", 10}, {"bathtub", 15}});
  const View bed = LabelledView({{"wall", 40}, {"floor", 20}, {"bed", 25}, {"nightstand", 5}, {"wardrobe", 10}});
  const View kitchen =
      LabelledView({{"wall", 40}, {"floor", 20}, {"stove", 10}, {"refrigerator", 15}, {"sink", 5}, {"counter", 10}});
  const EmbeddingMatrix views = Encoder().EncodeViews({&bath, &bed, &kitchen});
  const EmbeddingMatrix texts =
      Encoder().EncodeTexts({"I need to use the toilet", "time to sleep", "I want to cook dinner"});
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(views.row(i).norm(), 1, 1e-5);
  // Each instruction is closest to its room, with the structure shared.
  for (int t = 0; t < 3; ++t) {
    for (int r = 0; r < 3; ++r) {
      if (r != t) {
        EXPECT_GT(Cosine(texts, t, views, t), Cosine(texts, t, views, r)) << "text " << t << " room " << r;
      }
    }
  }
  // The shared concepts explain the match.
  bool food = false;
  for (const auto& [name, weight] : Encoder().SharedConcepts("I want to cook dinner", "stove", 10)) {
    food = food || name.rfind("cook", 0) == 0 || name.rfind("food", 0) == 0;
  }
  EXPECT_TRUE(food);
}

TEST(LexicalEncoder, InstructionsReachTheirRoomTypeThroughTheWordNetWalk) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  // The type names alone, no calibration: the walk from "cook dinner" meets
  // the one from "kitchen" (a room equipped for preparing meals) more than
  // any other room's; likewise for sleeping, washing clothes and the toilet.
  const std::vector<std::string> types = {"kitchen", "bathroom",    "bedroom",     "corridor",    "closet",
                                          "office",  "living room", "dining room", "laundry room"};
  const std::vector<std::pair<std::string, int>> asks = {{"I want to cook dinner", 0},
                                                         {"I need to use the toilet", 1},
                                                         {"time to sleep", 2},
                                                         {"I need to wash my clothes", 8}};
  const EmbeddingMatrix names = Encoder().EncodeTexts(types);
  for (const auto& [ask, want] : asks) {
    const EmbeddingMatrix text = Encoder().EncodeTexts({ask});
    EXPECT_NEAR(text.row(0).norm(), 1, 1e-5);
    for (int t = 0; t < int(types.size()); ++t) {
      if (t != want) {
        EXPECT_GT(Cosine(text, 0, names, want), Cosine(text, 0, names, t)) << ask << " vs " << types[t];
      }
    }
  }
  // The one-hop "concepts" representation stays available and differs.
  LexicalEncoderOptions options;
  options.representation = "concepts";
  const LexicalEncoder concepts(options);
  const EmbeddingMatrix a = concepts.EncodeTexts({"time to sleep"}), b = Encoder().EncodeTexts({"time to sleep"});
  EXPECT_NEAR(a.row(0).norm(), 1, 1e-5);
  EXPECT_LT(a.row(0).dot(b.row(0)), 0.99);
}

TEST(LexicalEncoder, TheBuildingsOwnSurfacesCountLessThanWhatARoomHolds) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  LexicalEncoderOptions plain;
  plain.structural_weight = 1;
  LexicalEncoderOptions none;
  none.structural_weight = 0;
  const LexicalEncoder full(plain), without(none);
  const LexicalEncoder& shipped = Encoder();
  EXPECT_DOUBLE_EQ(LexicalEncoderOptions{}.structural_weight, 0.3);
  const View bedroom = LabelledView({{"Wall", 50}, {"floor", 20}, {"ceiling", 10}, {"bed", 20}});
  const View bed = LabelledView({{"bed", 100}});
  const View bare = LabelledView({{"wall", 70}, {"floor", 30}});
  const auto cosine = [](const LexicalEncoder& e, const View& a, const View& b) {
    const EmbeddingMatrix m = e.EncodeViews({&a, &b});
    return double(m.row(0).dot(m.row(1)));
  };
  // The bed weighs more against the walls, floor and ceiling (any case) at 0.3 than at 1; at 0 it is all there is.
  EXPECT_GT(cosine(shipped, bedroom, bed), cosine(full, bedroom, bed) + 0.05);
  EXPECT_NEAR(cosine(without, bedroom, bed), 1.0, 1e-5);
  // A view of surfaces alone points the same way at any weight above 0 (rows are unit length).
  const EmbeddingMatrix a = shipped.EncodeViews({&bare}), b = full.EncodeViews({&bare});
  EXPECT_NEAR(a.row(0).dot(b.row(0)), 1.0, 1e-5);
  EXPECT_EQ(without.EncodeViews({&bare}).row(0).squaredNorm(), 0.0f);
  // The weight is part of the identity only when it changes the vectors.
  EXPECT_NE(full.Identity(), shipped.Identity());
  EXPECT_FALSE(full.Options().contains("structural_weight"));
  EXPECT_EQ(shipped.Options().at("structural_weight"), 0.3);
}

TEST(LexicalEncoder, AViewWithoutLabelsIsAZeroVector) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  View unlabelled;
  unlabelled.rgb = Image8(4, 4, 3);
  View background = LabelledView({});
  const EmbeddingMatrix v = Encoder().EncodeViews({&unlabelled, &background});
  EXPECT_EQ(v.row(0).norm(), 0);
  EXPECT_EQ(v.row(1).norm(), 0);
}

TEST(EncoderFactory, BuildsByNameAndRejectsUnknownNames) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  EXPECT_EQ(MakeEncoder({"lexical", {}, {}})->Name(), "lexical");
  try {
    MakeEncoder({"telepathy", {}, {}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lexical"), std::string::npos);  // lists the known ones
  }
  EXPECT_THROW(MakeEncoder({"lexical", {}, "/nonexistent/wordnet"}), FileError);
}

}  // namespace
}  // namespace openplace
