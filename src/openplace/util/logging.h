#pragma once
// The library never prints. It reports through a process-wide log sink that
// the application installs (the CLI writes to stderr), and through progress
// callbacks passed in each stage's options.
#include <functional>
#include <sstream>
#include <string>
#include <string_view>

namespace openplace {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

using LogSink = std::function<void(LogLevel, std::string_view)>;

// Installs `sink` (an empty function discards everything). Thread-safe.
void SetLogSink(LogSink sink);
void LogMessage(LogLevel level, std::string_view message);

// Log(LogLevel::kWarning, "dropped ", n, " points") concatenates with <<.
template <typename... Args>
void Log(LogLevel level, const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  LogMessage(level, out.str());
}

// Progress of a long job: fraction in [0, 1] of the stage named `stage`.
using ProgressCallback = std::function<void(std::string_view stage, double fraction)>;

inline void ReportProgress(const ProgressCallback& progress, std::string_view stage, double fraction) {
  if (progress) progress(stage, fraction);
}

}  // namespace openplace
