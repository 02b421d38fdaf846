#include <iostream>
#include <nlohmann/json.hpp>

#include "openplace/cli/commands.h"
#include "openplace/io/png.h"
#include "openplace/util/error.h"

namespace openplace::cli {

int RunEmbed(const EmbedCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  Require(!options.texts.empty() || !options.images.empty(), "embed: give --text or --image inputs");
  Require(options.texts.empty() || options.images.empty(), "embed: give either texts or images, not both");
  Require(!options.as_view_classes || !options.texts.empty(), "embed: --as-view-classes needs --text inputs");
  const std::unique_ptr<Encoder> encoder = MakeEncoder(ResolveModel(options.encoder));
  EmbeddingMatrix vectors;
  if (!options.texts.empty()) {
    vectors = options.as_view_classes ? encoder->EncodeViewTexts(options.texts) : encoder->EncodeTexts(options.texts);
  } else {
    // An image is a view with pixels and no labels: encoders that read labels (lexical) give zero vectors.
    std::vector<View> views(options.images.size());
    std::vector<const View*> pointers;
    for (size_t i = 0; i < options.images.size(); ++i) {
      views[i].rgb = ReadPngRgb8(options.images[i]);
      pointers.push_back(&views[i]);
    }
    if (encoder->NeedsLabels())
      Log(LogLevel::kWarning, "embed: the ", encoder->Name(),
          " encoder reads labels, not pixels: image vectors are zero");
    vectors = encoder->EncodeViews(pointers);
  }
  nlohmann::ordered_json j;
  j["encoder"] = encoder->Identity();
  j["dimension"] = encoder->Dimension();
  j["inputs"] = options.texts.empty() ? nlohmann::json(options.images) : nlohmann::json(options.texts);
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < vectors.rows(); ++r) {
    rows.push_back(std::vector<float>(vectors.row(r).data(), vectors.row(r).data() + vectors.cols()));
  }
  j["vectors"] = rows;
  out << j.dump() << "\n";
  return 0;
}

Runner RegisterEmbed(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<EmbedCommandOptions>();
  app.add_option("--encoder", options->encoder.name, "lexical or clip")->capture_default_str();
  app.add_option("--model", options->encoder.model, "Model directory (clip)");
  app.add_option("--wordnet", options->encoder.wordnet_dir, "WordNet directory (lexical)");
  app.add_option("--text", options->texts, "Texts to embed")->expected(1, -1);
  app.add_flag("--as-view-classes", options->as_view_classes,
               "Embed each text as the class name of what a view shows, the way views are embedded (lexical: a bag "
               "of concepts), rather than as an instruction");
  app.add_option("--image", options->images, "PNG images to embed")->expected(1, -1)->check(CLI::ExistingFile);
  return [options, &flags]() { return RunEmbed(*options, flags, std::cout); };
}

}  // namespace openplace::cli
