#pragma once
// Test helper, not part of the library: a local Hugging Face hub. A
// cpp-httplib server on 127.0.0.1 serves the tiny fixture model of
// tests/data/clip/hf_quickgelu in the hub's URL layout (listing API, resolve
// URLs, a redirect to a "CDN" for the weights), and can break transfers,
// corrupt bytes, lie about sizes and demand a token.
#include <httplib.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "openplace/hub/model_hub.h"
#include "openplace/util/atomic_file.h"

namespace openplace::testing_util {

inline const std::filesystem::path kFixture =
    std::filesystem::path(OPENPLACE_SOURCE_DIR) / "tests/data/clip/hf_quickgelu";
inline const std::string kRepo = "tiny-org/tiny-clip";
inline const std::string kCommit = "0123456789abcdef0123456789abcdef01234567";

struct HubRequest {
  std::string path;
  std::string range;
  std::string authorization;
};

class FakeHub {
 public:
  FakeHub() {
    for (const auto& entry : std::filesystem::directory_iterator(kFixture)) {
      const std::string name = entry.path().filename().string();
      if (name.ends_with(".png") || name == "reference.json") continue;  // not part of a model repository
      files_[name] = ReadFileToString(entry.path());
    }
    server_.Get(R"(/api/models/([^/]+/[^/]+)/revision/([^/]+))", [this](const httplib::Request& req,
                                                                        httplib::Response& res) {
      Record(req);
      if (!Authorised(req, res)) return;
      if (req.matches[1] != kRepo) {
        res.status = 404;
        res.set_content("Repository not found", "text/plain");
        return;
      }
      std::lock_guard lock(mutex_);
      nlohmann::json siblings = nlohmann::json::array();
      for (const auto& [name, bytes] : files_) {
        const std::filesystem::path on_disk = kFixture / name;
        nlohmann::json entry = {{"rfilename", name}, {"blobId", GitBlobSha1OfFile(on_disk)}, {"size", bytes.size()}};
        if (name.ends_with(".safetensors")) {
          entry["lfs"] = {
              {"sha256", Sha256OfFile(on_disk)}, {"size", bytes.size() - listed_size_shortfall}, {"pointerSize", 134}};
        }
        siblings.push_back(entry);
      }
      for (const std::string& extra : extra_names) siblings.push_back({{"rfilename", extra}, {"size", 2}});
      res.set_content(nlohmann::json{{"id", kRepo}, {"sha", kCommit}, {"siblings", siblings}}.dump(),
                      "application/json");
    });
    // Weights are redirected to a content-addressed "CDN" path, as the hub does.
    server_.Get(R"(/([^/]+/[^/]+)/resolve/([^/]+)/(.+))", [this](const httplib::Request& req, httplib::Response& res) {
      Record(req);
      if (!Authorised(req, res)) return;
      const std::string name = req.matches[3];
      if (req.matches[1] != kRepo || req.matches[2] != kCommit || !files_.count(name)) {
        res.status = 404;
        return;
      }
      if (name.ends_with(".safetensors")) {
        res.set_redirect("/cdn/" + name);
        return;
      }
      Serve(req, name, res);
    });
    server_.Get(R"(/cdn/(.+))", [this](const httplib::Request& req, httplib::Response& res) {
      Record(req);
      Serve(req, req.matches[1], res);
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    // The socket listens from bind_to_any_port on, so clients may connect before the accept loop runs.
  }
  ~FakeHub() {
    server_.stop();
    thread_.join();
  }

  std::string endpoint() const { return "http://127.0.0.1:" + std::to_string(port_); }
  const std::map<std::string, std::string>& files() const { return files_; }
  std::vector<HubRequest> requests() {
    std::lock_guard lock(mutex_);
    return requests_;
  }

  // Faults, set before a fetch.
  std::atomic<int> cut_transfers{0};      // that many weight transfers stop half way
  std::atomic<bool> corrupt{false};       // flip one byte of the weights
  std::atomic<bool> ignore_range{false};  // answer 200 with the whole file to Range requests
  size_t listed_size_shortfall = 0;       // list the weights this many bytes short
  std::string required_token;             // demand "Authorization: Bearer <token>"
  std::vector<std::string> extra_names;   // further (unsafe) names in the listing

 private:
  void Record(const httplib::Request& req) {
    std::lock_guard lock(mutex_);
    requests_.push_back({req.path, req.get_header_value("Range"), req.get_header_value("Authorization")});
  }
  bool Authorised(const httplib::Request& req, httplib::Response& res) {
    if (required_token.empty() || req.get_header_value("Authorization") == "Bearer " + required_token) return true;
    res.status = 401;
    res.set_content("Invalid credentials", "text/plain");
    return false;
  }
  void Serve(const httplib::Request& req, const std::string& name, httplib::Response& res) {
    auto content = std::make_shared<std::string>(files_.at(name));
    if (corrupt && name.ends_with(".safetensors")) (*content)[content->size() / 2] ^= 0x5a;
    const bool cut = name.ends_with(".safetensors") && cut_transfers.fetch_sub(1) > 0;
    if (ignore_range) {
      // A server without range support: httplib would otherwise apply the Range header itself.
      const_cast<httplib::Request&>(req).ranges.clear();
      res.set_content(*content, "application/octet-stream");
      return;
    }
    // httplib applies a Range header to a content provider itself (206, Content-Range, offset).
    res.set_content_provider(content->size(), "application/octet-stream",
                             [content, cut](size_t offset, size_t length, httplib::DataSink& sink) {
                               const size_t end =
                                   cut ? std::min(offset + length, content->size() / 2) : offset + length;
                               if (offset < end) sink.write(content->data() + offset, end - offset);
                               return !cut || end == offset + length;  // false drops the connection
                             });
  }

  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
  std::map<std::string, std::string> files_;
  std::mutex mutex_;
  std::vector<HubRequest> requests_;
};

}  // namespace openplace::testing_util
