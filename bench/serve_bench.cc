// Load on `openplace serve` (issue 16), printed as a markdown table: the
// server runs in this process exactly as the CLI runs it (RunServe), on
// 127.0.0.1; C connections (one client thread each, keep-alive) POST
// /query for S seconds, with instructions drawn from a small repeated pool,
// all distinct texts over the pool's words, or all new sentences of 3 to 5
// words drawn from the whole instruction bank's vocabulary (words the server
// has not seen yet cost a walk over WordNet each). The peer is what a robot
// had before: one `openplace query` process per question, measured in the
// same run.
//   openplace_serve_bench MAPDIR [--connections 64] [--seconds 30] [--cli-runs 5] [--max-requests N] [--compute-slots
//   K] [--only repeated|distinct|new]
// Eigen (through commands.h) before httplib.h: glibc's <resolv.h>, which
// httplib includes, defines the macro _res, a parameter name in Eigen.
#include "openplace/cli/commands.h"
#include "openplace/detect/instructions.h"
#include "openplace/encode/lexical_encoder.h"

#include <httplib.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

using namespace openplace;
using Clock = std::chrono::steady_clock;

namespace {

struct LoadResult {
  size_t ok = 0, errors = 0;
  double seconds = 0;
  std::vector<double> latency_us;
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p * double(v.size())))];
}

enum class Workload { kRepeated, kDistinct, kNewSentences };

const char* WorkloadName(Workload w) {
  switch (w) {
    case Workload::kRepeated:
      return "repeated (8)";
    case Workload::kDistinct:
      return "all distinct";
    case Workload::kNewSentences:
      return "new sentences (bank words)";
  }
  return "";
}

// Every word of the bank's instructions, once (read on first use).
const std::vector<std::string>& BankWords() {
  static const std::vector<std::string> words = [] {
    std::vector<std::string> words;
    for (const auto& instruction : ReadInstructions(OPENPLACE_BANK_DIR)) {
      for (const auto& token : Tokenize(instruction.text)) {
        if (std::find(words.begin(), words.end(), token) == words.end()) words.push_back(token);
      }
    }
    return words;
  }();
  return words;
}

LoadResult Load(int port, int connections, double seconds, size_t max_requests, Workload workload, int pass) {
  const std::vector<std::string>& words = BankWords();
  static const std::vector<std::string> pool = {
      "I need to use the toilet", "time to sleep",    "I'm feeling hungry", "where can I wash my clothes",
      "I want to watch a movie",  "where is my desk", "I need a shower",    "where do we eat our meals"};
  std::atomic<size_t> sent{0}, ok{0}, errors{0}, serial{0};
  std::mutex mutex;
  LoadResult result;
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration<double>(seconds);
  std::vector<std::thread> threads;
  for (int c = 0; c < connections; ++c) {
    threads.emplace_back([&, c] {
      httplib::Client client("127.0.0.1", port);
      client.set_keep_alive(true);
      client.set_tcp_nodelay(true);
      client.set_read_timeout(30, 0);
      std::vector<double> mine;
      std::mt19937 rng(unsigned(c + 1000 * pass) + 1);
      for (size_t i = 0; Clock::now() < deadline && sent.fetch_add(1) < max_requests; ++i) {
        std::string instruction = pool[(c + i) % pool.size()];
        if (workload == Workload::kDistinct) {
          instruction = "where is room " + std::to_string(serial.fetch_add(1)) + " for " + instruction;
        } else if (workload == Workload::kNewSentences) {
          // A serial number keeps every text new; the encoder reads only words.
          instruction = std::to_string(serial.fetch_add(1));
          const int length = std::uniform_int_distribution<int>(3, 5)(rng);
          for (int w = 0; w < length; ++w) {
            instruction += ' ' + words[std::uniform_int_distribution<size_t>(0, words.size() - 1)(rng)];
          }
        }
        const std::string body = "{\"instruction\": \"" + instruction + "\"}";
        const auto t0 = Clock::now();
        const auto r = client.Post("/query", body, "application/json");
        const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
        if (r && r->status == 200) {
          ++ok;
          mine.push_back(us);
        } else {
          ++errors;
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      result.latency_us.insert(result.latency_us.end(), mine.begin(), mine.end());
    });
  }
  for (auto& t : threads) t.join();
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.ok = ok;
  result.errors = errors;
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(
        stderr,
        "usage: %s MAPDIR [--connections 64] [--seconds 30] [--cli-runs 5] [--max-requests N] [--compute-slots K] "
        "[--only repeated|distinct|new]\n",
        argv[0]);
    return 2;
  }
  const std::string map = argv[1];
  int connections = 64, cli_runs = 5;
  double seconds = 30;
  size_t max_requests = 10'000'000;
  int compute_slots = 0;  // the server's default (hardware threads); 64: every connection computes at once
  std::string only;       // "repeated", "distinct" or "new": one row
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--connections")
      connections = std::atoi(argv[i + 1]);
    else if (flag == "--seconds")
      seconds = std::atof(argv[i + 1]);
    else if (flag == "--cli-runs")
      cli_runs = std::atoi(argv[i + 1]);
    else if (flag == "--max-requests")
      max_requests = size_t(std::atoll(argv[i + 1]));
    else if (flag == "--compute-slots")
      compute_slots = std::atoi(argv[i + 1]);
    else if (flag == "--only")
      only = argv[i + 1];
  }
  cli::InstallInterruptHandler();
  cli::InstallLogSink({true, false});  // quiet: no access log lines
  cli::ServeCommandOptions options;
  options.maps = {map};
  options.serve.port = 0;
  options.serve.compute_slots = compute_slots;
  int port = 0;
  std::mutex mutex;
  std::condition_variable ready;
  std::thread server([&] {
    try {
      cli::RunServe(options, {true, false}, std::cout, [&](int p) {
        std::lock_guard<std::mutex> lock(mutex);
        port = p;
        ready.notify_all();
      });
    } catch (const std::exception& e) {
      std::fprintf(stderr, "serve: %s\n", e.what());
      std::exit(1);
    }
  });
  {
    std::unique_lock<std::mutex> lock(mutex);
    ready.wait(lock, [&] { return port != 0; });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::printf("server: %s on 127.0.0.1:%d, %u hardware threads; %d connections, %.0f s per row\n\n", map.c_str(), port,
              std::thread::hardware_concurrency(), connections, seconds);
  std::printf("new sentences: 3 to 5 of the instruction bank's %zu words\n\n", BankWords().size());
  std::printf("| instructions | queries | errors | queries/s | p50 ms | p99 ms |\n|---|---|---|---|---|---|\n");
  // The new sentences run twice: first with the bank's words new to the
  // server (each lemma is walked once), then again with other sentences of
  // the same words.
  const std::vector<std::tuple<Workload, const char*, int>> rows = {{Workload::kRepeated, "repeated", 0},
                                                                    {Workload::kDistinct, "distinct", 0},
                                                                    {Workload::kNewSentences, "new", 0},
                                                                    {Workload::kNewSentences, "new", 1}};
  for (const auto& [workload, name, pass] : rows) {
    if (!only.empty() && only != name) continue;
    const LoadResult r = Load(port, connections, seconds, max_requests, workload, pass);
    std::printf("| %s%s | %zu | %zu | %.0f | %.2f | %.2f |\n", WorkloadName(workload),
                workload != Workload::kNewSentences ? ""
                : pass == 0                         ? ", words new to the server"
                                                    : ", words seen",
                r.ok, r.errors, double(r.ok) / r.seconds, Percentile(r.latency_us, 0.5) / 1000,
                Percentile(r.latency_us, 0.99) / 1000);
    std::fflush(stdout);
  }
  ::raise(SIGINT);  // RunServe's watcher stops the server
  server.join();

  // The peer: one process per query, as `openplace query MAPDIR "..." --json`.
  if (cli_runs > 0) {
    const std::string binary = std::string(OPENPLACE_BINARY);
    const auto t0 = Clock::now();
    for (int i = 0; i < cli_runs; ++i) {
      const std::string cmd = binary + " query --quiet --json " + map + " \"I need to use the toilet\" > /dev/null";
      if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "openplace query failed\n");
    }
    const double per = std::chrono::duration<double>(Clock::now() - t0).count() / cli_runs;
    std::printf("\npeer: `openplace query` per question %.3f s (%.1f queries/s, one at a time)\n", per, 1 / per);
  }
  return 0;
}
