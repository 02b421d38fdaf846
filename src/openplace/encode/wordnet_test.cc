#include "openplace/encode/wordnet.h"

#include <Eigen/Dense>

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "openplace/encode/wordnet_graph.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

// A tiny database in WordNet's own file format. Synset offsets are byte
// offsets, so the data files are assembled line by line and each pointer is
// patched with its target's offset.
struct TinySynset {
  std::string key, pos, lex, words, gloss;
  std::vector<std::pair<std::string, std::string>> pointers;  // symbol, target key
};

fs::path WriteTinyWordNet(const fs::path& dir) {
  const std::vector<TinySynset> synsets = {
      {"room", "n", "06", "room 0", "an area within a building enclosed by walls", {}},
      {"kitchen", "n", "06", "kitchen 0", "a room equipped for preparing meals", {{"@", "room"}}},
      {"stove",
       "n",
       "06",
       "stove 0 kitchen_stove 0",
       "a kitchen appliance used for cooking food; \"he lit the stove\"",
       {}},
      {"mouse", "n", "05", "mouse 0", "a small rodent", {}},
      {"eat", "v", "34", "eat 0", "take in solid food", {}},
      {"cook", "v", "36", "cook 0", "prepare a hot meal", {{"+", "stove"}}},
  };
  const std::string header = "  1 This software and database is being provided to you, the LICENSEE, by\n";
  std::map<std::string, uint32_t> offset;
  std::map<std::string, std::string> data_text = {{"n", header}, {"v", header}};
  // Two passes: offsets are stable because every pointer field has a fixed width (8 digits).
  for (int pass = 0; pass < 2; ++pass) {
    data_text = {{"n", header}, {"v", header}};
    for (const auto& s : synsets) {
      std::string& text = data_text[s.pos];
      offset[s.key] = uint32_t(text.size());
      char buf[16];
      std::snprintf(buf, sizeof buf, "%08u", offset[s.key]);
      const int words = s.words.find("kitchen_stove") != std::string::npos ? 2 : 1;
      std::string line =
          std::string(buf) + " " + s.lex + " " + s.pos + " 0" + std::to_string(words) + " " + s.words + " ";
      std::snprintf(buf, sizeof buf, "%03zu", s.pointers.size());
      line += buf;
      for (const auto& [symbol, target] : s.pointers) {
        std::string tpos;
        for (const auto& t : synsets)
          if (t.key == target) tpos = t.pos;
        std::snprintf(buf, sizeof buf, "%08u", offset.count(target) ? offset[target] : 0u);
        line += " " + symbol + " " + buf + " " + tpos + " 0000";
      }
      if (s.pos == "v") line += " 01 + 02 00";
      line += " | " + s.gloss + "  \n";
      text += line;
    }
  }
  fs::create_directories(dir);
  testing_util::WriteBytes(dir / "data.noun", data_text["n"]);
  testing_util::WriteBytes(dir / "data.verb", data_text["v"]);
  testing_util::WriteBytes(dir / "data.adj", header);
  testing_util::WriteBytes(dir / "data.adv", header);
  const auto off = [&](const std::string& k) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%08u", offset[k]);
    return std::string(buf);
  };
  testing_util::WriteBytes(dir / "index.noun", header + "kitchen n 1 1 @ 1 1 " + off("kitchen") + "  \n" +
                                                   "kitchen_stove n 1 0 1 0 " + off("stove") + "  \n" +
                                                   "mouse n 1 0 1 0 " + off("mouse") + "  \n" + "room n 1 0 1 1 " +
                                                   off("room") + "  \n" + "stove n 1 0 1 1 " + off("stove") + "  \n");
  testing_util::WriteBytes(
      dir / "index.verb", header + "cook v 1 1 + 1 1 " + off("cook") + "  \n" + "eat v 1 0 1 1 " + off("eat") + "  \n");
  testing_util::WriteBytes(dir / "index.adj", header + "tiny a 1 0 1 0 00000000  \n");
  testing_util::WriteBytes(dir / "index.adv", header + "fast r 1 0 1 0 00000000  \n");
  testing_util::WriteBytes(dir / "noun.exc", "mice mouse\n");
  testing_util::WriteBytes(dir / "verb.exc", "ate eat\n");
  testing_util::WriteBytes(dir / "cntlist.rev", "kitchen%1:06:00:: 1 12\nstove%1:06:00:: 1 3\n");
  return dir;
}

TEST(WordNet, ReadsSensesSynsetsAndPointersOfTheFileFormat) {
  const auto wn = WordNet::Open(WriteTinyWordNet(testing_util::ScratchDir() / "wn"));
  EXPECT_EQ(wn->LemmaCount(), 9u);
  const auto senses = wn->Senses("kitchen", WordPos::kNoun);
  ASSERT_EQ(senses.size(), 1u);
  EXPECT_EQ(senses[0].tag_count, 12);
  EXPECT_EQ(senses[0].sense_number, 1);
  const Synset kitchen = wn->ReadSynset(senses[0].synset);
  EXPECT_EQ(kitchen.words, std::vector<std::string>{"kitchen"});
  EXPECT_EQ(kitchen.gloss, "a room equipped for preparing meals");
  ASSERT_EQ(kitchen.pointers.size(), 1u);
  EXPECT_EQ(kitchen.pointers[0].symbol, "@");
  EXPECT_EQ(wn->ReadSynset(kitchen.pointers[0].target).words.front(), "room");
  // A verb synset with frames after its pointers still parses.
  const Synset cook = wn->ReadSynset(wn->Senses("cook", WordPos::kVerb)[0].synset);
  ASSERT_EQ(cook.pointers.size(), 1u);
  EXPECT_EQ(cook.pointers[0].target.pos, WordPos::kNoun);
  EXPECT_EQ(wn->ReadSynset(cook.pointers[0].target).words, (std::vector<std::string>{"stove", "kitchen_stove"}));
  EXPECT_TRUE(wn->Senses("kitchen", WordPos::kVerb).empty());
  EXPECT_TRUE(wn->Senses("spaceship", WordPos::kNoun).empty());
}

TEST(WordNet, MorphologyUsesExceptionsThenTheWordThenTheRules) {
  const auto wn = WordNet::Open(WriteTinyWordNet(testing_util::ScratchDir() / "wn"));
  EXPECT_EQ(wn->BaseForms("mice", WordPos::kNoun), std::vector<std::string>{"mouse"});
  EXPECT_EQ(wn->BaseForms("ate", WordPos::kVerb), std::vector<std::string>{"eat"});
  EXPECT_EQ(wn->BaseForms("kitchens", WordPos::kNoun), std::vector<std::string>{"kitchen"});
  EXPECT_EQ(wn->BaseForms("cooking", WordPos::kVerb), std::vector<std::string>{"cook"});
  EXPECT_EQ(wn->BaseForms("cooked", WordPos::kVerb), std::vector<std::string>{"cook"});
  EXPECT_EQ(wn->BaseForms("stove", WordPos::kNoun), std::vector<std::string>{"stove"});
  EXPECT_TRUE(wn->BaseForms("stoves", WordPos::kVerb).empty());
}

TEST(WordNet, GlossMentionsReadDefinitionsBackwards) {
  const auto wn = WordNet::Open(WriteTinyWordNet(testing_util::ScratchDir() / "wn"));
  // "kitchen" is used by the stove's definition (the quoted example does not count).
  const auto& kitchen = wn->GlossMentions("kitchen");
  ASSERT_EQ(kitchen.size(), 1u);
  EXPECT_EQ(wn->ReadSynset(kitchen[0]).words.front(), "stove");
  // "cooking" in the stove's gloss is the verb "cook"; "food" is no lemma here.
  EXPECT_EQ(wn->GlossMentions("cook").size(), 1u);
  EXPECT_TRUE(wn->GlossMentions("food").empty());
  EXPECT_TRUE(wn->GlossMentions("lit").empty());  // from the example only
}

TEST(WordNetGraph, PageRankIsTheFixedPointOfTheWalkOverPointersAndDefinitions) {
  const auto wn = WordNet::Open(WriteTinyWordNet(testing_util::ScratchDir() / "wn"));
  WordNetGraphOptions options;
  options.iterations = 300;  // converged far below the tolerance (0.85^300)
  const WordNetGraph graph(*wn, options);
  // Nodes in file order: room, kitchen, stove, mouse (nouns), eat, cook (verbs).
  ASSERT_EQ(graph.NodeCount(), 6u);
  const auto node = [&](const char* lemma, WordPos pos) { return graph.Node(wn->Senses(lemma, pos)[0].synset); };
  const int64_t room = node("room", WordPos::kNoun), kitchen = node("kitchen", WordPos::kNoun),
                stove = node("stove", WordPos::kNoun), mouse = node("mouse", WordPos::kNoun),
                cook = node("cook", WordPos::kVerb), eat = node("eat", WordPos::kVerb);
  EXPECT_EQ(room, 0);
  EXPECT_EQ(cook, 5);
  // The links, by hand: pointers kitchen @ room and cook + stove (weight 1
  // each way); definitions "a room equipped ..." (kitchen - room), "a kitchen
  // appliance used for cooking food" (stove - kitchen, stove - cook), 0.3.
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(6, 6);
  const auto link = [&](int64_t a, int64_t b, double weight) {
    w(a, b) += weight;
    w(b, a) += weight;
  };
  link(kitchen, room, 1.0);
  link(cook, stove, 1.0);
  link(kitchen, room, 0.3);
  link(stove, kitchen, 0.3);
  link(stove, cook, 0.3);
  EXPECT_EQ(graph.EdgeCount(), 10u);
  // Reference: v = (1 - d) (I - d P^T)^-1 t, P the row-normalised weights
  // (mouse and eat have no links: their rows stay zero, their mass is lost).
  Eigen::MatrixXd p = w;
  for (int i = 0; i < 6; ++i) {
    if (p.row(i).sum() > 0) p.row(i) /= p.row(i).sum();
  }
  const double d = options.damping;
  Eigen::VectorXd t = Eigen::VectorXd::Zero(6);
  t(kitchen) = 0.75;
  t(mouse) = 0.25;
  const Eigen::VectorXd expected =
      (1 - d) * (Eigen::MatrixXd::Identity(6, 6) - d * p.transpose()).partialPivLu().solve(t);
  // Unnormalised teleport weights are normalised.
  const std::vector<float> v = graph.PageRank({{uint32_t(kitchen), 3.0f}, {uint32_t(mouse), 1.0f}});
  ASSERT_EQ(v.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(v[i], expected(i), 1e-6) << "node " << i;
  EXPECT_GT(v[stove], v[cook]);  // one step from the kitchen against two
  EXPECT_EQ(v[eat], 0.0f);       // unreachable
  // The global PageRank is the same walk from a uniform teleport.
  const Eigen::VectorXd global =
      (1 - d) *
      (Eigen::MatrixXd::Identity(6, 6) - d * p.transpose()).partialPivLu().solve(Eigen::VectorXd::Constant(6, 1.0 / 6));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(graph.GlobalPageRank()[i], global(i), 1e-6);
  EXPECT_EQ(graph.PageRank({}), std::vector<float>(6, 0.0f));
  EXPECT_THROW(graph.PageRank({{6u, 1.0f}}), Error);
  // Without definition edges only the pointers are left.
  options.gloss_edge_weight = 0;
  EXPECT_EQ(WordNetGraph(*wn, options).EdgeCount(), 4u);
  options.damping = 1;
  EXPECT_THROW(WordNetGraph(*wn, options), Error);
}

TEST(WordNetGraph, WalksInOnePassEqualSingleWalksForAnyNumberOfTeleports) {
  const auto wn = WordNet::Open(WriteTinyWordNet(testing_util::ScratchDir() / "wn"));
  const WordNetGraph graph(*wn, WordNetGraphOptions{});
  // 1, 2, 3 (padded to 4), 8 and 11 (8 + 3) teleports, one of them empty.
  std::vector<std::vector<std::pair<uint32_t, float>>> teleports;
  for (uint32_t i = 0; i < 11; ++i) teleports.push_back({{i % 6, 1.0f}, {(i * 5 + 1) % 6, 0.5f + float(i)}});
  teleports[6].clear();
  for (const size_t count : {size_t(1), size_t(2), size_t(3), size_t(8), size_t(11)}) {
    const std::vector<std::vector<std::pair<uint32_t, float>>> some(teleports.begin(),
                                                                    teleports.begin() + ptrdiff_t(count));
    const auto ranks = graph.PageRanks(some);
    ASSERT_EQ(ranks.size(), count);
    for (size_t k = 0; k < count; ++k) {
      const std::vector<float> single = graph.PageRank(some[k]);
      ASSERT_EQ(ranks[k].size(), single.size());
      for (size_t j = 0; j < single.size(); ++j) EXPECT_NEAR(ranks[k][j], single[j], 1e-7) << count << " " << k;
    }
  }
  EXPECT_TRUE(graph.PageRanks({}).empty());
}

TEST(WordNetGraph, ACacheFileGivesTheSameWalkAndABadOneIsReplaced) {
  const auto wn = WordNet::Open(WriteTinyWordNet(testing_util::ScratchDir() / "wn"));
  const fs::path cache = testing_util::ScratchDir() / "cache";
  const WordNetGraphOptions options;
  const fs::path file = cache / WordNetGraph::CacheFileName(*wn, options);
  const auto built = WordNetGraph::Cached(*wn, options, cache);
  ASSERT_TRUE(fs::exists(file));
  const auto loaded = WordNetGraph::Cached(*wn, options, cache);
  EXPECT_EQ(loaded->NodeCount(), built->NodeCount());
  EXPECT_EQ(loaded->EdgeCount(), built->EdgeCount());
  EXPECT_EQ(loaded->GlobalPageRank(), built->GlobalPageRank());
  const std::vector<std::pair<uint32_t, float>> teleport = {{1u, 1.0f}};
  EXPECT_EQ(loaded->PageRank(teleport), built->PageRank(teleport));
  EXPECT_EQ(loaded->Node(wn->Senses("cook", WordPos::kVerb)[0].synset), 5);
  // Other options are another file.
  WordNetGraphOptions other = options;
  other.gloss_edge_weight = 0.5;
  EXPECT_NE(WordNetGraph::CacheFileName(*wn, other), file.filename().string());
  // A truncated file, or one whose edges point outside the graph, is rebuilt.
  const std::string good = ReadFileToString(file);
  for (const std::string& bad : {good.substr(0, good.size() / 2), [&] {
                                   std::string b = good;
                                   b[24 + 8 * 6 + 4 * 7] = char(0xFF);  // first edge source
                                   return b;
                                 }()}) {
    testing_util::WriteBytes(file, bad);
    const auto rebuilt = WordNetGraph::Cached(*wn, options, cache);
    EXPECT_EQ(rebuilt->EdgeCount(), built->EdgeCount());
    EXPECT_EQ(rebuilt->PageRank(teleport), built->PageRank(teleport));
    EXPECT_EQ(ReadFileToString(file), good);
  }
  // No cache folder, or one that cannot be written, only costs the build.
  EXPECT_EQ(WordNetGraph::Cached(*wn, options, {})->EdgeCount(), built->EdgeCount());
  testing_util::WriteBytes(testing_util::ScratchDir() / "a-file", "x");
  EXPECT_EQ(WordNetGraph::Cached(*wn, options, testing_util::ScratchDir() / "a-file" / "sub")->EdgeCount(),
            built->EdgeCount());
}

TEST(WordNet, BadDatabasesAreFileErrors) {
  const fs::path dir = WriteTinyWordNet(testing_util::ScratchDir() / "wn");
  testing_util::ExpectFileError([&] { WordNet::Open(dir / "missing"); }, "not a WordNet directory");
  const auto wn = WordNet::Open(dir);
  testing_util::ExpectFileError([&] { wn->ReadSynset({WordPos::kNoun, 5}); }, "does not start with this offset");
  testing_util::ExpectFileError([&] { wn->ReadSynset({WordPos::kNoun, 99999999}); }, "past the end");
  fs::remove(dir / "data.verb");
  testing_util::ExpectFileError([&] { WordNet::Open(dir); }, "data.verb");
  // The content hash changes when a file changes.
  const fs::path other = WriteTinyWordNet(testing_util::ScratchDir() / "wn2");
  const uint64_t before = WordNet::Open(other)->ContentHash();
  testing_util::WriteBytes(other / "cntlist.rev", "kitchen%1:06:00:: 1 13\n");
  EXPECT_NE(WordNet::Open(other)->ContentHash(), before);
}

TEST(WordNet, TheInstalledDatabaseHasWordNet30) {
  const fs::path dir = WordNet::DefaultDirectory();
  if (!fs::exists(dir / "data.noun")) GTEST_SKIP() << "no WordNet at " << dir << " (Debian: wordnet-base)";
  const auto wn = WordNet::Open(dir);
  EXPECT_GT(wn->LemmaCount(), 140000u);  // WordNet 3.0: 155,287 words
  const auto bed = wn->Senses("bed", WordPos::kNoun);
  ASSERT_GE(bed.size(), 2u);
  EXPECT_GT(bed[0].tag_count, bed[1].tag_count);
  EXPECT_NE(wn->ReadSynset(bed[0].synset).gloss.find("sleep"), std::string::npos);
  EXPECT_EQ(wn->BaseForms("bed", WordPos::kVerb), std::vector<std::string>{"bed"});  // not "be"
  EXPECT_EQ(wn->BaseForms("children", WordPos::kNoun), std::vector<std::string>{"child"});
}

}  // namespace
}  // namespace openplace
