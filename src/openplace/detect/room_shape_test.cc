#include "openplace/detect/room_shape.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "openplace/detect/map.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

const fs::path kData = fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "room_shape";

size_t Feature(const std::string& name) {
  const auto& names = RoomShapeFeatureNames();
  return size_t(std::find(names.begin(), names.end(), name) - names.begin());
}

TEST(RoomShape, FeaturesOfAHandMadePlanHaveKnownValues) {
  const BuildingLayout layout = ReadLayout(kData / "layout.json");
  const auto f = RoomShapeFeatures(layout);
  ASSERT_EQ(f.size(), layout.rooms.size());
  // Room 1, the 9 x 1.2 m corridor: touches the living room, kitchen, both
  // bedrooms and the closet (the bathroom is 0.8 m away, beyond contact).
  EXPECT_NEAR(f[0][Feature("area_m2")], 10.8, 1e-9);
  EXPECT_NEAR(f[0][Feature("short_side_m")], 1.2, 1e-9);
  EXPECT_NEAR(f[0][Feature("long_side_m")], 9.0, 1e-9);
  EXPECT_NEAR(f[0][Feature("elongation")], 7.5, 1e-9);
  EXPECT_NEAR(f[0][Feature("rectangularity")], 1.0, 1e-9);
  EXPECT_EQ(f[0][Feature("neighbours")], 5);
  EXPECT_NEAR(f[0][Feature("inscribed_radius_m")], 0.6, 0.05);
  EXPECT_EQ(f[0][Feature("hub")], 1.0);  // the most connected room
  // Room 6, a 1 x 0.8 m closet: the smallest room, compactness 4 pi A / P^2.
  EXPECT_NEAR(f[5][Feature("compactness")], 4 * M_PI * 0.8 / (3.6 * 3.6), 1e-9);
  EXPECT_EQ(f[5][Feature("area_rank")], 0.0);
  EXPECT_NEAR(f[5][Feature("shared_fraction")], 1.0, 1e-9);  // walled in by other rooms
  // Room 2, the largest room; areas share the floor's total.
  EXPECT_EQ(f[1][Feature("area_rank")], 1.0);
  double share = 0;
  for (const auto& room : f) share += room[Feature("area_share")];
  EXPECT_NEAR(share, 1.0, 1e-9);
  for (const auto& room : f) EXPECT_EQ(room[Feature("rooms_on_floor")], 9);
  // Room 9 is cut at 45 degrees: not a rectangle.
  EXPECT_NEAR(f[8][Feature("rectangularity")], 2.0 / 2.5, 1e-6);
}

TEST(RoomShape, TheShippedPriorGivesTheTrainingScriptsProbabilities) {
  const std::filesystem::path shipped =
      std::filesystem::path(OPENPLACE_SOURCE_DIR) / "data" / "priors" / "room_shape.json";
  ASSERT_TRUE(std::filesystem::exists(shipped)) << "data/priors/room_shape.json is missing";
  const RoomShapePrior prior = RoomShapePrior::Load(shipped);
  const auto known = nlohmann::json::parse(ReadFileToString(kData / "known_answers.json"));
  const BuildingLayout layout = ReadLayout(kData / "layout.json");
  const auto features = RoomShapeFeatures(layout);
  const auto want_features = known.at("features").get<std::vector<std::vector<double>>>();
  const auto want = known.at("probabilities").get<std::vector<std::vector<double>>>();
  ASSERT_EQ(want.size(), features.size());
  // The neighbours, as the script read them from `openplace features --neighbours`.
  const auto neighbours = RoomNeighbours(layout);
  const auto want_neighbours = known.at("neighbours").get<std::vector<std::vector<size_t>>>();
  EXPECT_EQ(neighbours, want_neighbours);
  const auto probabilities = prior.RoomProbabilities(features, neighbours);
  ASSERT_EQ(probabilities, prior.RoomProbabilities(layout));
  // The script's features by name (it leaves out what its prior does not read).
  const auto want_names = known.at("feature_names").get<std::vector<std::string>>();
  const std::vector<std::string>& names = RoomShapeFeatureNames();
  std::vector<size_t> column;
  for (const auto& n : want_names) {
    const auto it = std::find(names.begin(), names.end(), n);
    ASSERT_NE(it, names.end()) << n;
    column.push_back(size_t(it - names.begin()));
  }
  for (size_t r = 0; r < features.size(); ++r) {
    ASSERT_EQ(want_features[r].size(), column.size());
    for (size_t j = 0; j < column.size(); ++j)
      EXPECT_NEAR(features[r][column[j]], want_features[r][j], 1e-9) << r << " " << want_names[j];
    const auto& p = probabilities[r];
    ASSERT_EQ(p.size(), want[r].size());
    double total = 0;
    for (size_t t = 0; t < p.size(); ++t) {
      EXPECT_NEAR(p[t], want[r][t], 1e-6) << "room " << r + 1 << " type " << prior.types()[t];
      total += p[t];
    }
    EXPECT_NEAR(total, 1.0, 1e-12);
  }
  EXPECT_EQ(prior.types().size(), 10u);
  EXPECT_EQ(prior.types().back(), "other");
  // A prior with an openings stage: the same rooms with their doors get the
  // script's probabilities of that stage.
  ASSERT_EQ(prior.has_openings(), known.contains("probabilities_with_doors"));
  if (prior.has_openings()) {
    const BuildingLayout with_doors = ReadLayout(kData / "layout_doors.json");
    const auto want_doors = known.at("probabilities_with_doors").get<std::vector<std::vector<double>>>();
    const auto p_doors = prior.RoomProbabilities(with_doors);
    ASSERT_EQ(p_doors.size(), want_doors.size());
    for (size_t r = 0; r < p_doors.size(); ++r) {
      ASSERT_EQ(p_doors[r].size(), want_doors[r].size());
      for (size_t t = 0; t < p_doors[r].size(); ++t)
        EXPECT_NEAR(p_doors[r][t], want_doors[r][t], 1e-6) << "room " << r + 1 << " with doors, type " << t;
    }
  }
  // Real plans make the corridor recognisable from its own shape.
  const auto corridor = prior.Probabilities(features[0]);
  EXPECT_EQ(prior.types()[size_t(std::max_element(corridor.begin(), corridor.end()) - corridor.begin())], "corridor");
}

// The openings stage types the rooms of a layout that knows its doors, the
// first stage the others: a two-type prior whose stages are known by hand
// (first stage: even odds; openings stage: raw scores = the room's doors to
// other rooms and to the outside).
TEST(RoomShape, TheOpeningsStageTypesRoomsWhoseDoorsAreKnown) {
  const fs::path dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "prior.json", R"({"format": "openplace-room-shape-prior", "types": ["a", "b"],
    "features": ["area_m2"], "transform": ["none"],
    "model": {"kind": "logistic", "mean": [0], "scale": [1], "coef": [[0], [0]], "intercept": [0, 0]},
    "openings": {"features": ["doors", "doors_outside"], "transform": ["none", "none"],
      "model": {"kind": "logistic", "mean": [0, 0], "scale": [1, 1], "coef": [[1, 0], [0, 1]], "intercept": [0, 0]}}})");
  const RoomShapePrior prior = RoomShapePrior::Load(dir / "prior.json");
  ASSERT_TRUE(prior.has_openings());
  const BuildingLayout plain = ReadLayout(kData / "layout.json");
  const BuildingLayout with_doors = ReadLayout(kData / "layout_doors.json");
  EXPECT_FALSE(LayoutKnowsOpenings(plain));
  EXPECT_TRUE(LayoutKnowsOpenings(with_doors));
  BuildingLayout said_none = with_doors;
  said_none.metadata["openings"] = "none";
  EXPECT_FALSE(LayoutKnowsOpenings(said_none));
  for (const auto& p : prior.RoomProbabilities(plain)) EXPECT_NEAR(p[0], 0.5, 1e-12);
  // The corridor (room 1) opens onto five rooms and the outside; the living
  // room onto two (its open connection to the kitchen is not a door).
  const std::vector<std::string>& names = RoomShapeFeatureNames();
  const auto at = [&](const std::string& n) {
    return size_t(std::find(names.begin(), names.end(), n) - names.begin());
  };
  const auto features = RoomShapeFeatures(with_doors);
  EXPECT_EQ(features[0][at("doors")], 5);
  EXPECT_EQ(features[0][at("doors_outside")], 1);
  EXPECT_EQ(features[1][at("doors")], 2);
  EXPECT_EQ(features[1][at("doors_outside")], 0);
  EXPECT_EQ(features[0][at("openings_known")], 1);
  const auto p = prior.RoomProbabilities(with_doors);
  EXPECT_NEAR(p[0][0], std::exp(5.0) / (std::exp(5.0) + std::exp(1.0)), 1e-12);
  EXPECT_NEAR(p[1][0], std::exp(2.0) / (std::exp(2.0) + 1), 1e-12);
}

TEST(RoomShape, BadPriorFilesAreFileErrors) {
  const fs::path dir = testing_util::ScratchDir();
  const auto write = [&](const std::string& text) {
    testing_util::WriteBytes(dir / "prior.json", text);
    return dir / "prior.json";
  };
  testing_util::ExpectFileError([&] { RoomShapePrior::Load(write("{")); }, "bad room-shape prior");
  testing_util::ExpectFileError([&] { RoomShapePrior::Load(write(R"({"format": "x"})")); },
                                "not an openplace room-shape prior");
  const std::string head = R"({"format": "openplace-room-shape-prior", "types": ["a", "b"], "features": ["area_m2"], )";
  testing_util::ExpectFileError(
      [&] {
        RoomShapePrior::Load(
            write(head + R"("model": {"kind": "gradient_boosted_trees", "learning_rate": 1, "init": [0, 0],
      "trees": [{"class": 0, "feature": [0, 0], "threshold": [1, 0], "left": [0, -1], "right": [1, -1], "value": [0, 1]}]}})"));
      },
      "child index");
  testing_util::ExpectFileError(
      [&] {
        RoomShapePrior::Load(
            write(R"({"format": "openplace-room-shape-prior", "types": ["a", "b"], "features": ["colour"],
      "model": {"kind": "logistic"}})"));
      },
      "unknown feature");
  // A valid two-class stump: area <= 5 m2 favours "a".
  const RoomShapePrior stump = RoomShapePrior::Load(write(head + R"("model": {"kind": "gradient_boosted_trees",
      "learning_rate": 0.5, "init": [0, 0], "trees": [{"class": 0, "feature": [0, -2, -2], "threshold": [5, 0, 0],
      "left": [1, -1, -1], "right": [2, -1, -1], "value": [0, 2, -2]}]}})"));
  std::vector<double> f(RoomShapeFeatureNames().size(), 0.0);
  f[0] = 4;
  EXPECT_NEAR(stump.Probabilities(f)[0], 1 / (1 + std::exp(-1.0)), 1e-12);
  f[0] = 6;
  EXPECT_NEAR(stump.Probabilities(f)[0], 1 / (1 + std::exp(1.0)), 1e-12);
}

// A context stage reads the first stage's probabilities of the neighbours:
// here a stump on "neighbours_max:a" (the largest P(a) among them).
TEST(RoomShape, TheContextStageReadsTheNeighboursFirstStageProbabilities) {
  const fs::path dir = testing_util::ScratchDir();
  EXPECT_EQ(RoomContextFeatureNames({"a", "b"}),
            (std::vector<std::string>{"neighbours_mean:a", "neighbours_max:a", "neighbours_sum:a", "neighbours_mean:b",
                                      "neighbours_max:b", "neighbours_sum:b"}));
  // First stage: area <= 5 m2 gives P(a) = 1 / (1 + e^-2), larger rooms 1 / (1 + e^2).
  const std::string stump = R"({"kind": "gradient_boosted_trees", "learning_rate": 1, "init": [0, 0],
      "trees": [{"class": 0, "feature": [0, -2, -2], "threshold": [5, 0, 0], "left": [1, -1, -1],
      "right": [2, -1, -1], "value": [0, 2, -2]}]})";
  // Context: P(a) rises by e^3 in odds when some neighbour has P(a) > 0.5, on top of nothing else.
  const std::string context = R"({"kind": "gradient_boosted_trees", "learning_rate": 1, "init": [0, 0],
      "trees": [{"class": 0, "feature": [0, -2, -2], "threshold": [0.5, 0, 0], "left": [1, -1, -1],
      "right": [2, -1, -1], "value": [0, 0, 3]}]})";
  testing_util::WriteBytes(dir / "prior.json", R"({"format": "openplace-room-shape-prior", "types": ["a", "b"],
      "features": ["area_m2"], "model": )" + stump +
                                                   R"(, "context": {"features": ["neighbours_max:a"],
      "model": )" + context + "}}");
  const RoomShapePrior prior = RoomShapePrior::Load(dir / "prior.json");
  ASSERT_TRUE(prior.has_context());
  std::vector<std::vector<double>> features(3, std::vector<double>(RoomShapeFeatureNames().size(), 0.0));
  features[0][0] = 4;  // small: a
  features[1][0] = 9;  // large, beside the small one
  features[2][0] = 9;  // large, beside the other large one only
  const auto p = prior.RoomProbabilities(features, {{1}, {0, 2}, {1}});
  const auto sigmoid = [](double x) { return 1 / (1 + std::exp(-x)); };
  EXPECT_NEAR(p[0][0], 0.5, 1e-12);           // its neighbour's P(a) is low: no tree fires
  EXPECT_NEAR(p[1][0], sigmoid(3.0), 1e-12);  // the small room next door
  EXPECT_NEAR(p[2][0], 0.5, 1e-12);
  // The first stage alone is what Probabilities gives.
  EXPECT_NEAR(prior.Probabilities(features[0])[0], sigmoid(2.0), 1e-12);
  testing_util::ExpectErrorOfType<Error>([&] { prior.RoomProbabilities(features, {{1}, {7}, {}}); }, "out of range");
  // A context input that names no known feature is a file error.
  testing_util::WriteBytes(dir / "bad.json", R"({"format": "openplace-room-shape-prior", "types": ["a", "b"],
      "features": ["area_m2"], "model": )" + stump +
                                                 R"(, "context": {"features": ["neighbours_max:c"],
      "model": )" + context + "}}");
  testing_util::ExpectFileError([&] { RoomShapePrior::Load(dir / "bad.json"); }, "unknown feature");
}

// A layout of three rooms in a row: the middle one touches both, the ends
// only it (a metre apart, more than the contact distance).
TEST(RoomShape, NeighboursShareEnoughBoundary) {
  BuildingLayout layout;
  for (int k = 0; k < 3; ++k) {
    RoomInfo room;
    room.id = k + 1;
    room.floor = 0;
    const double x0 = 3.0 * k + 0.1 * k;  // 0.1 m walls between them
    room.polygon = {Vec2(x0, 0), Vec2(x0 + 3, 0), Vec2(x0 + 3, 3), Vec2(x0, 3)};
    layout.rooms.push_back(room);
  }
  const auto neighbours = RoomNeighbours(layout);
  EXPECT_EQ(neighbours, (std::vector<std::vector<size_t>>{{1}, {0, 2}, {1}}));
  const auto features = RoomShapeFeatures(layout);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(features[i][9], double(neighbours[i].size()));
  // Another floor's room at the same place is no neighbour.
  layout.rooms[2].floor = 1;
  EXPECT_EQ(RoomNeighbours(layout), (std::vector<std::vector<size_t>>{{1}, {0}, {}}));
}

TEST(RoomShape, TypesMapIntoTheVocabularyPlusOther) {
  EXPECT_EQ(ShapePriorType("kitchen"), "kitchen");
  EXPECT_EQ(ShapePriorType("restroom"), "bathroom");
  EXPECT_EQ(ShapePriorType("balcony"), "other");
  EXPECT_EQ(ShapePriorType("garage"), "other");
}

TEST(TypeFusion, WeightsAndBiasCombineTheEvidenceLogLinearly) {
  BuildingMap map;
  map.vocabulary.types = {"kitchen", "bedroom"};
  map.posterior_types = {"kitchen", "bedroom", "other"};
  MapRoom room;
  room.shape_probabilities = {0.2, 0.6, 0.2};
  room.view_probabilities = {0.9, 0.1};
  room.embedding.representatives = EmbeddingMatrix::Ones(1, 4);
  room.embedding.informative_views = 1;
  // Views only (shape weight 0): "other" gets the vocabulary's mean, 1/2.
  TypeFusion views_only;
  views_only.shape_weight = 0.0;
  auto p = FuseTypes(map, room, views_only);
  EXPECT_NEAR(p[0] / p[1], 9.0, 1e-9);
  EXPECT_NEAR(p[2] / p[1], 5.0, 1e-9);
  // Shape and views at weight 1, with a bias against "other".
  TypeFusion both;
  both.bias = {0.0, 0.0, std::log(0.1)};
  p = FuseTypes(map, room, both);
  EXPECT_NEAR(p[0] / p[1], (0.2 * 0.9) / (0.6 * 0.1), 1e-9);
  EXPECT_NEAR(p[2] / p[1], (0.2 * 0.5 * 0.1) / (0.6 * 0.1), 1e-9);
  // Per-type view weights: views ignored for "bedroom" only.
  both.view_weights = {1.0, 0.0, 1.0};
  p = FuseTypes(map, room, both);
  EXPECT_NEAR(p[0] / p[1], (0.2 * 0.9) / 0.6, 1e-9);
  // No views: the shape alone.
  room.embedding.informative_views = 0;
  p = FuseTypes(map, room, TypeFusion{});
  for (size_t t = 0; t < 3; ++t) EXPECT_NEAR(p[t], room.shape_probabilities[t], 1e-12);
}

}  // namespace
}  // namespace openplace
