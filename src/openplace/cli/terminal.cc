#include "openplace/cli/terminal.h"

#include <unistd.h>

#include <cstdio>
#include <mutex>

namespace openplace::cli {

void InstallLogSink(const GlobalFlags& flags) {
  const bool quiet = flags.quiet, verbose = flags.verbose;
  SetLogSink([quiet, verbose](LogLevel level, std::string_view message) {
    if (level == LogLevel::kDebug && !verbose) return;
    if (level == LogLevel::kInfo && quiet) return;
    const char* prefix = level == LogLevel::kWarning ? "warning: " : level == LogLevel::kError ? "error: " : "";
    std::fprintf(stderr, "openplace: %s%.*s\n", prefix, static_cast<int>(message.size()), message.data());
  });
}

ProgressPrinter::ProgressPrinter(const GlobalFlags& flags) : enabled_(!flags.quiet && ::isatty(STDERR_FILENO)) {}

ProgressPrinter::~ProgressPrinter() { Finish(); }

ProgressCallback ProgressPrinter::Callback() {
  if (!enabled_) return {};
  return [this](std::string_view stage, double fraction) { Update(stage, fraction); };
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
