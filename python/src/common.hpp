// Helpers shared by the binding files: NumPy arrays that own C++ buffers, checked audio
// arrays, and path arguments.
#pragma once
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

namespace tgpy {

namespace py = pybind11;

// A 2-D row-major NumPy array that takes ownership of `v` (no copy): a capsule frees it.
template <typename T>
py::array_t<T> owning_array(std::vector<T>&& v, size_t rows, size_t cols) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>({rows, cols}, {cols * sizeof(T), sizeof(T)}, heap->data(), owner);
}

// A 2-D view of `rows x cols` values at `data`, kept alive by `base` (a Python object
// that owns the buffer).
template <typename T>
py::array_t<T> view_array(T* data, size_t rows, size_t cols, py::handle base) {
  return py::array_t<T>({rows, cols}, {cols * sizeof(T), sizeof(T)}, data, base);
}

inline std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// `obj` as a 1-D float32 C-contiguous array: read in place when it already is one (a
// non-contiguous float32 array is copied). Wrong type/dtype: TypeError; not 1-D: ValueError.
inline py::array_t<float, py::array::c_style> audio_array(const py::handle& obj, const char* what) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(std::string(what) + " must be a 1-D float32 NumPy array, got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (!py::isinstance<py::array_t<float>>(a))
    throw py::type_error(std::string(what) + " must be float32, got " + std::string(py::str(a.dtype())) +
                         " (convert with samples.astype(numpy.float32))");
  if (a.ndim() != 1)
    throw py::value_error(std::string(what) + " must be 1-D (mono samples), got shape " + shape_of(a));
  return py::array_t<float, py::array::c_style>::ensure(a);
}

inline int checked_rate(const py::object& rate, const char* what) {
  if (rate.is_none()) throw py::value_error(std::string(what) + ": rate is required with a sample array");
  const int r = rate.cast<int>();
  if (r <= 0) throw py::value_error(std::string(what) + ": rate must be positive, got " + std::to_string(r));
  return r;
}

// True for str and os.PathLike objects.
inline bool is_path_like(const py::handle& obj) {
  return py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__");
}

void bind_generator(py::module_& m);
void bind_motion(py::module_& m);
void bind_metrics(py::module_& m);

}  // namespace tgpy
