#pragma once
// The CLI's side of logging and progress: the library reports, this decides
// what reaches the terminal. Progress is drawn on stderr only when stderr is
// a terminal and --quiet is off; warnings and errors always go to stderr.
#include <chrono>
#include <string>
#include <string_view>

#include "openplace/util/error.h"
#include "openplace/util/logging.h"

namespace openplace::cli {

// A library message in the command line's terms: an option named as the
// library's structs name it ("maps.cell_m") becomes its flag ("--cell-size").
std::string InCliTerms(std::string message);

// An error message made safe for one terminal line (InCliTerms first): control characters,
// DEL and bytes that are not valid UTF-8 (which come from the input a
// message quotes) become \xNN, a library's internal tag such as
// "[json.exception.parse_error.101] " is dropped, and the whole is cut at
// 1,000 characters.
std::string PrintableMessage(const std::string& message);

struct GlobalFlags {
  bool quiet = false;
  bool verbose = false;
};

// Installs the stderr log sink (info hidden when quiet).
void InstallLogSink(const GlobalFlags& flags);

// While one with quiet = true lives, the sink hides information messages
// too (warnings still show): a command that another runs quietly (demo's
// build) keeps its own --quiet, although the sink was installed once for the
// process with the outer command's flags.
class QuietInfoLogs {
 public:
  explicit QuietInfoLogs(bool quiet);
  ~QuietInfoLogs();
  QuietInfoLogs(const QuietInfoLogs&) = delete;
  QuietInfoLogs& operator=(const QuietInfoLogs&) = delete;

 private:
  bool quiet_;
};

// SIGINT and SIGTERM: the first one asks the running command to stop at its
// next progress report, where it throws InterruptedError; its temporary
// outputs are then removed as on any error, and nothing half-written is
// left. A second signal of the same kind ends the process at once (the
// default action, restored by the first).
void InstallInterruptHandler();
// The signal received (SIGINT, SIGTERM), or 0.
int InterruptSignal();
// SIGHUP (a server's "reload your maps"): noted, never fatal. TakeHangup
// says whether one came since it was last asked.
void InstallHangupHandler();
bool TakeHangup();

class InterruptedError : public Error {
 public:
  InterruptedError() : Error("interrupted") {}
};

class ProgressPrinter {
 public:
  explicit ProgressPrinter(const GlobalFlags& flags);
  ~ProgressPrinter();
  // Draws progress when enabled; always throws InterruptedError once a
  // signal asked to stop.
  ProgressCallback Callback();
  void Finish();

 private:
  void Update(std::string_view stage, double fraction);
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
  std::string last_stage_;
};

}  // namespace openplace::cli
