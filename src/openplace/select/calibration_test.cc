#include "openplace/select/calibration.h"

#include "openplace/encode/lexical_encoder.h"

#include <gtest/gtest.h>

#include "openplace/util/error.h"
#include "openplace/util/random.h"
#include "openplace/util/test_util.h"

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
  // Samples from a known model: 6 rooms, the true room drawn from the scores.
  SampleSet set;
  set.skipped_per_instruction.assign(50, 0);
  Rng rng(3);
  for (int i = 0; i < 400; ++i) {
    SelectionSample s;
    s.instruction = i % 50;
    s.building = i / 50;
    double total = 0;
    for (int r = 0; r < 6; ++r) {
      s.scores.push_back(std::exp(rng.Normal(0, 1.5)));
      total += s.scores.back();
    }
    for (double& v : s.scores) v /= total;
    s.truth = {int(rng.Index(6))};
    set.samples.push_back(s);
  }
  set.skipped = 7;
  CalibrationOptions options;
  const Calibration c = Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, options);
  EXPECT_EQ(c.calibration_samples + c.validation_samples, 400);
  EXPECT_EQ(c.validation_samples, 120);
  EXPECT_EQ(c.skipped_samples, 7);
  EXPECT_EQ(c.acp.table.size(), 99u);
  EXPECT_EQ(int(c.acp.scores.size()), c.calibration_samples);
  // Coverage falls and sets shrink along the grid; alpha* is a grid point with the best IoU.
  EXPECT_GE(c.acp.table.front().coverage, c.acp.table.back().coverage);
  EXPECT_GE(c.cp.table.front().set_size, c.cp.table.back().set_size);
  double best = 0;
  for (const auto& row : c.acp.table) best = std::max(best, row.iou);
  EXPECT_DOUBLE_EQ(c.acp.Row(c.acp.alpha_star)->iou, best);
  // Another seed, another split.
  options.seed = 2;
  EXPECT_NE(Calibrate(set, {"test", "test/identity", 16, 20.0, {}}, options).acp.scores, c.acp.scores);

  const auto path = testing_util::ScratchDir() / "calibration.json";
  WriteCalibration(path, c);
  const Calibration back = ReadCalibration(path);
  EXPECT_EQ(back.encoder.identity, "test/identity");
  EXPECT_EQ(back.calibration_samples, c.calibration_samples);
  for (const double alpha : {0.05, 0.1, 0.37}) EXPECT_NEAR(back.acp.QHat(alpha), c.acp.QHat(alpha), 1e-9);
  EXPECT_NEAR(back.cp.alpha_star, c.cp.alpha_star, 1e-12);
  testing_util::WriteBytes(path, "{\"format\": \"openplace-calibration\"}");
  testing_util::ExpectFileError([&] { ReadCalibration(path); }, "bad calibration file");
}

TEST(Calibration, QueriesSayWhenTheCalibrationIsTooSmall) {
  const Fixture f = MakeFixture(5, {"kitchen"});
  Calibration small;
  small.encoder = f.map.encoder;
  small.calibration_samples = 5;
  small.acp.scores = {0.5, 0.6, 0.7, 0.8, 0.9};
  small.acp.alpha_star = 0.5;
  Eigen::VectorXf text = Eigen::VectorXf::Zero(16);
  text[3] = 1;
  QueryOptions options;
  options.alpha = 0.1;  // needs 9 samples
  const QueryResult r = QueryEmbedded(f.map, &small, "cook", text, options);
  EXPECT_EQ(r.q_hat, kInfiniteQuantile);
  EXPECT_EQ(r.rooms.size(), 5u);
  EXPECT_NE(r.guarantee.find("too small"), std::string::npos) << r.guarantee;
  EXPECT_EQ(r.rooms.front().id, 4);
  options.alpha = 0.5;  // rank ceil(6 * 0.5) = 3 -> q_hat 0.7
  const QueryResult s = QueryEmbedded(f.map, &small, "cook", text, options);
  EXPECT_DOUBLE_EQ(s.q_hat, 0.7);
  EXPECT_EQ(s.rooms.size(), 1u);  // room 4 alone holds ~all the mass, which crosses 0.7
  // An instruction the encoder cannot read: uniform scores, said so.
  const QueryResult blank = QueryEmbedded(f.map, &small, "xyzzy", Eigen::VectorXf::Zero(16), options);
  EXPECT_FALSE(blank.informative);
  EXPECT_NE(blank.guarantee.find("uniform"), std::string::npos);
  options.method = ConformalMethod::kCp;
  EXPECT_THROW(QueryEmbedded(f.map, nullptr, "cook", text, options), Error);
}

TEST(Calibration, TheShippedLexicalCalibrationIsFound) {
  const auto path = ShippedCalibration("lexical");
  ASSERT_TRUE(path.has_value());
  const Calibration c = ReadCalibration(*path);
  EXPECT_EQ(c.encoder.name, "lexical");
  EXPECT_GT(c.calibration_samples, 1000);
  EXPECT_FALSE(ShippedCalibration("no-such-encoder").has_value());
  // It was made with today's lexical encoder: a change of its options or data needs
  // tools/make_lexical_calibration.sh, or `query` would refuse the default calibration.
  if (std::filesystem::exists(WordNet::DefaultDirectory() / "data.noun")) {
    EXPECT_EQ(c.encoder.identity, LexicalEncoder().Identity()) << "regenerate with sh tools/make_lexical_calibration.sh";
  }
}

}  // namespace
}  // namespace openplace
