#include "openplace/cli/terminal.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <utility>

namespace openplace::cli {

std::string InCliTerms(std::string message) {
  // The library names options as its structs do (the Python module's keyword
  // arguments); a command-line user sets them with flags.
  static const std::pair<const char*, const char*> kTerms[] = {
      {"use a larger cell size (maps.cell_m)", "use a larger --cell-size"},
      {"its resolution (resolution_m: metres per pixel)", "--resolution (metres per pixel)"},
      {"give the up axis to be sure", "pass --up to be sure"},
      {"the clip encoder needs a model (", "the clip encoder needs --model ("},
      {"give a target directory", "give --dir"},
      {"matches the include patterns", "matches the --include patterns"},
      {"check the truth files and", "check --truth and"},
  };
  for (const auto& [library, cli] : kTerms) {
    for (size_t at = message.find(library); at != std::string::npos; at = message.find(library, at + 1)) {
      message.replace(at, std::strlen(library), cli);
    }
  }
  return message;
}

std::string PrintableMessage(const std::string& message) {
  std::string in = InCliTerms(message);
  // nlohmann-json prefixes its messages with its own tag; the file and the
  // problem are what a user acts on.
  for (size_t at = in.find("[json.exception."); at != std::string::npos; at = in.find("[json.exception.", at)) {
    const size_t close = in.find("] ", at);
    if (close == std::string::npos) break;
    in.erase(at, close + 2 - at);
  }
  std::string out;
  char hex[8];
  size_t i = 0;
  while (i < in.size() && out.size() < 1000) {
    const auto c = static_cast<unsigned char>(in[i]);
    // The length of a valid UTF-8 sequence starting here, or 0.
    size_t length = 0;
    if (c >= 0x20 && c < 0x7F) {
      length = 1;
    } else if (c >= 0xC2 && c <= 0xF4) {
      const size_t want = c < 0xE0 ? 2 : c < 0xF0 ? 3 : 4;
      length = want;
      for (size_t k = 1; k < want; ++k) {
        if (i + k >= in.size() || (static_cast<unsigned char>(in[i + k]) & 0xC0) != 0x80) length = 0;
      }
      // Overlong 3- and 4-byte forms, surrogates and code points past U+10FFFF.
      if (length == 3) {
        const auto d = static_cast<unsigned char>(in[i + 1]);
        if ((c == 0xE0 && d < 0xA0) || (c == 0xED && d >= 0xA0)) length = 0;
      } else if (length == 4) {
        const auto d = static_cast<unsigned char>(in[i + 1]);
        if ((c == 0xF0 && d < 0x90) || (c == 0xF4 && d >= 0x90)) length = 0;
      }
    }
    if (length == 0) {
      std::snprintf(hex, sizeof hex, "\\x%02X", c);
      out += hex;
      ++i;
    } else {
      out.append(in, i, length);
      i += length;
    }
  }
  if (i < in.size()) out += "...";
  return out;
}

namespace {
std::atomic<int> g_quiet_scopes{0};  // live QuietInfoLogs(true)
}  // namespace

QuietInfoLogs::QuietInfoLogs(bool quiet) : quiet_(quiet) {
  if (quiet_) g_quiet_scopes.fetch_add(1);
}

QuietInfoLogs::~QuietInfoLogs() {
  if (quiet_) g_quiet_scopes.fetch_sub(1);
}

void InstallLogSink(const GlobalFlags& flags) {
  const bool quiet = flags.quiet, verbose = flags.verbose;
  SetLogSink([quiet, verbose](LogLevel level, std::string_view message) {
    if (level == LogLevel::kDebug && !verbose) return;
    if (level == LogLevel::kInfo && (quiet || g_quiet_scopes.load() > 0)) return;
    const char* prefix = level == LogLevel::kWarning ? "warning: " : level == LogLevel::kError ? "error: " : "";
    const std::string printable = PrintableMessage(std::string(message));
    std::fprintf(stderr, "openplace: %s%s\n", prefix, printable.c_str());
  });
}

namespace {
// Written by the signal handlers, read by other threads (the server's
// watcher, progress callbacks on workers): lock-free atomics, which are both
// async-signal-safe and race-free (a volatile sig_atomic_t is only the first).
static_assert(std::atomic<int>::is_always_lock_free);
std::atomic<int> g_signal{0};

extern "C" void OnInterrupt(int signal) { g_signal.store(signal); }
}  // namespace

void InstallInterruptHandler() {
  struct sigaction action {};
  action.sa_handler = OnInterrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;  // the second signal takes the default action
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int InterruptSignal() { return g_signal.load(); }

namespace {
std::atomic<int> g_hangup{0};

extern "C" void OnHangup(int) { g_hangup.store(1); }
}  // namespace

void InstallHangupHandler() {
  struct sigaction action {};
  action.sa_handler = OnHangup;
  sigemptyset(&action.sa_mask);
  sigaction(SIGHUP, &action, nullptr);
}

bool TakeHangup() { return g_hangup.exchange(0) != 0; }

ProgressPrinter::ProgressPrinter(const GlobalFlags& flags) : enabled_(!flags.quiet && ::isatty(STDERR_FILENO)) {}

ProgressPrinter::~ProgressPrinter() { Finish(); }

ProgressCallback ProgressPrinter::Callback() {
  return [this](std::string_view stage, double fraction) {
    if (g_signal.load() != 0) throw InterruptedError();
    if (enabled_) Update(stage, fraction);
  };
}

void ProgressPrinter::Update(std::string_view stage, double fraction) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  const auto now = std::chrono::steady_clock::now();
  if (stage == last_stage_ && fraction < 1.0 && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  last_stage_ = std::string(stage);
  std::fprintf(stderr, "\r\033[K%.*s %3d%%", static_cast<int>(stage.size()), stage.data(),
               static_cast<int>(fraction * 100 + 0.5));
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressPrinter::Finish() {
  if (drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
  }
}

}  // namespace openplace::cli
