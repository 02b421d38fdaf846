// The extension module `openplace._openplace`; the package `openplace`
// (python/openplace/__init__.py) wraps it with keyword options and
// docstrings. See docs/PYTHON.md.
#include <filesystem>
#include <mutex>

#include "common.h"
#include "openplace/util/error.h"
#include "openplace/util/version.h"

namespace openplace::python {

namespace {

// Thrown through the library when the Python progress callable raised; the
// Python error itself waits in PythonProgress::State.
struct ProgressAborted : std::exception {
  const char* what() const noexcept override { return "stopped by the progress callback"; }
};

// Library messages are queued by the sink (which runs under the library's
// sink mutex, on any thread, so it must not wait for the GIL) and handed to
// Python's `logging` ("openplace" logger) by FlushLog, which runs with the
// GIL after every call and at every progress report. Warnings reach the user
// by default (logging's last-resort handler prints them to stderr);
// information only when the application configures logging for it.
std::mutex& QueueMutex() {
  static std::mutex mutex;
  return mutex;
}
std::vector<std::pair<LogLevel, std::string>>& Queue() {
  static std::vector<std::pair<LogLevel, std::string>> queue;
  return queue;
}

void InstallLogSink() {
  SetLogSink([](LogLevel level, std::string_view message) {
    std::lock_guard<std::mutex> lock(QueueMutex());
    if (Queue().size() < 10000) Queue().emplace_back(level, std::string(message));
  });
}

}  // namespace

void FlushLog() {
  std::vector<std::pair<LogLevel, std::string>> messages;
  {
    std::lock_guard<std::mutex> lock(QueueMutex());
    messages.swap(Queue());
  }
  if (messages.empty()) return;
  static const int kLevels[] = {10, 20, 30, 40};  // logging.DEBUG, INFO, WARNING, ERROR
  try {
    py::object logger = py::module_::import("logging").attr("getLogger")("openplace");
    for (const auto& [level, text] : messages) logger.attr("log")(kLevels[int(level)], text);
  } catch (py::error_already_set& e) {
    e.discard_as_unraisable("openplace log messages");  // FlushLog also runs in destructors
  }
}

struct PythonProgress::State {
  py::object callable;
  std::mutex mutex;
  std::optional<py::error_already_set> error;
};

PythonProgress::PythonProgress(py::object callable) : state_(std::make_shared<State>()) {
  if (!callable.is_none()) state_->callable = std::move(callable);
}

ProgressCallback PythonProgress::Callback() {
  std::shared_ptr<State> state = state_;
  return [state](std::string_view stage, double fraction) {
    py::gil_scoped_acquire gil;
    FlushLog();
    {
      std::lock_guard<std::mutex> lock(state->mutex);
      if (state->error) throw ProgressAborted();
    }
    try {
      // Ctrl-C while the library works: the interpreter sees the signal here.
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (state->callable) state->callable(std::string(stage), fraction);
    } catch (py::error_already_set& e) {
      std::lock_guard<std::mutex> lock(state->mutex);
      if (!state->error) state->error.emplace(std::move(e));
      throw ProgressAborted();
    }
  };
}

void PythonProgress::Rethrow() {
  std::lock_guard<std::mutex> lock(state_->mutex);
  if (state_->error) {
    py::error_already_set e = std::move(*state_->error);
    state_->error.reset();
    throw e;
  }
}

py::object JsonToPython(const nlohmann::json& json) { return py::module_::import("json").attr("loads")(json.dump()); }
py::object JsonToPython(const nlohmann::ordered_json& json) {
  return py::module_::import("json").attr("loads")(json.dump());
}

}  // namespace openplace::python

PYBIND11_MODULE(_openplace, m) {
  namespace py = pybind11;
  using namespace openplace;
  m.doc() = "openplace's C++ core; use the `openplace` package, which wraps it.";
  m.attr("__version__") = kVersion;

  // A FileError about a path that does not exist is FileNotFoundError, other
  // file errors OSError, every other openplace::Error (bad options, bad
  // input) ValueError; the messages are the library's.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FileError& e) {
      std::error_code ec;
      const bool missing = !e.path().empty() && !std::filesystem::exists(e.path(), ec);
      PyErr_SetString(missing ? PyExc_FileNotFoundError : PyExc_OSError, e.what());
    } catch (const Error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const openplace::python::ProgressAborted& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });
  openplace::python::InstallLogSink();

  openplace::python::BindIo(m);
  openplace::python::BindSynth(m);
  openplace::python::BindSegment(m);
  openplace::python::BindDetect(m);
  openplace::python::BindSelect(m);
}
