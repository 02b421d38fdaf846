// FetchModel against a local hub (fake_hub.h) that serves the tiny fixture
// model and misbehaves on request.
#include "openplace/hub/model_hub.h"

#include <gtest/gtest.h>

#include "openplace/hub/fake_hub.h"

#include "openplace/testing/test_util.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;
using testing_util::FakeHub;
using testing_util::HubRequest;
using testing_util::kCommit;
using testing_util::kRepo;

FetchOptions LocalOptions(const FakeHub& hub, const fs::path& dir) {
  FetchOptions options;
  options.endpoint = hub.endpoint();
  options.dir = dir;
  options.retries = 0;
  options.retry_delay_s = 0;
  options.stall_timeout_s = 10;
  return options;
}

void ExpectSameFiles(const FakeHub& hub, const fs::path& dir) {
  for (const auto& [name, bytes] : hub.files()) {
    ASSERT_TRUE(fs::exists(dir / name)) << name;
    EXPECT_EQ(ReadFileToString(dir / name), bytes) << name;
    EXPECT_FALSE(fs::exists(dir / (name + ".part"))) << name;
  }
}

std::string ExpectThrows(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error";
  return "";
}

TEST(Digest, KnownAnswers) {
  const fs::path dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "abc", "abc");
  testing_util::WriteBytes(dir / "empty", "");
  testing_util::WriteBytes(dir / "hello", "hello world\n");
  // FIPS 180-2 test vector, and `git hash-object` of the same files.
  EXPECT_EQ(Sha256OfFile(dir / "abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(GitBlobSha1OfFile(dir / "empty"), "e69de29bb2d1d6434b8b29ae775ad8c2e48c5391");
  EXPECT_EQ(GitBlobSha1OfFile(dir / "hello"), "3b18e512dba79e4c8300dd08aeb37f8e728b8dad");
}

TEST(SelectFiles, DefaultTakesConfigTokenizerAndOneWeightSet) {
  auto names = [](const std::vector<HubFile>& files) {
    std::vector<std::string> out;
    for (const HubFile& f : files) out.push_back(f.path);
    return out;
  };
  const std::vector<HubFile> single = {{"config.json"},       {"vocab.json"},        {"merges.txt"},
                                       {"model.safetensors"}, {"pytorch_model.bin"}, {"open_clip_model.safetensors"},
                                       {"README.md"},         {"onnx/model.json"}};
  EXPECT_EQ(names(SelectFiles(single, {})),
            (std::vector<std::string>{"config.json", "vocab.json", "merges.txt", "model.safetensors"}));
  const std::vector<HubFile> sharded = {{"config.json"},
                                        {"model.safetensors.index.json"},
                                        {"model-00001-of-00002.safetensors"},
                                        {"model-00002-of-00002.safetensors"},
                                        {"other.safetensors"}};
  EXPECT_EQ(names(SelectFiles(sharded, {})),
            (std::vector<std::string>{"config.json", "model.safetensors.index.json", "model-00001-of-00002.safetensors",
                                      "model-00002-of-00002.safetensors"}));
  EXPECT_EQ(names(SelectFiles(single, {"*.bin", "README.*"})),
            (std::vector<std::string>{"pytorch_model.bin", "README.md"}));
}

TEST(FetchModel, DownloadsVerifiesAndReuses) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  std::vector<double> fractions;
  FetchOptions options = LocalOptions(hub, dir);
  options.progress = [&](std::string_view, double f) { fractions.push_back(f); };
  const FetchResult result = FetchModel(kRepo, options);
  EXPECT_EQ(result.commit, kCommit);
  EXPECT_EQ(result.files.size(), hub.files().size());
  ExpectSameFiles(hub, dir);
  EXPECT_TRUE(fs::exists(dir / ".openplace-fetch.json"));
  uint64_t total = 0;
  for (const auto& [name, bytes] : hub.files()) total += bytes.size();
  EXPECT_EQ(result.bytes_downloaded, total);
  ASSERT_FALSE(fractions.empty());
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  // The weights went through the redirect; every file was asked for at the resolved commit.
  int cdn = 0;
  for (const HubRequest& r : hub.requests()) cdn += r.path.starts_with("/cdn/");
  EXPECT_EQ(cdn, 1);

  // A second fetch finds every file in place and downloads nothing.
  const size_t before = hub.requests().size();
  const FetchResult again = FetchModel(kRepo, options);
  EXPECT_EQ(again.files_reused, static_cast<int>(hub.files().size()));
  EXPECT_EQ(again.bytes_downloaded, 0u);
  EXPECT_EQ(hub.requests().size(), before + 1);  // only the listing
}

TEST(FetchModel, ResumesAnInterruptedDownloadInTheNextRun) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  hub.cut_transfers = 1;
  const std::string message = ExpectThrows([&] { FetchModel(kRepo, LocalOptions(hub, dir)); });
  EXPECT_NE(message.find("run again to resume"), std::string::npos) << message;
  const fs::path part = dir / "model.safetensors.part";
  ASSERT_TRUE(fs::exists(part));
  const size_t full = hub.files().at("model.safetensors").size();
  const uint64_t kept = fs::file_size(part);
  EXPECT_EQ(kept, full / 2);
  EXPECT_FALSE(fs::exists(dir / "model.safetensors"));
  EXPECT_FALSE(fs::exists(dir / ".openplace-fetch.json"));

  uint64_t missing = 0;  // files the first run did not reach, after the cut
  for (const auto& [name, bytes] : hub.files())
    missing += fs::exists(dir / name) || name == "model.safetensors" ? 0 : bytes.size();
  const FetchResult result = FetchModel(kRepo, LocalOptions(hub, dir));
  ExpectSameFiles(hub, dir);
  const std::vector<HubRequest> requests = hub.requests();
  std::vector<std::string> ranges;
  for (const HubRequest& r : requests) {
    if (r.path == "/cdn/model.safetensors") ranges.push_back(r.range);
  }
  EXPECT_EQ(ranges, (std::vector<std::string>{"", "bytes=" + std::to_string(kept) + "-"}));
  EXPECT_EQ(result.bytes_downloaded, full - kept + missing);  // the files of the first run were reused
}

TEST(FetchModel, RetriesABrokenTransferWithinOneRun) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  hub.cut_transfers = 2;
  FetchOptions options = LocalOptions(hub, dir);
  options.retries = 2;
  FetchModel(kRepo, options);
  ExpectSameFiles(hub, dir);
  std::vector<std::string> ranges;
  for (const HubRequest& r : hub.requests()) {
    if (r.path == "/cdn/model.safetensors") ranges.push_back(r.range);
  }
  const size_t half = hub.files().at("model.safetensors").size() / 2;
  // First request whole, the second resumes at half and is cut again (at half), the third resumes there.
  ASSERT_EQ(ranges.size(), 3u);
  EXPECT_EQ(ranges[0], "");
  EXPECT_EQ(ranges[1], "bytes=" + std::to_string(half) + "-");
  EXPECT_EQ(ranges[2], "bytes=" + std::to_string(half) + "-");
}

TEST(FetchModel, StartsOverWhenTheServerIgnoresRange) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  fs::create_directories(dir);
  testing_util::WriteBytes(dir / "model.safetensors.part", "garbage that is not a prefix");
  hub.ignore_range = true;
  FetchModel(kRepo, LocalOptions(hub, dir));
  ExpectSameFiles(hub, dir);
}

TEST(FetchModel, RejectsACorruptedFile) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  hub.corrupt = true;
  const std::string message = ExpectThrows([&] { FetchModel(kRepo, LocalOptions(hub, dir)); });
  EXPECT_NE(message.find("model.safetensors"), std::string::npos) << message;
  EXPECT_NE(message.find("sha256"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "model.safetensors"));
  EXPECT_FALSE(fs::exists(dir / "model.safetensors.part"));
  EXPECT_FALSE(fs::exists(dir / ".openplace-fetch.json"));
  // A healthy server afterwards gives the right file.
  hub.corrupt = false;
  FetchModel(kRepo, LocalOptions(hub, dir));
  ExpectSameFiles(hub, dir);
}

TEST(FetchModel, StopsAServerThatSendsMoreThanListed) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  hub.listed_size_shortfall = 100;
  const std::string message = ExpectThrows([&] { FetchModel(kRepo, LocalOptions(hub, dir)); });
  EXPECT_NE(message.find("more than"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "model.safetensors.part"));
}

TEST(FetchModel, TokenAndHttpErrors) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  hub.required_token = "secret";
  std::string message = ExpectThrows([&] { FetchModel(kRepo, LocalOptions(hub, dir)); });
  EXPECT_NE(message.find("401"), std::string::npos) << message;
  EXPECT_NE(message.find("HF_TOKEN"), std::string::npos) << message;
  FetchOptions options = LocalOptions(hub, dir);
  options.token = "secret";
  const size_t first = hub.requests().size();
  FetchModel(kRepo, options);
  ExpectSameFiles(hub, dir);
  const std::vector<HubRequest> requests = hub.requests();
  for (size_t i = first; i < requests.size(); ++i) {
    if (!requests[i].path.starts_with("/cdn/")) {
      EXPECT_EQ(requests[i].authorization, "Bearer secret") << requests[i].path;
    }
  }

  message = ExpectThrows([&] { FetchModel("tiny-org/no-such-model", options); });
  EXPECT_NE(message.find("404"), std::string::npos) << message;
  EXPECT_NE(message.find("not found"), std::string::npos) << message;
  message = ExpectThrows([&] { FetchModel("../etc", options); });
  EXPECT_NE(message.find("not a hub repository id"), std::string::npos) << message;
}

TEST(FetchModel, RefusesFileNamesThatLeaveTheDirectory) {
  FakeHub hub;
  const fs::path dir = testing_util::ScratchDir() / "model";
  hub.extra_names = {"../escape.json"};
  FetchOptions options = LocalOptions(hub, dir);
  options.include = {"*"};
  const std::string message = ExpectThrows([&] { FetchModel(kRepo, options); });
  EXPECT_NE(message.find("unsafe file name"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir.parent_path() / "escape.json"));
}

TEST(FetchModel, NothingListensGivesAClearError) {
  FetchOptions options;
  options.endpoint = "http://127.0.0.1:1";  // port 1: connection refused
  options.dir = testing_util::ScratchDir() / "model";
  options.retries = 0;
  const std::string message = ExpectThrows([&] { FetchModel(kRepo, options); });
  EXPECT_NE(message.find("127.0.0.1:1"), std::string::npos) << message;
}

TEST(FetchModel, CacheLayoutAndLookup) {
  FakeHub hub;
  const fs::path cache = testing_util::ScratchDir() / "cache";
  FetchOptions options = LocalOptions(hub, "");
  options.cache_dir = cache;
  EXPECT_FALSE(FindCachedModel(kRepo, "main", cache).has_value());
  const FetchResult result = FetchModel(kRepo, options);
  EXPECT_EQ(result.dir, cache / "tiny-org--tiny-clip" / "snapshots" / kCommit);
  ExpectSameFiles(hub, result.dir);
  const auto found = FindCachedModel(kRepo, "main", cache);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(*found, result.dir);
  EXPECT_EQ(FindCachedModel(kRepo, kCommit, cache), result.dir);
  EXPECT_FALSE(FindCachedModel(kRepo, "v2", cache).has_value());
}

TEST(FetchOptions, ChecksAndEnvironment) {
  FetchOptions options;
  options.endpoint = "ftp://example.org";
  EXPECT_THROW(options.Check(), Error);
  options = FetchOptions();
  options.retries = -1;
  EXPECT_THROW(options.Check(), Error);
  setenv("HF_ENDPOINT", "http://127.0.0.1:9", 1);
  setenv("HF_TOKEN", "abc", 1);
  const FetchOptions env = FetchOptions::FromEnvironment();
  unsetenv("HF_ENDPOINT");
  unsetenv("HF_TOKEN");
  EXPECT_EQ(env.endpoint, "http://127.0.0.1:9");
  EXPECT_EQ(env.token, "abc");
  EXPECT_EQ(FetchOptions::FromEnvironment().endpoint, "https://huggingface.co");
}

}  // namespace
}  // namespace openplace
