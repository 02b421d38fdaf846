#include "openplace/encode/lookup.h"

#include <gtest/gtest.h>

#include <cmath>

#include "openplace/util/random.h"

namespace openplace {
namespace {

// Rows drawn around `centres` (unit vectors), normalised.
EmbeddingMatrix Clustered(const std::vector<Eigen::VectorXf>& centres, int per_cluster, double noise, uint64_t seed,
                          std::vector<int>* truth = nullptr) {
  Rng rng(seed);
  const int dim = int(centres[0].size());
  EmbeddingMatrix rows(Eigen::Index(centres.size()) * per_cluster, dim);
  for (size_t c = 0; c < centres.size(); ++c) {
    for (int i = 0; i < per_cluster; ++i) {
      Eigen::VectorXf v = centres[c];
      for (int d = 0; d < dim; ++d) v[d] += float(rng.Normal(0, noise));
      rows.row(Eigen::Index(c) * per_cluster + i) = v.normalized().transpose();
      if (truth) truth->push_back(int(c));
    }
  }
  return rows;
}

Eigen::VectorXf Axis(int dim, int i) {
  Eigen::VectorXf v = Eigen::VectorXf::Zero(dim);
  v[i] = 1;
  return v;
}

TEST(KMeans, RecoversWellSeparatedClustersAndIsRepeatable) {
  std::vector<int> truth;
  const EmbeddingMatrix rows = Clustered({Axis(8, 0), Axis(8, 3), Axis(8, 6)}, 5, 0.05, 11, &truth);
  const KMeansResult a = KMeans(rows, {3, 50, 1});
  ASSERT_EQ(a.centroids.rows(), 3);
  // Same cluster in truth <=> same cluster found.
  for (size_t i = 0; i < truth.size(); ++i) {
    for (size_t j = 0; j < truth.size(); ++j) {
      EXPECT_EQ(truth[i] == truth[j], a.assignment[i] == a.assignment[j]) << i << " " << j;
    }
  }
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(a.centroids.row(c).norm(), 1, 1e-5);
    EXPECT_GE(a.nearest[size_t(c)], 0);
    EXPECT_EQ(a.assignment[size_t(a.nearest[size_t(c)])], c);
  }
  const KMeansResult b = KMeans(rows, {3, 50, 1});
  EXPECT_EQ(a.assignment, b.assignment);
  EXPECT_EQ((a.centroids - b.centroids).norm(), 0);
}

TEST(KMeans, CapsKByTheUsableRowsAndIgnoresZeroRows) {
  EmbeddingMatrix rows = EmbeddingMatrix::Zero(4, 4);
  rows(0, 0) = 1;
  rows(2, 1) = 1;
  const KMeansResult r = KMeans(rows, {3, 10, 5});
  EXPECT_EQ(r.centroids.rows(), 2);
  EXPECT_EQ(r.assignment[1], -1);
  EXPECT_EQ(r.assignment[3], -1);
  EXPECT_NE(r.assignment[0], r.assignment[2]);
  // Identical rows: k is still capped, no division by zero.
  EmbeddingMatrix same = EmbeddingMatrix::Zero(5, 3);
  same.col(0).setOnes();
  const KMeansResult s = KMeans(same, {3, 10, 5});
  EXPECT_EQ(s.centroids.rows(), 3);
  EXPECT_TRUE(s.centroids.allFinite());
}

TEST(Lookup, RoomSimilarityAggregatesByMaxOrMean) {
  RoomEmbedding room;
  room.representatives = EmbeddingMatrix::Zero(2, 3);
  room.representatives(0, 0) = 1;
  room.representatives(1, 1) = 1;
  room.informative_views = 2;
  Eigen::VectorXf text(3);
  text << 0.6f, 0.8f, 0;
  EXPECT_NEAR(RoomSimilarity(room, text, Aggregation::kMax), 0.8, 1e-6);
  EXPECT_NEAR(RoomSimilarity(room, text, Aggregation::kMean), 0.7, 1e-6);
}

TEST(Lookup, RoomScoresAreASoftmax) {
  const std::vector<double> s = RoomScores({0.1, 0.3, 0.3}, 10);
  EXPECT_NEAR(s[0] + s[1] + s[2], 1, 1e-12);
  EXPECT_DOUBLE_EQ(s[1], s[2]);  // ties keep equal scores
  EXPECT_NEAR(s[1] / s[0], std::exp(2.0), 1e-9);
  // Large logits do not overflow.
  const std::vector<double> big = RoomScores({1, 0}, 1e4);
  EXPECT_NEAR(big[0], 1, 1e-12);
  EXPECT_TRUE(RoomScores({}, 1).empty());
}

TEST(Lookup, EmbedRoomMarksRoomsWithoutReadableViews) {
  const RoomEmbedding none = EmbedRoom(4, 0, EmbeddingMatrix::Zero(12, 6), {});
  EXPECT_FALSE(none.informative());
  EXPECT_EQ(none.representatives.rows(), 1);
  EXPECT_EQ(none.views, 12);
  const RoomEmbedding some = EmbedRoom(4, 0, Clustered({Axis(6, 0), Axis(6, 1)}, 4, 0.05, 3), {});
  EXPECT_EQ(some.representatives.rows(), 3);  // K = 3 by default
  EXPECT_EQ(some.informative_views, 8);
}

TEST(Lookup, CenteredTypingFavoursWhatSetsARoomApart) {
  // Every room is close to type 0 (a shared component); room 2 alone leans to type 1.
  const int dim = 4;
  std::vector<RoomEmbedding> rooms(4);
  for (int r = 0; r < 4; ++r) {
    Eigen::VectorXf v = Axis(dim, 0) * 0.9f + Axis(dim, 2) * 0.3f;
    if (r == 2) v += Axis(dim, 1) * 0.35f;
    rooms[size_t(r)].representatives = v.normalized().transpose();
    rooms[size_t(r)].informative_views = 1;
  }
  EmbeddingMatrix types(2, dim);
  types.row(0) = Axis(dim, 0).transpose();
  types.row(1) = Axis(dim, 1).transpose();
  std::vector<const RoomEmbedding*> ptrs;
  for (const auto& r : rooms) ptrs.push_back(&r);
  const auto plain = TypeRooms(ptrs, types, 10, Aggregation::kMax, false);
  EXPECT_EQ(plain[2].label, 0);  // the shared component wins without centring
  const auto centered = TypeRooms(ptrs, types, 10, Aggregation::kMax, true);
  EXPECT_EQ(centered[2].label, 1);
  for (const auto& t : centered) EXPECT_NEAR(t.probabilities[0] + t.probabilities[1], 1, 1e-12);
  // An uninformative room gets uniform probabilities and no label.
  rooms[0].informative_views = 0;
  const auto with_empty = TypeRooms(ptrs, types, 10, Aggregation::kMax, true);
  EXPECT_EQ(with_empty[0].label, -1);
  EXPECT_DOUBLE_EQ(with_empty[0].probabilities[0], 0.5);
}

}  // namespace
}  // namespace openplace
