#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>

#include "openplace/cli/commands.h"
#include "openplace/hub/model_hub.h"
#include "openplace/util/error.h"

namespace openplace::cli {

int RunModelFetch(const ModelFetchOptions& options, const GlobalFlags& flags, std::ostream& out) {
  FetchOptions fetch = options.fetch;
  ProgressPrinter progress(flags);
  fetch.progress = progress.Callback();
  const FetchResult result = FetchModel(options.repo_id, fetch);
  progress.Finish();
  Log(LogLevel::kInfo, "model fetch: ", result.files.size(), " files (", result.files_reused, " already in place), ",
      result.bytes_downloaded / 1e6, " MB downloaded");
  if (options.json) {
    nlohmann::ordered_json j;
    j["repo_id"] = options.repo_id;
    j["commit"] = result.commit;
    j["dir"] = result.dir.string();
    j["bytes_downloaded"] = result.bytes_downloaded;
    j["files_reused"] = result.files_reused;
    j["files"] = nlohmann::json::array();
    for (const HubFile& f : result.files)
      j["files"].push_back({{"path", f.path}, {"size", f.size}, {"sha256", f.sha256}});
    out << j.dump() << "\n";
  } else {
    out << result.dir.string() << "\n";  // so that `--model "$(openplace model fetch REPO)"` works
  }
  return 0;
}

std::filesystem::path EncoderCacheDir() {
  if (const char* dir = std::getenv("OPENPLACE_CACHE_DIR"); dir != nullptr && *dir) return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME");
      xdg != nullptr && *xdg && std::filesystem::path(xdg).is_absolute()) {
    return std::filesystem::path(xdg) / "openplace";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home)
    return std::filesystem::path(home) / ".cache" / "openplace";
  return {};
}

EncoderSpec ResolveModel(EncoderSpec spec) {
  if (spec.cache_dir.empty()) spec.cache_dir = EncoderCacheDir();
  if (spec.model.empty() || std::filesystem::exists(spec.model)) return spec;
  const std::string text = spec.model.string();
  const bool looks_like_repo = text.find('/') != std::string::npos && text.front() != '.' && text.front() != '/' &&
                               std::count(text.begin(), text.end(), '/') == 1;
  Require(looks_like_repo, "--model " + text + ": no such directory");
  const auto cached = FindCachedModel(text);
  Require(cached.has_value(), "--model " + text + ": no such directory, and no fetched copy of the hub repository " +
                                  text + " in " + ModelCacheDir().string() + "; run `openplace model fetch " + text +
                                  "`");
  spec.model = *cached;
  return spec;
}

Runner RegisterModel(CLI::App& app, const GlobalFlags& flags) {
  app.require_subcommand(1);
  auto options = std::make_shared<ModelFetchOptions>();
  options->fetch = FetchOptions::FromEnvironment();
  CLI::App* fetch = app.add_subcommand(
      "fetch", "Download a model (config, tokenizer, safetensors) from the Hugging Face hub; prints its directory");
  fetch->add_option("REPO_ID", options->repo_id, "Hub repository, e.g. openai/clip-vit-base-patch16")->required();
  fetch->add_option("--revision", options->fetch.revision, "Branch, tag or commit")->capture_default_str();
  fetch->add_option("--dir", options->fetch.dir,
                    "Directory to fetch into (default: the cache, " +
                        std::string("$XDG_CACHE_HOME/openplace/models/ORG--NAME/snapshots/COMMIT)"));
  fetch
      ->add_option("--include", options->fetch.include,
                   "Glob patterns of the files to fetch (default: *.json, merges.txt and the safetensors weights)")
      ->expected(1, -1);
  fetch->add_option("--retries", options->fetch.retries, "Resumed attempts after a broken transfer")
      ->capture_default_str();
  fetch->add_flag("--json", options->json, "Print the commit, directory and files as JSON");
  fetch->fallthrough();
  return [options, &flags]() { return RunModelFetch(*options, flags, std::cout); };
}

}  // namespace openplace::cli
