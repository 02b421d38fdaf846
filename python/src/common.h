#pragma once
// Helpers shared by the binding files of the Python module (one file per
// stage: bind_io.cc, bind_synth.cc, bind_segment.cc, bind_detect.cc,
// bind_select.cc). The module only wraps the libraries: every computation
// happens in the stage code, with the GIL released.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "openplace/util/logging.h"

namespace openplace::python {

namespace py = pybind11;

void BindIo(py::module_& m);
void BindSynth(py::module_& m);
void BindSegment(py::module_& m);
void BindDetect(py::module_& m);
void BindSelect(py::module_& m);

// A JSON document as Python objects (dict, list, str, float, int, bool, None).
py::object JsonToPython(const nlohmann::json& json);
py::object JsonToPython(const nlohmann::ordered_json& json);

// A NumPy view of `count` x `columns` elements at `data` (row stride
// `row_bytes`), or of `count` elements when `columns` is 0, that keeps
// `owner` alive: no copy.
template <typename T>
py::array ArrayView(const T* data, size_t count, size_t columns, size_t row_bytes, py::handle owner) {
  if (columns == 0) return py::array_t<T>({count}, {sizeof(T)}, data, owner);
  return py::array_t<T>({count, columns}, {row_bytes, sizeof(T)}, data, owner);
}

// A grid (row 0 = lowest y) as a (height, width) array viewing its cells.
template <typename T>
py::array GridView(const std::vector<T>& data, int width, int height, py::handle owner) {
  return py::array_t<T>({size_t(height), size_t(width)}, {size_t(width) * sizeof(T), sizeof(T)}, data.data(), owner);
}

// Hands the library's queued log messages to Python's logging ("openplace"
// logger). Needs the GIL.
void FlushLog();

// Runs `work` with the GIL released, then flushes the log (also when `work`
// throws). Every binding that calls into the library goes through it.
template <typename F>
auto WithoutGil(F&& work) {
  struct Flush {
    ~Flush() { FlushLog(); }
  } flush;
  py::gil_scoped_release release;
  return work();
}

// Binds an options struct as a Python class: a default constructor, one
// read-write attribute per field (nested option structs are attributes that
// can be changed in place), `_fields` (their names, for the keyword-argument
// wrappers of the package) and `check()` (the struct's Check(): ValueError).
template <typename T>
class OptionsBinder {
 public:
  OptionsBinder(py::module_& m, const char* name, const char* doc) : cls_(m, name, doc) { cls_.def(py::init<>()); }
  template <typename F>
  OptionsBinder& field(const char* name, F T::*member, const char* doc) {
    cls_.def_readwrite(name, member, doc);
    names_.push_back(name);
    return *this;
  }
  template <typename Get, typename Set>
  OptionsBinder& property(const char* name, Get get, Set set, const char* doc) {
    cls_.def_property(name, get, set, doc);
    names_.push_back(name);
    return *this;
  }
  void done() {
    cls_.attr("_fields") = py::tuple(py::cast(names_));
    cls_.def(
        "check", [](const T& o) { o.Check(); }, "Raises ValueError when an option is out of range.");
  }

 private:
  py::class_<T> cls_;
  std::vector<std::string> names_;
};

// A progress callback that calls `callable(stage, fraction)` with the GIL
// held (from whichever thread reports). A Python exception in the callable
// stops the work: it is stored and re-raised by Rethrow() once the GIL is
// back. None gives an empty callback.
class PythonProgress {
 public:
  explicit PythonProgress(py::object callable);
  ProgressCallback Callback();
  // Re-raises the callable's exception, if it raised one.
  void Rethrow();

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace openplace::python
