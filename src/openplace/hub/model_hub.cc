#include "openplace/hub/model_hub.h"

#include <curl/curl.h>
#include <fnmatch.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestName = ".openplace-fetch.json";
constexpr size_t kMaxListingBytes = size_t{64} << 20;  // a repository listing is kilobytes; refuse a runaway body
constexpr size_t kMaxErrorBodyBytes = 4096;

void EnsureCurlInitialised() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (curl_global_init(CURL_GLOBAL_DEFAULT) != CURLE_OK) throw Error("libcurl could not be initialised");
  });
}

struct CurlDeleter {
  void operator()(CURL* handle) const { curl_easy_cleanup(handle); }
};
struct SlistDeleter {
  void operator()(curl_slist* list) const { curl_slist_free_all(list); }
};
using CurlHandle = std::unique_ptr<CURL, CurlDeleter>;
using HeaderList = std::unique_ptr<curl_slist, SlistDeleter>;

// Percent-encodes one URL path segment (RFC 3986 unreserved characters stay).
std::string EscapeSegment(const std::string& text) {
  std::string out;
  static const char* kHex = "0123456789ABCDEF";
  for (unsigned char c : text) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

std::string EscapePath(const std::string& path) {
  std::string out;
  size_t start = 0;
  while (true) {
    const size_t slash = path.find('/', start);
    out += EscapeSegment(path.substr(start, slash == std::string::npos ? std::string::npos : slash - start));
    if (slash == std::string::npos) break;
    out += '/';
    start = slash + 1;
  }
  return out;
}

void CheckRepoId(const std::string& repo_id) {
  static const std::regex kRepo(R"([A-Za-z0-9][A-Za-z0-9._-]*(/[A-Za-z0-9][A-Za-z0-9._-]*)?)");
  Require(std::regex_match(repo_id, kRepo) && repo_id.find("..") == std::string::npos,
          "model fetch: '" + repo_id +
              "' is not a hub repository id (expected ORG/NAME, e.g. openai/clip-vit-base-patch16)");
}

// A listed path must stay inside the target directory.
bool IsSafeRelativePath(const std::string& path) {
  if (path.empty() || path.front() == '/' || path.find('\\') != std::string::npos ||
      path.find('\0') != std::string::npos) {
    return false;
  }
  size_t start = 0;
  while (start <= path.size()) {
    const size_t slash = std::min(path.find('/', start), path.size());
    const std::string part = path.substr(start, slash - start);
    if (part.empty() || part == "." || part == "..") return false;
    start = slash + 1;
  }
  return true;
}

std::string CacheName(const std::string& repo_id) {
  std::string name = repo_id;
  const size_t slash = name.find('/');
  if (slash != std::string::npos) name.replace(slash, 1, "--");
  return name;
}

bool IsCommitHash(const std::string& revision) {
  return revision.size() == 40 && std::all_of(revision.begin(), revision.end(),
                                              [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
}

std::string HexOf(const unsigned char* digest, unsigned length) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (unsigned i = 0; i < length; ++i) {
    out += kHex[digest[i] >> 4];
    out += kHex[digest[i] & 15];
  }
  return out;
}

std::string DigestOfFile(const fs::path& path, const EVP_MD* algorithm, const std::string& prefix_format) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) throw FileError(path.string(), "cannot open for hashing");
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> context(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!context || EVP_DigestInit_ex(context.get(), algorithm, nullptr) != 1) throw Error("OpenSSL digest unavailable");
  if (!prefix_format.empty()) EVP_DigestUpdate(context.get(), prefix_format.data(), prefix_format.size());
  std::vector<unsigned char> buffer(size_t{1} << 20);
  while (true) {
    const size_t got = std::fread(buffer.data(), 1, buffer.size(), file.get());
    if (got > 0) EVP_DigestUpdate(context.get(), buffer.data(), got);
    if (got < buffer.size()) {
      if (std::ferror(file.get())) throw FileError(path.string(), "read error while hashing");
      break;
    }
  }
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned length = 0;
  EVP_DigestFinal_ex(context.get(), digest, &length);
  return HexOf(digest, length);
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

// Configuration shared by every request.
HeaderList CommonSetup(CURL* handle, const FetchOptions& options) {
  curl_easy_setopt(handle, CURLOPT_FOLLOWLOCATION, 1L);
  curl_easy_setopt(handle, CURLOPT_MAXREDIRS, 10L);
  curl_easy_setopt(handle, CURLOPT_PROTOCOLS_STR, "http,https");
  curl_easy_setopt(handle, CURLOPT_REDIR_PROTOCOLS_STR, "http,https");
  curl_easy_setopt(handle, CURLOPT_USERAGENT, "openplace-model-fetch/1");
  curl_easy_setopt(handle, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(handle, CURLOPT_CONNECTTIMEOUT, options.connect_timeout_s);
  curl_easy_setopt(handle, CURLOPT_LOW_SPEED_LIMIT, 1L);
  curl_easy_setopt(handle, CURLOPT_LOW_SPEED_TIME, options.stall_timeout_s);
  HeaderList headers;
  if (!options.token.empty()) {
    // libcurl does not forward this header when a redirect leaves the host (the CDN).
    headers.reset(curl_slist_append(nullptr, ("Authorization: Bearer " + options.token).c_str()));
    curl_easy_setopt(handle, CURLOPT_HTTPHEADER, headers.get());
  }
  return headers;
}

std::string HttpProblem(long status, const std::string& url, const std::string& body) {
  std::string hint;
  if (status == 401 || status == 403) {
    hint = ": the repository is private or gated; accept its terms on the hub and set HF_TOKEN";
  } else if (status == 404) {
    hint = ": repository, revision or file not found";
  }
  std::string text = "HTTP " + std::to_string(status) + " from " + url + hint;
  if (!body.empty()) text += " (server said: " + body.substr(0, 200) + ")";
  return text;
}

struct TextSink {
  std::string text;
  bool too_long = false;
};

size_t WriteText(char* data, size_t size, size_t count, void* user) {
  auto* sink = static_cast<TextSink*>(user);
  const size_t bytes = size * count;
  if (sink->text.size() + bytes > kMaxListingBytes) {
    sink->too_long = true;
    return 0;
  }
  sink->text.append(data, bytes);
  return bytes;
}

nlohmann::json GetJson(const std::string& url, const FetchOptions& options) {
  CurlHandle handle(curl_easy_init());
  if (!handle) throw Error("libcurl: cannot create a handle");
  HeaderList headers = CommonSetup(handle.get(), options);
  TextSink sink;
  curl_easy_setopt(handle.get(), CURLOPT_URL, url.c_str());
  curl_easy_setopt(handle.get(), CURLOPT_WRITEFUNCTION, &WriteText);
  curl_easy_setopt(handle.get(), CURLOPT_WRITEDATA, &sink);
  curl_easy_setopt(handle.get(), CURLOPT_TIMEOUT, std::max(options.stall_timeout_s, 1L) * 4);
  const CURLcode code = curl_easy_perform(handle.get());
  if (sink.too_long) throw Error(url + ": the listing is larger than 64 MiB; is this a hub endpoint?");
  if (code != CURLE_OK) throw Error(url + ": " + curl_easy_strerror(code));
  long status = 0;
  curl_easy_getinfo(handle.get(), CURLINFO_RESPONSE_CODE, &status);
  if (status != 200) throw Error(HttpProblem(status, url, sink.text));
  try {
    return nlohmann::json::parse(sink.text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(url + ": the listing is not JSON (" + e.what() + ")");
  }
}

std::vector<HubFile> ParseListing(const nlohmann::json& info, const std::string& url) {
  if (!info.is_object() || !info.contains("siblings") || !info["siblings"].is_array()) {
    throw Error(url + ": the listing has no 'siblings' array");
  }
  std::vector<HubFile> files;
  for (const auto& entry : info["siblings"]) {
    if (!entry.is_object() || !entry.contains("rfilename") || !entry["rfilename"].is_string()) {
      throw Error(url + ": a sibling without 'rfilename'");
    }
    HubFile file;
    file.path = entry["rfilename"].get<std::string>();
    const nlohmann::json* lfs = entry.contains("lfs") && entry["lfs"].is_object() ? &entry["lfs"] : nullptr;
    const nlohmann::json* size = nullptr;
    if (lfs && lfs->contains("size")) size = &(*lfs)["size"];
    if (!size && entry.contains("size")) size = &entry["size"];
    if (!size || !size->is_number_unsigned()) {
      throw Error(url + ": no size for '" + file.path + "' in the listing (the endpoint must answer ?blobs=true)");
    }
    file.size = size->get<uint64_t>();
    if (lfs) {
      for (const char* key : {"sha256", "oid"}) {
        if (lfs->contains(key) && (*lfs)[key].is_string()) {
          file.sha256 = Lower((*lfs)[key].get<std::string>());
          break;
        }
      }
    }
    if (entry.contains("blobId") && entry["blobId"].is_string())
      file.git_sha1 = Lower(entry["blobId"].get<std::string>());
    files.push_back(std::move(file));
  }
  return files;
}

// One file's transfer into `<target>.part`, resumable.
struct Transfer {
  CURL* handle = nullptr;
  std::FILE* part = nullptr;
  uint64_t start = 0;     // bytes already in the part file when the request went out
  uint64_t written = 0;   // bytes appended by this request
  uint64_t expected = 0;  // the listed size
  bool decided = false;   // the response status has been looked at
  long status = 0;
  bool overflow = false;
  bool write_failed = false;
  std::string error_body;
  // Progress over the whole fetch.
  const FetchOptions* options = nullptr;
  std::string stage;
  uint64_t bytes_before = 0, bytes_total = 1;
  std::chrono::steady_clock::time_point last_report{};
};

size_t WritePart(char* data, size_t size, size_t count, void* user) {
  auto* t = static_cast<Transfer*>(user);
  const size_t bytes = size * count;
  if (!t->decided) {
    t->decided = true;
    curl_easy_getinfo(t->handle, CURLINFO_RESPONSE_CODE, &t->status);
    if (t->status == 200 && t->start > 0) {
      // The server ignored the Range request: start the file over.
      if (ftruncate(fileno(t->part), 0) != 0) {
        t->write_failed = true;
        return 0;
      }
      std::fseek(t->part, 0, SEEK_SET);
      t->start = 0;
    }
  }
  if (t->status != 200 && t->status != 206) {
    if (t->error_body.size() < kMaxErrorBodyBytes) t->error_body.append(data, std::min(bytes, kMaxErrorBodyBytes));
    return bytes;
  }
  if (t->start + t->written + bytes > t->expected) {
    t->overflow = true;  // never let a lying server fill the disk
    return 0;
  }
  if (std::fwrite(data, 1, bytes, t->part) != bytes) {
    t->write_failed = true;
    return 0;
  }
  t->written += bytes;
  return bytes;
}

int TransferProgress(void* user, curl_off_t, curl_off_t, curl_off_t, curl_off_t) {
  auto* t = static_cast<Transfer*>(user);
  if (!t->options->progress) return 0;
  const auto now = std::chrono::steady_clock::now();
  if (now - t->last_report < std::chrono::milliseconds(100)) return 0;
  t->last_report = now;
  const double done = static_cast<double>(t->bytes_before + t->start + t->written);
  ReportProgress(t->options->progress, t->stage, std::min(1.0, done / static_cast<double>(t->bytes_total)));
  return 0;
}

bool Retryable(CURLcode code) {
  switch (code) {
    case CURLE_PARTIAL_FILE:
    case CURLE_RECV_ERROR:
    case CURLE_SEND_ERROR:
    case CURLE_OPERATION_TIMEDOUT:
    case CURLE_COULDNT_CONNECT:
    case CURLE_GOT_NOTHING:
    case CURLE_SSL_CONNECT_ERROR:
    case CURLE_HTTP2:
    case CURLE_HTTP2_STREAM:
      return true;
    default:
      return false;
  }
}

uint64_t FileSizeOr0(const fs::path& path) {
  std::error_code error;
  const auto size = fs::file_size(path, error);
  return error ? 0 : static_cast<uint64_t>(size);
}

// Checks a complete file against the listing; "" when it matches, else the problem.
std::string VerifyProblem(const fs::path& path, const HubFile& file) {
  const uint64_t size = FileSizeOr0(path);
  if (size != file.size) {
    return "size is " + std::to_string(size) + " bytes but the hub lists " + std::to_string(file.size);
  }
  if (!file.sha256.empty()) {
    const std::string got = Sha256OfFile(path);
    if (got != file.sha256) return "sha256 is " + got + " but the hub lists " + file.sha256;
  } else if (!file.git_sha1.empty()) {
    const std::string got = GitBlobSha1OfFile(path);
    if (got != file.git_sha1) return "git blob id is " + got + " but the hub lists " + file.git_sha1;
  }
  return "";
}

void DownloadFile(const std::string& url, const fs::path& target, const HubFile& file, const FetchOptions& options,
                  uint64_t bytes_before, uint64_t bytes_total, uint64_t& downloaded) {
  fs::create_directories(target.parent_path());
  const fs::path part = target.string() + ".part";
  if (FileSizeOr0(part) > file.size) fs::remove(part);  // cannot be a prefix of the file
  for (int attempt = 0;; ++attempt) {
    const uint64_t have = FileSizeOr0(part);
    if (have == file.size && fs::exists(part)) break;  // complete (maybe from an earlier run): verify below
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> out(std::fopen(part.c_str(), "ab"), &std::fclose);
    if (!out) throw FileError(part.string(), "cannot open for writing");
    CurlHandle handle(curl_easy_init());
    if (!handle) throw Error("libcurl: cannot create a handle");
    HeaderList headers = CommonSetup(handle.get(), options);
    Transfer t;
    t.handle = handle.get();
    t.part = out.get();
    t.start = have;
    t.expected = file.size;
    t.options = &options;
    t.stage = "fetch " + file.path;
    t.bytes_before = bytes_before;
    t.bytes_total = std::max<uint64_t>(bytes_total, 1);
    curl_easy_setopt(handle.get(), CURLOPT_URL, url.c_str());
    curl_easy_setopt(handle.get(), CURLOPT_WRITEFUNCTION, &WritePart);
    curl_easy_setopt(handle.get(), CURLOPT_WRITEDATA, &t);
    curl_easy_setopt(handle.get(), CURLOPT_NOPROGRESS, 0L);
    curl_easy_setopt(handle.get(), CURLOPT_XFERINFOFUNCTION, &TransferProgress);
    curl_easy_setopt(handle.get(), CURLOPT_XFERINFODATA, &t);
    // A plain Range header rather than CURLOPT_RESUME_FROM: a server that ignores it and answers 200
    // gets the file started over (WritePart), instead of the transfer failing.
    const std::string range = std::to_string(have) + "-";
    if (have > 0) curl_easy_setopt(handle.get(), CURLOPT_RANGE, range.c_str());
    const CURLcode code = curl_easy_perform(handle.get());
    downloaded += t.written;
    if (std::fflush(out.get()) != 0) t.write_failed = true;
    out.reset();
    if (t.overflow) {
      fs::remove(part);
      throw FileError(target.string(), "the server sent more than the " + std::to_string(file.size) +
                                           " bytes the hub lists for " + url + " (removed)");
    }
    if (t.write_failed) throw FileError(part.string(), "cannot write (disk full?)");
    long status = t.status;
    if (!t.decided) curl_easy_getinfo(handle.get(), CURLINFO_RESPONSE_CODE, &status);
    std::string problem;
    bool retry = false;
    if (code != CURLE_OK) {
      problem = std::string(curl_easy_strerror(code));
      retry = Retryable(code);
    } else if (status == 416 && have > 0) {
      fs::remove(part);  // the server refuses our range: the part cannot be a prefix of its file
      problem = "the server refused to resume at byte " + std::to_string(have);
      retry = true;
    } else if (status != 200 && status != 206) {
      problem = HttpProblem(status, url, t.error_body);
      retry = status == 429 || status >= 500;
    } else if (FileSizeOr0(part) < file.size) {
      problem = "the transfer ended after " + std::to_string(FileSizeOr0(part)) + " of " + std::to_string(file.size) +
                " bytes";
      retry = true;
    } else {
      break;
    }
    if (!retry || attempt >= options.retries) {
      throw Error(url + ": " + problem + (fs::exists(part) ? " (partial file kept; run again to resume)" : ""));
    }
    const double delay_s = options.retry_delay_s * std::pow(2.0, attempt);
    Log(LogLevel::kWarning, "model fetch: ", file.path, ": ", problem, "; retrying in ", delay_s, " s from byte ",
        FileSizeOr0(part));
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  }
  const std::string problem = VerifyProblem(part, file);
  if (!problem.empty()) {
    fs::remove(part);
    throw FileError(target.string(), problem + ": the download is corrupt and was removed; run again");
  }
  fs::rename(part, target);
}

fs::path HomeCacheRoot() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg && *xdg && fs::path(xdg).is_absolute()) return xdg;
  const char* home = std::getenv("HOME");
  Require(home && *home, "model fetch: neither XDG_CACHE_HOME nor HOME is set; give a target directory");
  return fs::path(home) / ".cache";
}

std::string RefFileName(const std::string& revision) { return EscapeSegment(revision); }

}  // namespace

FetchOptions FetchOptions::FromEnvironment() {
  FetchOptions options;
  if (const char* endpoint = std::getenv("HF_ENDPOINT"); endpoint && *endpoint) options.endpoint = endpoint;
  if (const char* token = std::getenv("HF_TOKEN"); token && *token) options.token = token;
  return options;
}

void FetchOptions::Check() const {
  Require(endpoint.rfind("http://", 0) == 0 || endpoint.rfind("https://", 0) == 0,
          "model fetch: the endpoint must be an http:// or https:// URL, got '" + endpoint + "'");
  Require(!revision.empty() && revision.find("..") == std::string::npos,
          "model fetch: bad revision '" + revision + "'");
  Require(retries >= 0 && retries <= 100, "model fetch: retries must be in [0, 100]");
  Require(retry_delay_s >= 0 && retry_delay_s <= 600, "model fetch: retry delay must be in [0, 600] s");
  Require(connect_timeout_s > 0 && stall_timeout_s > 0, "model fetch: timeouts must be positive");
}

fs::path ModelCacheDir() { return HomeCacheRoot() / "openplace" / "models"; }

std::string Sha256OfFile(const fs::path& path) { return DigestOfFile(path, EVP_sha256(), ""); }

std::string GitBlobSha1OfFile(const fs::path& path) {
  std::error_code error;
  const auto size = fs::file_size(path, error);
  if (error) throw FileError(path.string(), "cannot read its size");
  std::string header = "blob " + std::to_string(size);
  header.push_back('\0');
  return DigestOfFile(path, EVP_sha1(), header);
}

std::vector<HubFile> SelectFiles(const std::vector<HubFile>& listing, const std::vector<std::string>& include) {
  std::vector<HubFile> chosen;
  auto matches = [](const std::string& pattern, const std::string& name) {
    return fnmatch(pattern.c_str(), name.c_str(), 0) == 0;
  };
  if (!include.empty()) {
    for (const HubFile& file : listing) {
      if (std::any_of(include.begin(), include.end(), [&](const std::string& p) { return matches(p, file.path); })) {
        chosen.push_back(file);
      }
    }
    return chosen;
  }
  auto has = [&](const std::string& name) {
    return std::any_of(listing.begin(), listing.end(), [&](const HubFile& f) { return f.path == name; });
  };
  std::string weights = "*.safetensors";
  if (has("model.safetensors")) {
    weights = "model.safetensors";
  } else if (has("model.safetensors.index.json")) {
    weights = "model-*-of-*.safetensors";
  }
  for (const HubFile& file : listing) {
    const bool top_level = file.path.find('/') == std::string::npos;
    if (!top_level) continue;
    if (matches("*.json", file.path) || file.path == "merges.txt" || file.path == "vocab.txt" ||
        matches(weights, file.path)) {
      chosen.push_back(file);
    }
  }
  return chosen;
}

FetchResult FetchModel(const std::string& repo_id, const FetchOptions& options) {
  options.Check();
  CheckRepoId(repo_id);
  EnsureCurlInitialised();
  std::string endpoint = options.endpoint;
  while (!endpoint.empty() && endpoint.back() == '/') endpoint.pop_back();

  const std::string info_url =
      endpoint + "/api/models/" + repo_id + "/revision/" + EscapeSegment(options.revision) + "?blobs=true";
  const nlohmann::json info = GetJson(info_url, options);
  FetchResult result;
  result.commit = info.contains("sha") && info["sha"].is_string() ? info["sha"].get<std::string>() : "";
  if (result.commit.empty() && IsCommitHash(options.revision)) result.commit = options.revision;
  Require(IsCommitHash(result.commit),
          info_url + ": the listing names no commit ('sha') for revision '" + options.revision + "'");
  const std::vector<HubFile> listing = ParseListing(info, info_url);
  result.files = SelectFiles(listing, options.include);
  const bool has_weights = std::any_of(result.files.begin(), result.files.end(), [](const HubFile& f) {
    return f.path.size() > 12 && f.path.compare(f.path.size() - 12, 12, ".safetensors") == 0;
  });
  if (options.include.empty() && !has_weights) {
    std::string names;
    for (const HubFile& f : listing) names += (names.empty() ? "" : ", ") + f.path;
    throw Error(repo_id + "@" + options.revision + " has no .safetensors weights (files: " + names +
                "); convert a PyTorch checkpoint with tools/convert_checkpoint.py");
  }
  Require(!result.files.empty(), repo_id + ": no file of the repository matches the include patterns");
  for (const HubFile& file : result.files) {
    Require(IsSafeRelativePath(file.path), info_url + ": refusing the unsafe file name '" + file.path + "'");
  }

  const fs::path cache_root = options.cache_dir.empty() ? ModelCacheDir() : options.cache_dir;
  const fs::path repo_cache = cache_root / CacheName(repo_id);
  result.dir = options.dir.empty() ? repo_cache / "snapshots" / result.commit : options.dir;
  fs::create_directories(result.dir);

  uint64_t total = 0;
  for (const HubFile& file : result.files) total += file.size;
  uint64_t done = 0;
  Log(LogLevel::kInfo, "model fetch: ", repo_id, "@", result.commit.substr(0, 12), ": ", result.files.size(),
      " files, ", total / 1e6, " MB into ", result.dir.string());
  for (const HubFile& file : result.files) {
    const fs::path target = result.dir / file.path;
    if (fs::exists(target)) {
      const std::string problem = VerifyProblem(target, file);
      if (problem.empty()) {
        ++result.files_reused;
        done += file.size;
        continue;
      }
      Log(LogLevel::kWarning, "model fetch: ", target.string(), ": ", problem, "; downloading it again");
      fs::remove(target);
    }
    const std::string url = endpoint + "/" + repo_id + "/resolve/" + result.commit + "/" + EscapePath(file.path);
    DownloadFile(url, target, file, options, done, total, result.bytes_downloaded);
    done += file.size;
  }
  ReportProgress(options.progress, "fetch", 1.0);

  nlohmann::ordered_json manifest;
  manifest["repo_id"] = repo_id;
  manifest["revision"] = options.revision;
  manifest["commit"] = result.commit;
  manifest["endpoint"] = endpoint;
  manifest["files"] = nlohmann::json::array();
  for (const HubFile& file : result.files) {
    manifest["files"].push_back(
        {{"path", file.path}, {"size", file.size}, {"sha256", file.sha256}, {"git_sha1", file.git_sha1}});
  }
  WriteFileAtomically(result.dir / kManifestName, manifest.dump(2) + "\n");
  if (options.dir.empty()) {
    fs::create_directories(repo_cache / "refs");
    WriteFileAtomically(repo_cache / "refs" / RefFileName(options.revision), result.commit + "\n");
  }
  return result;
}

std::optional<fs::path> FindCachedModel(const std::string& repo_id, const std::string& revision,
                                        const fs::path& cache_dir) {
  CheckRepoId(repo_id);
  const fs::path repo_cache = (cache_dir.empty() ? ModelCacheDir() : cache_dir) / CacheName(repo_id);
  std::string commit = revision;
  const fs::path ref = repo_cache / "refs" / RefFileName(revision);
  if (fs::exists(ref)) {
    commit = ReadFileToString(ref, 1024);
    while (!commit.empty() && std::isspace(static_cast<unsigned char>(commit.back()))) commit.pop_back();
  }
  if (!IsCommitHash(commit)) return std::nullopt;
  const fs::path dir = repo_cache / "snapshots" / commit;
  if (!fs::exists(dir / kManifestName)) return std::nullopt;
  return dir;
}

}  // namespace openplace
