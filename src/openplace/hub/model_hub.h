#pragma once
// Downloading model weights from the Hugging Face hub (or a mirror with the
// same URL layout) over HTTPS with libcurl.
//
// The hub's layout, as huggingface_hub uses it:
//   GET {endpoint}/api/models/{repo_id}/revision/{revision}?blobs=true
//       -> {"sha": "<commit>", "siblings": [{"rfilename", "size", "blobId",
//           "lfs": {"sha256", "size"}}]}
//   GET {endpoint}/{repo_id}/resolve/{commit}/{rfilename}
//       -> the file (large files answer with a redirect to a CDN).
// Every file is downloaded to `<name>.part`, resumed with an HTTP Range
// request after a broken transfer (in the same run and in the next one),
// checked against the listed size and hash (sha256 for LFS files, the git
// blob sha1 for the others) and only then renamed into place. The snapshot
// counts as complete when its manifest `.openplace-fetch.json` exists.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "openplace/util/logging.h"

namespace openplace {

struct HubFile {
  std::string path;      // rfilename: relative path inside the repository
  uint64_t size = 0;     // bytes, from the listing
  std::string sha256;    // hex, for LFS files ("" when the hub gives none)
  std::string git_sha1;  // hex git blob id ("" when the hub gives none)
};

struct FetchOptions {
  // Hub endpoint without a trailing slash. Default "https://huggingface.co";
  // FromEnvironment() takes HF_ENDPOINT.
  std::string endpoint = "https://huggingface.co";
  // Bearer token for private or gated repositories ("" = none); FromEnvironment() takes HF_TOKEN.
  std::string token;
  // Branch, tag or commit.
  std::string revision = "main";
  // Target directory; empty = ModelCacheDir()/<org>--<name>/snapshots/<commit>.
  std::filesystem::path dir;
  // Cache root used when `dir` is empty; empty = ModelCacheDir().
  std::filesystem::path cache_dir;
  // Glob patterns (fnmatch) of the files to fetch; empty = what the CLIP
  // loader reads: every top-level .json, merges.txt, and the model weights
  // (model.safetensors or its shards; every .safetensors when neither exists).
  std::vector<std::string> include;
  // Further attempts after a broken transfer, each resuming where the last stopped.
  int retries = 4;
  // Wait before the first retry, doubled for each further one.
  double retry_delay_s = 1.0;
  // Give up connecting after this long.
  long connect_timeout_s = 30;
  // A transfer slower than 1 byte/s for this long counts as broken (never hang on a stalled server).
  long stall_timeout_s = 60;
  // Progress over all bytes to download (stage "fetch <file>").
  ProgressCallback progress;

  // Endpoint from HF_ENDPOINT and token from HF_TOKEN when those are set.
  static FetchOptions FromEnvironment();
  void Check() const;
};

struct FetchResult {
  std::filesystem::path dir;      // the snapshot directory, ready for --model
  std::string commit;             // the commit the revision resolved to
  std::vector<HubFile> files;     // what was fetched or found in place
  uint64_t bytes_downloaded = 0;  // over the network in this run
  int files_reused = 0;           // already present and verified
};

// Fetches the selected files of `repo_id` ("org/name"). Throws Error with the
// URL or FileError with the file when the hub refuses, a transfer keeps
// breaking, or a file fails its size or hash check (the bad file is removed).
FetchResult FetchModel(const std::string& repo_id, const FetchOptions& options);

// $XDG_CACHE_HOME/openplace/models, or ~/.cache/openplace/models.
std::filesystem::path ModelCacheDir();

// The complete cached snapshot of repo_id at `revision`, if one was fetched.
std::optional<std::filesystem::path> FindCachedModel(const std::string& repo_id, const std::string& revision = "main",
                                                     const std::filesystem::path& cache_dir = {});

// Which of `listing` FetchModel takes with `include` (empty = the default selection).
std::vector<HubFile> SelectFiles(const std::vector<HubFile>& listing, const std::vector<std::string>& include);

// Hex digests of a file's bytes; throw FileError.
std::string Sha256OfFile(const std::filesystem::path& path);
// Git's blob id: sha1 of "blob <size>\0" followed by the bytes.
std::string GitBlobSha1OfFile(const std::filesystem::path& path);

}  // namespace openplace
