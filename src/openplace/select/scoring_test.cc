#include "openplace/select/scoring.h"

#include <gtest/gtest.h>

#include "openplace/select/calibration_file.h"
#include "openplace/testing/samples.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {

constexpr int kDim = 16;

// Kitchens that look two ways (along axis 0 or along axis 1, as a generator's
// kitchens and a real plan's might) and bedrooms that look like the mean of
// both (axes 0 and 1 together, a little of axis 2). One kitchen prototype is
// then about as close to a bedroom as the bedroom prototype is; two are not.
Eigen::RowVectorXf RoomVector(int kind, Rng& rng) {
  Eigen::RowVectorXf v = Eigen::RowVectorXf::Zero(kDim);
  if (kind == 0) v[0] = 1;
  if (kind == 1) v[1] = 1;
  if (kind == 2) v[0] = v[1] = 1, v[2] = 0.15f;
  for (int d = 0; d < kDim; ++d) v[d] += float(rng.Normal(0, 0.03));
  return v.normalized();
}

BuildingMap MakeMap(Rng& rng, std::vector<std::vector<std::string>>& truth) {
  BuildingMap map;
  map.encoder = {"test", "test/identity", kDim, 20.0, {}};
  map.vocabulary.types = {"kitchen", "bedroom"};
  map.posterior_types = map.vocabulary.types;
  truth.clear();
  for (int r = 0; r < 12; ++r) {
    const int kind = r % 3;
    MapRoom room;
    room.embedding.room_id = r + 1;
    room.embedding.representatives = RoomVector(kind, rng);
    room.embedding.views = room.embedding.informative_views = 1;
    room.view_probabilities = {0.5, 0.5};  // the zero-shot typing says nothing
    map.rooms.push_back(room);
    map.layout.rooms.push_back({r + 1, 0, "", {}, RectPolygon(4.0 * r, 0, 4.0 * r + 4, 4), {}});
    truth.push_back({kind == 2 ? "bedroom" : "kitchen"});
  }
  return map;
}

// `count` buildings drawn as MakeMap does, with their truth.
struct Buildings {
  std::vector<BuildingMap> maps;
  std::vector<std::vector<std::vector<std::string>>> truth;
  std::vector<const BuildingMap*> pointers() const {
    std::vector<const BuildingMap*> out;
    for (const BuildingMap& m : maps) out.push_back(&m);
    return out;
  }
};
Buildings MakeBuildings(Rng& rng, size_t count) {
  Buildings b;
  b.maps.resize(count);
  b.truth.resize(count);
  for (size_t i = 0; i < count; ++i) b.maps[i] = MakeMap(rng, b.truth[i]);
  return b;
}

TEST(TypeFusion, ViewPrototypesFollowATypeThatLooksSeveralWays) {
  Rng rng(5);
  const Buildings buildings = MakeBuildings(rng, 5);
  const TypeFusion fusion = FitTypeFusion(buildings.pointers(), buildings.truth, /*fit_bias=*/false);
  ASSERT_TRUE(fusion.PrototypesFit(2, kDim));
  int kitchen_rows = 0;
  for (size_t row = 0; row < size_t(fusion.view_prototypes.rows()); ++row)
    kitchen_rows += fusion.PrototypeType(row) == 0;
  EXPECT_GE(kitchen_rows, 2);
  // New buildings drawn the same way are typed right, with confidence.
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<std::vector<std::string>> held_truth;
    BuildingMap held = MakeMap(rng, held_truth);
    ApplyFusion(held, fusion);
    for (size_t r = 0; r < held.rooms.size(); ++r) {
      EXPECT_EQ(held.layout.rooms[r].type, held_truth[r].front()) << "room " << r;
      const auto& p = held.rooms[r].type_probabilities;
      EXPECT_GT(*std::max_element(p.begin(), p.end()), 0.8) << "room " << r;
    }
  }
}

TEST(TypeFusion, ZeroShotTypingIsUsedWhenItIsRight) {
  // Views that all look alike (the prototypes cannot tell the types apart)
  // but whose zero-shot typing is right: its weight must come out large.
  Rng rng(9);
  std::vector<BuildingMap> maps(4);
  std::vector<std::vector<std::vector<std::string>>> truth(maps.size());
  for (size_t b = 0; b < maps.size(); ++b) {
    maps[b] = MakeMap(rng, truth[b]);
    for (size_t r = 0; r < maps[b].rooms.size(); ++r) {
      maps[b].rooms[r].embedding.representatives = RoomVector(0, rng);
      maps[b].rooms[r].view_probabilities =
          truth[b][r].front() == "kitchen" ? std::vector<double>{0.8, 0.2} : std::vector<double>{0.2, 0.8};
    }
  }
  std::vector<const BuildingMap*> pointers;
  for (const BuildingMap& m : maps) pointers.push_back(&m);
  const TypeFusion fusion = FitTypeFusion(pointers, truth, false);
  ApplyFusion(maps[0], fusion);
  for (size_t r = 0; r < maps[0].rooms.size(); ++r) {
    EXPECT_EQ(maps[0].layout.rooms[r].type, truth[0][r].front()) << "room " << r;
  }
}

TEST(TypeFusion, SeveralPrototypesPerTypeRoundTripThroughTheCalibrationFile) {
  Rng rng(5);
  const Buildings buildings = MakeBuildings(rng, 5);
  const auto& maps = buildings.maps;
  Calibration c = Calibrate(testing_util::KnownModelSamples(200, 20, 3, 7), maps[0].encoder, {});
  c.scoring.mode = ScoringMode::kMixed;
  c.scoring.fusion = FitTypeFusion(buildings.pointers(), buildings.truth, false);
  c.fusion_types = maps[0].posterior_types;
  const auto path = testing_util::ScratchDir() / "fusion_calibration.json";
  WriteCalibration(path, c);
  const Calibration back = ReadCalibration(path);
  EXPECT_EQ(back.scoring.fusion.view_prototype_types, c.scoring.fusion.view_prototype_types);
  EXPECT_EQ(back.scoring.fusion.zero_shot_weights.size(), c.scoring.fusion.zero_shot_weights.size());
  ASSERT_EQ(back.scoring.fusion.view_prototypes.rows(), c.scoring.fusion.view_prototypes.rows());
  EXPECT_LT((back.scoring.fusion.view_prototypes - c.scoring.fusion.view_prototypes).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(TypeOverlap, ALivingRoomServesAsTheDiningRoomOfAHomeWithoutOne) {
  const std::vector<std::vector<std::vector<std::string>>> truth = {
      // A home without a dining room: four of its five living rooms are also
      // the dining room; six kitchens; an unmatched room.
      {{"living room", "dining room"},
       {"living room", "dining room"},
       {"living room", "dining room"},
       {"living room", "dining room"},
       {"living room"},
       {"kitchen"},
       {"kitchen"},
       {"kitchen"},
       {"kitchen"},
       {"kitchen"},
       {"kitchen"},
       {}},
      // A home with one: its living rooms are living rooms (and count only
      // for types it has no room of).
      {{"living room"},
       {"living room"},
       {"living room"},
       {"living room"},
       {"living room"},
       {"dining room"},
       {"kitchen"}}};
  const std::vector<std::string> types = {"living room", "dining room", "kitchen"};
  const auto overlap = FitTypeOverlap(truth, types);
  ASSERT_EQ(overlap.size(), 3u);
  EXPECT_EQ(overlap[0], (std::vector<double>{0.0, 0.8, 0.0}));
  EXPECT_EQ(overlap[1], (std::vector<double>{0.0, 0.0, 0.0}));  // one dining room: too few to say
  EXPECT_EQ(overlap[2], (std::vector<double>{0.0, 0.0, 0.0}));  // kitchens are only kitchens

  // "serve the meal" in a home without a dining room: through the overlap its
  // living room comes before the kitchen; without it the two tie.
  BuildingMap map;
  map.encoder = {"test", "test/identity", kDim, 20.0, {}};
  map.vocabulary.types = types;
  map.posterior_types = types;
  const auto add_room = [&](std::vector<double> p) {
    MapRoom room;
    room.embedding.room_id = int(map.rooms.size()) + 1;
    room.type_probabilities = std::move(p);
    map.rooms.push_back(room);
    const double x = 4.0 * double(map.layout.rooms.size());
    map.layout.rooms.push_back({room.embedding.room_id, 0, "", {}, RectPolygon(x, 0, x + 4, 4), {}});
  };
  add_room({1, 0, 0});
  add_room({0, 0, 1});
  EXPECT_EQ(TypeAbsence(map), (std::vector<double>{0.0, 1.0, 0.0}));
  EXPECT_EQ(TypeMatchWeights({0.1, 0.9, 0.0}, overlap, TypeAbsence(map)),
            (std::vector<double>{0.1 + 0.8 * 0.9, 0.9, 0.0}));
  EXPECT_EQ(TypeMatchWeights({0.1, 0.9, 0.0}, {}, {}), (std::vector<double>{0.1, 0.9, 0.0}));
  EXPECT_THROW(TypeMatchWeights({0.5, 0.5}, overlap, {1, 1}), Error);
  InstructionEvidence meal{{0.0, 0.0}, {0.0, 1.0, 0.0}};
  ScoringParams params;
  params.mode = ScoringMode::kTypes;
  params.direct_scale = 0;
  params.type_scale = 1;
  params.instruction_scale = 50;
  const auto alone = ScoreRooms(map, meal, params);
  EXPECT_NEAR(alone[0], alone[1], 1e-9);
  params.type_overlap = overlap;
  EXPECT_GT(ScoreRooms(map, meal, params)[0], 0.99);
  // With a dining room of its own, the home's living room is only that.
  add_room({0, 1, 0});
  meal.similarities.push_back(0.0);
  const auto with_dining = ScoreRooms(map, meal, params);
  EXPECT_GT(with_dining[2], 0.99);
  EXPECT_NEAR(with_dining[0], with_dining[1], 1e-9);

  // The calibration file keeps it; a file without one scores rooms by their own types.
  Calibration c = Calibrate(testing_util::KnownModelSamples(200, 20, 3, 7), map.encoder, {});
  c.scoring = params;
  c.fusion_types = types;
  const auto path = testing_util::ScratchDir() / "overlap_calibration.json";
  WriteCalibration(path, c);
  EXPECT_EQ(ReadCalibration(path).scoring.type_overlap, overlap);
  c.scoring.type_overlap.clear();
  WriteCalibration(path, c);
  EXPECT_TRUE(ReadCalibration(path).scoring.type_overlap.empty());
}

}  // namespace
}  // namespace openplace
