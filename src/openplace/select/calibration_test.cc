#include "openplace/select/calibration_file.h"
#include "openplace/select/query.h"
#include "openplace/select/samples.h"

#include "openplace/encode/lexical_encoder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "openplace/testing/samples.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {

// A map of `rooms` square rooms in a row whose representatives are the unit
// axes 0..rooms-1 (so a text along axis i scores room i), with a matching truth.
struct Fixture {
  BuildingMap map;
  BuildingLayout truth;
};

Fixture MakeFixture(int rooms, const std::vector<std::string>& types) {
  Fixture f;
  f.map.encoder = {"test", "test/identity", 16, 20.0, {}};
  f.map.layout.floors.push_back({0, 0.0, 2.7, {}});
  f.truth.floors.push_back({0, 0.0, 2.7, {}});
  for (int r = 0; r < rooms; ++r) {
    const Polygon2 square = RectPolygon(4.0 * r, 0, 4.0 * r + 4, 4);
    f.map.layout.rooms.push_back({r + 1, 0, "", {}, square, {}});
    f.truth.rooms.push_back({r + 1, 0, types[size_t(r) % types.size()], {}, square, {}});
    MapRoom room;
    room.embedding.room_id = r + 1;
    room.embedding.representatives = EmbeddingMatrix::Zero(1, 16);
    room.embedding.representatives(0, r) = 1;
    room.embedding.views = room.embedding.informative_views = 1;
    room.goal = Vec2(4.0 * r + 2, 2);
    f.map.rooms.push_back(room);
  }
  PrepareForQueries(f.map);
  return f;
}

// Embeds a text as the unit vector of its word counts over a fixed word list:
// a stand-in encoder whose prototypes can be worked out by hand.
class WordCountEncoder final : public Encoder {
 public:
  std::string Name() const override { return "words"; }
  std::string Identity() const override { return "words/test"; }
  int Dimension() const override { return int(kWords.size()); }
  double DefaultLogitScale() const override { return 10; }
  EmbeddingMatrix EncodeViews(const std::vector<const View*>& views) const override {
    return EmbeddingMatrix::Zero(Eigen::Index(views.size()), Dimension());
  }
  EmbeddingMatrix EncodeTexts(const std::vector<std::string>& texts) const override {
    EmbeddingMatrix out = EmbeddingMatrix::Zero(Eigen::Index(texts.size()), Dimension());
    for (size_t i = 0; i < texts.size(); ++i) {
      std::istringstream words(texts[i]);
      for (std::string w; words >> w;) {
        const auto it = std::find(kWords.begin(), kWords.end(), w);
        if (it != kWords.end()) out(Eigen::Index(i), Eigen::Index(it - kWords.begin())) += 1;
      }
    }
    NormalizeRows(out);
    return out;
  }
  inline static const std::vector<std::string> kWords = {"kitchen", "office", "stove", "sink", "desk", "eat"};
};

TEST(Calibration, TypePrototypesAddWhatRoomsOfTheTypeHold) {
  const WordCountEncoder encoder;
  const RoomTypeVocabulary vocabulary{{"kitchen", "office"}, {"{}"}};
  const std::vector<Instruction> bank = {{"eat", {"kitchen"}}};
  const EmbeddingMatrix embedded = encoder.EncodeTexts({"eat"});
  // Without objects: kitchen = unit(kitchen) + eat, office = unit(office).
  const TypePrototypes plain = MakeTypePrototypes(encoder, vocabulary, bank, embedded);
  EXPECT_FLOAT_EQ(plain.sums(0, 0), 1);
  EXPECT_FLOAT_EQ(plain.sums(0, 5), 1);
  EXPECT_FLOAT_EQ(plain.sums(0, 2), 0);
  // With objects at weight 2: the kitchen's stove (1) and sink (1) add
  // 2 * (1, 1) / sqrt(2); the office's desk adds 2; a type the vocabulary
  // does not hold is ignored.
  const TypeObjects objects = {
      {"kitchen", {{"stove", 1.0}, {"sink", 1.0}}}, {"office", {{"desk", 0.5}}}, {"garage", {{"sink", 1.0}}}};
  const TypePrototypes with = MakeTypePrototypes(encoder, vocabulary, bank, embedded, objects, 2.0);
  EXPECT_FLOAT_EQ(with.sums(0, 0), 1);
  EXPECT_FLOAT_EQ(with.sums(0, 2), float(2 / std::sqrt(2.0)));
  EXPECT_FLOAT_EQ(with.sums(0, 3), float(2 / std::sqrt(2.0)));
  EXPECT_FLOAT_EQ(with.sums(1, 1), 1);
  EXPECT_FLOAT_EQ(with.sums(1, 4), 2);
  EXPECT_FLOAT_EQ(with.sums(1, 3), 0);
  // An instruction that names only an object is now typed by it.
  const EmbeddingMatrix desk = encoder.EncodeTexts({"desk"});
  const EmbeddingMatrix p = with.Normalized();
  EXPECT_GT((p.row(1) * desk.row(0).transpose())(0), (p.row(0) * desk.row(0).transpose())(0));
  EXPECT_FLOAT_EQ((plain.Normalized().row(1) * desk.row(0).transpose())(0), 0);
  // Weight 0 leaves the prototypes as they were.
  EXPECT_EQ(MakeTypePrototypes(encoder, vocabulary, bank, embedded, objects, 0.0).sums, plain.sums);
  CalibrationOptions bad;
  bad.type_object_weight = -1;
  EXPECT_THROW(bad.Check(), Error);
}

TEST(Calibration, SamplesSkipBuildingsWithoutARightRoom) {
  const Fixture f = MakeFixture(4, {"kitchen", "bedroom"});
  const auto types = RoomTruthTypes(f.map, f.truth);
  ASSERT_EQ(types.size(), 4u);
  EXPECT_EQ(types[2], std::vector<std::string>{"kitchen"});
  Eigen::VectorXf text = Eigen::VectorXf::Zero(16);
  text[1] = 1;  // points at room 2
  const std::vector<double> scores = RoomScoresForText(f.map, text);
  EXPECT_EQ(RankOrder(scores).front(), 1);
  EXPECT_NEAR(scores[1] / scores[0], std::exp(20.0), 1e-3 * std::exp(20.0));
}

TEST(Calibration, SplitsDisjointlyAndRoundTripsThroughJson) {
  // Samples from a known model: 6 rooms, the true room drawn uniformly.
  SampleSet set = testing_util::KnownModelSamples(400, 50, 6, 3);
  set.skipped = 7;
  CalibrationOptions options;
  const Calibration c = Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, options);
  EXPECT_EQ(c.calibration_samples + c.validation_samples, 400);
  // 8 buildings of 50 samples: 2 (30 %, rounded) validate, 6 calibrate.
  EXPECT_EQ(c.validation_buildings, 2);
  EXPECT_EQ(c.validation_samples, 100);
  EXPECT_EQ(c.skipped_samples, 7);
  for (const Coverage coverage : {Coverage::kAny, Coverage::kAll}) {
    for (const ConformalMethod method : {ConformalMethod::kAcp, ConformalMethod::kRaps, ConformalMethod::kCp}) {
      const MethodCalibration& m = c.For(method, coverage);
      EXPECT_EQ(m.table.size(), 99u);
      EXPECT_EQ(int(m.scores.size()), c.calibration_samples);
      // Coverage falls along the grid; alpha* is the best-IoU grid point within [0.05, 0.3], alpha_best over all.
      EXPECT_GE(m.table.front().coverage, m.table.back().coverage);
      double best = 0, best_in_range = 0;
      for (const auto& row : m.table) {
        best = std::max(best, row.iou);
        if (row.alpha >= 0.05 - 1e-9 && row.alpha <= 0.3 + 1e-9) best_in_range = std::max(best_in_range, row.iou);
      }
      EXPECT_DOUBLE_EQ(m.Row(m.alpha_best)->iou, best);
      EXPECT_DOUBLE_EQ(m.Row(m.alpha_star)->iou, best_in_range);
      EXPECT_GE(m.alpha_star, 0.05 - 1e-9);
      EXPECT_LE(m.alpha_star, 0.3 + 1e-9);
    }
  }
  EXPECT_GE(c.conservative.all.cp.table.front().set_size, c.conservative.all.cp.table.back().set_size);
  // The validation and calibration buildings are disjoint.
  const std::vector<bool> validation = ValidationBuildings(8, 0.3, 1);
  EXPECT_EQ(std::count(validation.begin(), validation.end(), true), 2);
  // Another seed, another split.
  options.seed = 2;
  EXPECT_NE(Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, options).conservative.any.acp.scores,
            c.conservative.any.acp.scores);

  const auto path = testing_util::ScratchDir() / "calibration.json";
  WriteCalibration(path, c);
  const Calibration back = ReadCalibration(path);
  EXPECT_EQ(back.encoder.identity, "test/identity");
  EXPECT_EQ(back.calibration_samples, c.calibration_samples);
  for (const double alpha : {0.05, 0.1, 0.37}) {
    EXPECT_NEAR(back.conservative.any.acp.QHat(alpha), c.conservative.any.acp.QHat(alpha), 1e-9);
    EXPECT_NEAR(back.conservative.all.raps.QHat(alpha), c.conservative.all.raps.QHat(alpha), 1e-9);
  }
  // Each score keeps its instruction and building, so the confidence margin
  // is the same after the round trip.
  EXPECT_EQ(back.options.confidence, options.confidence);
  EXPECT_EQ(back.tight.any.acp.instructions, c.tight.any.acp.instructions);
  EXPECT_EQ(back.tight.any.acp.buildings, c.tight.any.acp.buildings);
  EXPECT_EQ(back.tight.any.acp.lower_bounds, c.tight.any.acp.lower_bounds);
  EXPECT_EQ(c.tight.any.acp.instruction_count, 50);
  EXPECT_EQ(c.tight.any.acp.building_count, 6);
  EXPECT_NEAR(back.conservative.all.cp.alpha_star, c.conservative.all.cp.alpha_star, 1e-12);
  EXPECT_EQ(back.conservative.any.raps.raps.k_reg, c.conservative.any.raps.raps.k_reg);
  EXPECT_DOUBLE_EQ(back.conservative.any.raps.raps.lambda, c.conservative.any.raps.raps.lambda);
  testing_util::WriteBytes(path, "{\"format\": \"openplace-calibration\"}");
  testing_util::ExpectFileError([&] { ReadCalibration(path); }, "bad calibration file");
}

TEST(Calibration, TheConfidenceMarginRaisesTheThresholdAndZeroIsThePlainQuantile) {
  const SampleSet set = testing_util::KnownModelSamples(2000, 40, 6, 5);
  CalibrationOptions options;
  const Calibration confident = Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, options);
  options.confidence = 0;
  const Calibration plain = Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, options);
  for (const double alpha : {0.05, 0.1, 0.2, 0.3}) {
    const MethodCalibration& p = plain.tight.any.acp;
    const MethodCalibration& c = confident.tight.any.acp;
    EXPECT_TRUE(p.lower_bounds.empty());
    EXPECT_EQ(p.QHat(alpha), ConformalQuantile(p.scores, alpha));
    EXPECT_EQ(p.scores, c.scores);
    // 1,400 calibration pairs of 40 instructions: the margin lifts the
    // threshold, at most to where the plain one would give 99 %.
    EXPECT_GT(c.QHat(alpha), p.QHat(alpha)) << alpha;
    EXPECT_LE(c.QHat(alpha), p.QHat(0.01)) << alpha;
  }
  CalibrationOptions bad;
  bad.confidence = 0.3;
  EXPECT_THROW(bad.Check(), Error);
}

TEST(Calibration, QueriesSayWhenTheCalibrationIsTooSmall) {
  const Fixture f = MakeFixture(5, {"kitchen"});
  Calibration small;
  small.encoder = f.map.encoder;
  small.calibration_samples = 5;
  small.conservative.any.acp.scores = {0.5, 0.6, 0.7, 0.8, 0.9};
  small.conservative.any.acp.alpha_star = 0.5;
  small.scoring.direct_scale = 20;
  Eigen::VectorXf text = Eigen::VectorXf::Zero(16);
  text[3] = 1;
  QueryOptions options;
  options.sets = SetKind::kConservative;  // the tables this calibration holds
  options.alpha = 0.1;                    // needs 9 samples
  const QueryResult r = QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options);
  EXPECT_EQ(r.q_hat, kInfiniteQuantile);
  EXPECT_EQ(r.rooms.size(), 5u);
  EXPECT_NE(r.guarantee.find("Too few calibration pairs"), std::string::npos) << r.guarantee;
  EXPECT_EQ(r.rooms.front().id, 4);
  options.alpha = 0.5;  // rank ceil(6 * 0.5) = 3 -> q_hat 0.7
  const QueryResult s = QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options);
  EXPECT_DOUBLE_EQ(s.q_hat, 0.7);
  EXPECT_EQ(s.rooms.size(), 1u);  // room 4 alone holds ~all the mass, which crosses 0.7
  // Kept with their groups, five pairs of a single instruction promise
  // nothing about new instructions at any confidence.
  Calibration one = small;
  one.options.confidence = 0.9;
  one.conservative.any.acp.instructions = {0, 0, 0, 0, 0};
  one.conservative.any.acp.buildings = {0, 1, 2, 3, 4};
  one.conservative.any.acp.SetConfidence(0.9);
  const QueryResult single = QueryEmbedded(f.map, &one, "cook", text, TypeTexts(), options);
  EXPECT_EQ(single.q_hat, kInfiniteQuantile);
  EXPECT_EQ(single.rooms.size(), 5u);
  EXPECT_NE(single.guarantee.find("Too few calibration instructions and buildings (1 and 5)"), std::string::npos)
      << single.guarantee;
  // Five instructions in one building each: the margin of 5 independent pairs.
  one.conservative.any.acp.instructions = {0, 1, 2, 3, 4};
  one.conservative.any.acp.SetConfidence(0.5);  // confidence 0.5: no margin, Eq. (8)
  const QueryResult five = QueryEmbedded(f.map, &one, "cook", text, TypeTexts(), options);
  EXPECT_DOUBLE_EQ(five.q_hat, 0.7);
  EXPECT_NE(five.guarantee.find("(calibrated on 5 instructions in 5 buildings, 5 pairs)"), std::string::npos)
      << five.guarantee;
  // An instruction the encoder cannot read: uniform scores, said so.
  const QueryResult blank = QueryEmbedded(f.map, &small, "xyzzy", Eigen::VectorXf::Zero(16), TypeTexts(), options);
  EXPECT_FALSE(blank.informative);
  EXPECT_NE(blank.guarantee.find("uniform"), std::string::npos);
  options.method = ConformalMethod::kCp;
  EXPECT_THROW(QueryEmbedded(f.map, nullptr, "cook", text, TypeTexts(), options), Error);
}

TEST(Calibration, RandomisedSetsHaveTheirOwnTables) {
  const SampleSet set = testing_util::KnownModelSamples(400, 50, 6, 3);
  const Calibration c = Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, CalibrationOptions{});
  ASSERT_TRUE(c.conservative.present && c.randomized.present);
  for (const Coverage coverage : {Coverage::kAny, Coverage::kAll}) {
    for (const ConformalMethod method : {ConformalMethod::kAcp, ConformalMethod::kRaps}) {
      const MethodCalibration& kept = c.For(method, coverage, SetKind::kConservative);
      const MethodCalibration& randomized = c.For(method, coverage, SetKind::kRandomized);
      const MethodCalibration& tight = c.For(method, coverage, SetKind::kTight);
      ASSERT_EQ(randomized.scores.size(), kept.scores.size());
      ASSERT_EQ(tight.scores.size(), kept.scores.size());
      // s_{k-1} + u f(k) <= s_k sample by sample, so with the same penalty every
      // order statistic is at most the conservative one; u < 1 makes most smaller.
      if (method == ConformalMethod::kAcp) {
        int smaller = 0;
        for (size_t i = 0; i < kept.scores.size(); ++i) {
          EXPECT_LE(randomized.scores[i], kept.scores[i] + 1e-12);
          smaller += randomized.scores[i] < kept.scores[i] - 1e-9 ? 1 : 0;
        }
        EXPECT_GT(smaller, int(kept.scores.size()) / 2);
        // Tight: s_{k-1} <= s_{k-1} + u f(k), so below the randomised ones too.
        for (size_t i = 0; i < kept.scores.size(); ++i) EXPECT_LE(tight.scores[i], randomized.scores[i] + 1e-12);
      }
      // Tight sets use the conservative rule (never empty) and keep about 1 - alpha.
      EXPECT_GE(tight.Row(0.1)->coverage, 0.8);
      EXPECT_LE(tight.Row(0.1)->set_size, kept.Row(0.1)->set_size + 1e-12);
      // Each kind's validation coverage is about 1 - alpha at alpha = 0.1 (100 validation samples).
      EXPECT_GE(randomized.Row(0.1)->coverage, 0.8);
      EXPECT_GE(kept.Row(0.1)->coverage, randomized.Row(0.1)->coverage - 1e-12);
    }
    // CP has no u: one table for every kind.
    EXPECT_EQ(&c.For(ConformalMethod::kCp, coverage, SetKind::kRandomized),
              &c.For(ConformalMethod::kCp, coverage, SetKind::kConservative));
    EXPECT_EQ(&c.For(ConformalMethod::kCp, coverage, SetKind::kTight),
              &c.For(ConformalMethod::kCp, coverage, SetKind::kConservative));
  }

  // A query takes the table of the set it makes: the calibration's kind by default.
  const Fixture f = MakeFixture(5, {"kitchen"});
  Calibration small;
  small.encoder = f.map.encoder;
  small.calibration_samples = 5;
  small.scoring.direct_scale = 20;
  small.conservative.any.acp.scores = {0.5, 0.6, 0.7, 0.8, 0.9};
  small.randomized.any.acp.scores = {0.1, 0.2, 0.3, 0.4, 0.5};
  small.tight.any.acp.scores = {0.0, 0.0, 0.2, 0.3, 0.4};
  Eigen::VectorXf text = Eigen::VectorXf::Zero(16);
  text[3] = 1;
  small.options.sets = SetKind::kConservative;
  QueryOptions options;
  options.alpha = 0.5;  // the third of five
  EXPECT_DOUBLE_EQ(QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options).q_hat, 0.7);
  options.sets = SetKind::kRandomized;
  const QueryResult r = QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options);
  EXPECT_TRUE(r.randomized());
  EXPECT_EQ(r.sets, SetKind::kRandomized);
  EXPECT_DOUBLE_EQ(r.q_hat, 0.3);
  options.sets = SetKind::kTight;
  const QueryResult t = QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options);
  EXPECT_FALSE(t.randomized());
  EXPECT_DOUBLE_EQ(t.q_hat, 0.2);
  EXPECT_FALSE(t.rooms.empty());  // the conservative rule: never empty
  small.options.sets = SetKind::kRandomized;
  options.sets.reset();
  EXPECT_DOUBLE_EQ(QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options).q_hat, 0.3);
  options.sets = SetKind::kConservative;
  EXPECT_DOUBLE_EQ(QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options).q_hat, 0.7);
  // Tables of a kind left empty are refused, not read as a calibration too small for any alpha.
  options.method = ConformalMethod::kRaps;
  EXPECT_THROW(QueryEmbedded(f.map, &small, "cook", text, TypeTexts(), options), Error);
}

TEST(Calibration, AnOlderFileServesOnlyTheKindOfSetItWasMadeFor) {
  const SampleSet set = testing_util::KnownModelSamples(400, 50, 6, 3);
  CalibrationOptions options;
  options.sets = SetKind::kRandomized;
  const Calibration c = Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, options);
  const auto path = testing_util::ScratchDir() / "calibration-v2.json";
  WriteCalibration(path, c);
  const Calibration v3 = ReadCalibration(path);  // the numbers as the file holds them
  // Format 2 held one kind of set, the file's "randomized" one, in "any" and "all".
  nlohmann::json doc = nlohmann::json::parse(ReadFileToString(path));
  doc["format_version"] = 2;
  doc["any"]["acp"] = doc["randomized_sets"]["any"]["acp"];
  doc["any"]["raps"] = doc["randomized_sets"]["any"]["raps"];
  doc["all"]["acp"] = doc["randomized_sets"]["all"]["acp"];
  doc["all"]["raps"] = doc["randomized_sets"]["all"]["raps"];
  doc.erase("randomized_sets");
  doc.erase("tight_sets");
  doc.erase("sets");
  testing_util::WriteBytes(path, doc.dump());
  const Calibration back = ReadCalibration(path);
  EXPECT_FALSE(back.conservative.present);
  EXPECT_FALSE(back.tight.present);
  ASSERT_TRUE(back.randomized.present);
  EXPECT_EQ(back.options.sets, SetKind::kRandomized);
  EXPECT_EQ(back.For(ConformalMethod::kAcp, Coverage::kAny, SetKind::kRandomized).scores,
            v3.For(ConformalMethod::kAcp, Coverage::kAny, SetKind::kRandomized).scores);
  EXPECT_EQ(back.For(ConformalMethod::kCp, Coverage::kAll, SetKind::kConservative).scores,
            v3.For(ConformalMethod::kCp, Coverage::kAll, SetKind::kConservative).scores);
  EXPECT_THROW(back.For(ConformalMethod::kRaps, Coverage::kAny, SetKind::kConservative), Error);
  EXPECT_THROW(back.For(ConformalMethod::kAcp, Coverage::kAny, SetKind::kTight), Error);
  // The written file round-trips every kind, the tight tables included.
  ASSERT_TRUE(v3.tight.present);
  EXPECT_EQ(v3.options.sets, SetKind::kRandomized);
  for (const Coverage coverage : {Coverage::kAny, Coverage::kAll}) {
    const MethodCalibration& read = v3.For(ConformalMethod::kRaps, coverage, SetKind::kTight);
    const MethodCalibration& made = c.For(ConformalMethod::kRaps, coverage, SetKind::kTight);
    ASSERT_EQ(read.scores.size(), made.scores.size());
    for (size_t i = 0; i < made.scores.size(); ++i) EXPECT_NEAR(read.scores[i], made.scores[i], 1e-8);
    EXPECT_EQ(read.raps.k_reg, made.raps.k_reg);
    EXPECT_DOUBLE_EQ(read.alpha_star, made.alpha_star);
  }
  // Writing it again would claim tables it does not have.
  EXPECT_THROW(WriteCalibration(path, back), Error);
}

TEST(Calibration, TheShippedLexicalCalibrationFitsTodaysEncoder) {
  const std::filesystem::path path =
      std::filesystem::path(OPENPLACE_SOURCE_DIR) / "data" / "calibration" / "lexical.json";
  const Calibration c = ReadCalibration(path);
  EXPECT_EQ(c.encoder.name, "lexical");
  EXPECT_GT(c.calibration_samples, 1000);
  // It was made with today's lexical encoder: a change of its options or data needs
  // tools/make_lexical_calibration.sh, or `query` would refuse the default calibration.
  if (std::filesystem::exists(WordNet::DefaultDirectory() / "data.noun")) {
    EXPECT_EQ(c.encoder.identity, LexicalEncoder().Identity())
        << "regenerate with sh tools/make_lexical_calibration.sh";
  }
}

}  // namespace
}  // namespace openplace

namespace openplace {
namespace {

TEST(Calibration, MapsTypedDifferentlyAreNotCalibratedTogether) {
  Fixture a = MakeFixture(4, {"kitchen", "bedroom"});
  Fixture b = MakeFixture(4, {"kitchen", "bedroom"});
  // b's rooms also carry shape evidence: "views+shape" against a's "views".
  b.map.posterior_types = {"kitchen", "bedroom"};
  for (MapRoom& room : b.map.rooms) room.shape_probabilities = {0.5, 0.5};
  EXPECT_EQ(a.map.Typing(), "views");
  EXPECT_EQ(b.map.Typing(), "views+shape");
  std::vector<BuildingMap> maps = {a.map, b.map};
  const std::vector<Instruction> bank = {{"cook", {"kitchen"}, "t:1"}};
  if (!std::filesystem::exists(WordNet::DefaultDirectory() / "data.noun")) GTEST_SKIP() << "no WordNet";
  EXPECT_THROW(CalibrateMaps(maps, {a.truth, b.truth}, bank, LexicalEncoder(), CalibrationOptions{}), Error);
}

TEST(Calibration, AMapTypedOtherwiseRefusesTheCalibration) {
  Fixture f = MakeFixture(3, {"kitchen"});
  Calibration c;
  c.encoder = f.map.encoder;
  c.typing = "views+shape";
  testing_util::ExpectFileError([&] { CheckCalibrationFits(c, f.map, "cal.json"); }, "typed from views+shape");
  c.typing = "views";
  c.shape_prior = "room_shape/0123";
  testing_util::ExpectFileError([&] { CheckCalibrationFits(c, f.map, "cal.json"); }, "room-shape prior");
  c.shape_prior = "";
  c.encoder.identity = "other/identity";
  testing_util::ExpectFileError([&] { CheckCalibrationFits(c, f.map, "cal.json"); }, "recalibrate");
  c.encoder = f.map.encoder;
  EXPECT_NO_THROW(CheckCalibrationFits(c, f.map, "cal.json"));
  EXPECT_EQ(CalibrationName(f.map), "test");
}

}  // namespace
}  // namespace openplace
