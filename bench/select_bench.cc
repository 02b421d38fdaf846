// Query latency of the Select stage (issue 7), printed as a markdown table:
// a 100-room building (3 representatives per room, the lexical encoder's 4096
// dimensions), instructions embedded once beforehand, then scoring, the
// softmax and the ACP / RAPS / CP / top-1 set per query, with mixed scores
// (direct similarity plus the type match over ten fused type probabilities,
// through a dense type overlap).
//   openplace_select_bench [--rooms N]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>

#include "openplace/encode/lexical_encoder.h"
#include "openplace/select/calibration_file.h"
#include "openplace/select/query.h"
#include "openplace/util/random.h"

using namespace openplace;

int main(int argc, char** argv) {
  int rooms = 100;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--rooms" && i + 1 < argc) rooms = std::atoi(argv[++i]);
  }
  const LexicalEncoder encoder;
  const int dim = encoder.Dimension();
  // A map whose representatives are embeddings of real labelled "views"
  // (random mixes of the synthetic catalogue's class names), so their
  // sparsity is the lexical encoder's.
  const std::vector<std::string> classes = {
      "wall",  "floor", "ceiling",         "bed",          "sofa",    "toilet", "stove", "desk",
      "chair", "shelf", "washing machine", "refrigerator", "bathtub", "tv"};
  auto class_names = std::make_shared<std::map<int32_t, std::string>>();
  for (size_t c = 0; c < classes.size(); ++c) (*class_names)[int32_t(c)] = classes[c];
  BuildingMap map;
  map.encoder = {"lexical", encoder.Identity(), dim, encoder.DefaultLogitScale(), {}};
  map.layout.floors.push_back({0, 0.0, 2.7, {}});
  map.vocabulary.types = DefaultRoomTypes();
  map.posterior_types = map.vocabulary.types;
  map.posterior_types.push_back("other");
  Rng rng(5);
  for (int r = 0; r < rooms; ++r) {
    map.layout.rooms.push_back({r + 1, 0, "room", {}, RectPolygon(4.0 * r, 0, 4.0 * r + 4, 4), {}});
    // Views as Snap makes them: labelled pixels, walls, floor and ceiling
    // taking most of each, three objects the rest.
    std::vector<View> views(3);
    std::vector<const View*> pointers;
    for (View& view : views) {
      view.rgb = Image8(10, 10, 3);
      view.class_names = class_names;
      for (int p = 0; p < 100; ++p) view.labels.push_back(p < 30 ? 0 : p < 50 ? 1 : p < 70 ? 2 : -1);
      for (int j = 0; j < 3; ++j) {
        const int label = 3 + int(rng.Index(classes.size() - 3));
        for (int p = 70 + 10 * j; p < 80 + 10 * j; ++p) view.labels[size_t(p)] = label;
      }
      pointers.push_back(&view);
    }
    MapRoom room;
    room.embedding.room_id = r + 1;
    room.embedding.representatives = encoder.EncodeViews(pointers);
    room.embedding.views = room.embedding.informative_views = 3;
    double total = 0;
    for (size_t t = 0; t < map.posterior_types.size(); ++t)
      total += room.type_probabilities.emplace_back(rng.Uniform());
    for (double& p : room.type_probabilities) p /= total;
    map.rooms.push_back(room);
  }
  PrepareForQueries(map);
  const double density = double((map.query_matrix.array() != 0).count()) / double(map.query_matrix.size());
  std::printf("representatives: %lld x %lld, %.1f %% non-zero\n\n", static_cast<long long>(map.query_matrix.rows()),
              static_cast<long long>(map.query_matrix.cols()), 100 * density);
  std::vector<std::string> texts = {"I'm feeling hungry",  "I need to use the toilet",
                                    "time to sleep",       "where can I wash my clothes",
                                    "let's watch a movie", "I need to print a document"};
  const EmbeddingMatrix embedded = encoder.EncodeTexts(texts);
  const TypeTexts type_texts = TypeTexts::PerType(EncodeTypes(encoder, map.vocabulary));
  Calibration calibration;
  calibration.encoder = map.encoder;
  calibration.calibration_samples = 7272;  // the shipped labelled calibration's size
  calibration.scoring = {ScoringMode::kMixed, 20, 1, 10, {}, {}};
  // The type overlap, dense (the shipped one has two non-zero entries), so that its cost is the worst case.
  const size_t types = map.posterior_types.size();
  calibration.scoring.type_overlap.assign(types, std::vector<double>(types, 0.1));
  for (size_t t = 0; t < types; ++t) calibration.scoring.type_overlap[t][t] = 0;
  // Its pairs: 146 instructions in 74 buildings, thresholds at 90 % confidence (a binary search per query).
  std::vector<double> scores;
  std::vector<int> instructions, buildings;
  for (int i = 0; i < calibration.calibration_samples; ++i) {
    scores.push_back(rng.Uniform());
    instructions.push_back(i % 146);
    buildings.push_back((i / 146) % 74);
  }
  calibration.options.confidence = 0.9;
  // Every kind of set gets tables (tight, the default kind, included).
  for (CoverageCalibration* c :
       {&calibration.conservative.any, &calibration.conservative.all, &calibration.randomized.any,
        &calibration.randomized.all, &calibration.tight.any, &calibration.tight.all}) {
    for (MethodCalibration* m : {&c->acp, &c->raps, &c->cp}) {
      m->scores = scores;
      m->instructions = instructions;
      m->buildings = buildings;
      m->SetConfidence(calibration.options.confidence);
      m->alpha_star = 0.1;
    }
    c->raps.raps = {0.01, 2};
  }
  std::printf("| method | rooms | queries/s (excluding text encoding) | us/query |\n|---|---|---|---|\n");
  for (const ConformalMethod method :
       {ConformalMethod::kAcp, ConformalMethod::kRaps, ConformalMethod::kCp, ConformalMethod::kTop1}) {
    QueryOptions options;
    options.method = method;
    options.alpha = 0.1;
    size_t n = 0, sink = 0;
    const auto t0 = std::chrono::steady_clock::now();
    double seconds = 0;
    while (seconds < 1.5) {
      for (Eigen::Index q = 0; q < embedded.rows(); ++q, ++n) {
        sink += QueryEmbedded(map, &calibration, texts[size_t(q)], embedded.row(q).transpose(), type_texts, options)
                    .rooms.size();
      }
      seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    std::printf("| %s | %d | %.0f | %.1f |\n", ConformalMethodName(method).c_str(), rooms, n / seconds,
                1e6 * seconds / n);
    if (sink == 0) std::printf("(no rooms selected)\n");
  }
  // The same with a dense text embedding (as a vision-language model gives).
  Eigen::VectorXf dense(dim);
  for (int d = 0; d < dim; ++d) dense[d] = float(rng.Normal());
  dense.normalize();
  QueryOptions options;
  options.alpha = 0.1;
  size_t n = 0;
  const auto t0 = std::chrono::steady_clock::now();
  double seconds = 0;
  while (seconds < 1.5) {
    QueryEmbedded(map, &calibration, "dense", dense, type_texts, options);
    ++n;
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::printf("| acp, dense text embedding | %d | %.0f | %.1f |\n", rooms, n / seconds, 1e6 * seconds / n);
  return 0;
}
