// Metrics on arrays and on Bvh objects in memory (the folder version, evaluate(), is in
// bind_motion.cpp): the same functions `transgesture evaluate` uses.
#include <string>
#include <vector>

#include "common.hpp"
#include "eval/metrics.hpp"
#include "py_motion.hpp"

namespace tgpy {

namespace tg = transgesture;

namespace {

// A 2-D numeric array as a row-major double matrix (copied; NumPy casts safely).
tg::FrameMatrix matrix_of(const py::handle& obj, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2) throw py::value_error(std::string(what) + " must be a 2-D numeric array (frames, dims)");
  return Eigen::Map<const tg::FrameMatrix>(a.data(), a.shape(0), a.shape(1));
}

std::vector<double> vector_of(const py::handle& obj, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) throw py::value_error(std::string(what) + " must be a 1-D numeric array");
  return {a.data(), a.data() + a.size()};
}

void check_fps(double fps) {
  if (!(fps > 0)) throw py::value_error("fps must be positive, got " + std::to_string(fps));
}

// evaluate_motions over Bvh objects: the dict `evaluate` returns for folders.
py::object evaluate_bvh(const std::vector<PyBvh>& preds, const std::vector<PyBvh>& gts,
                        std::vector<std::string> names, const std::string& joints, double bin_width,
                        double fps, bool positions_on_joint_set) {
  if (preds.size() != gts.size() || preds.empty())
    throw py::value_error("evaluate_bvh: pred and gt must be equally long, non-empty lists");
  if (names.empty())
    for (size_t i = 0; i < preds.size(); ++i) names.push_back(std::to_string(i));
  if (names.size() != preds.size()) throw py::value_error("evaluate_bvh: one name per pair");
  tg::EvalConfig c;
  c.joints = joints, c.bin_width = bin_width, c.fps = fps, c.positions_on_joint_set = positions_on_joint_set;
  std::vector<tg::Motion> p, g;
  for (size_t i = 0; i < preds.size(); ++i) p.push_back(preds[i].motion), g.push_back(gts[i].motion);
  std::string text;
  {
    py::gil_scoped_release nogil;
    c.Validate();
    text = tg::evaluate_motions(names, p, g, c).to_json().dump();
  }
  return py::module_::import("json").attr("loads")(text);
}

}  // namespace

void bind_metrics(py::module_& m) {
  m.def("evaluate_bvh", &evaluate_bvh, py::arg("pred"), py::arg("gt"), py::arg("names") = std::vector<std::string>{},
        py::arg("joints") = "upper-body", py::arg("bin_width") = 0.05, py::arg("fps") = 30.0,
        py::arg("positions_on_joint_set") = false);
  m.def("expmap_stats", [](const py::object& e) {
    const tg::ExpmapStats s = tg::expmap_stats(matrix_of(e, "expmaps"));
    py::dict d;
    d["mean"] = s.mean, d["std"] = s.std;
    return d;
  }, py::arg("expmaps"));
  m.def("average_jerk", [](const py::object& p, double fps) {
    check_fps(fps);
    return tg::average_jerk(matrix_of(p, "positions"), fps);
  }, py::arg("positions"), py::arg("fps"));
  m.def("average_acceleration", [](const py::object& p, double fps) {
    check_fps(fps);
    return tg::average_acceleration(matrix_of(p, "positions"), fps);
  }, py::arg("positions"), py::arg("fps"));
  m.def("joint_speeds", [](const py::object& p, double fps) {
    check_fps(fps);
    std::vector<double> v = tg::joint_speeds(matrix_of(p, "positions"), fps);
    const size_t n = v.size();
    return owning_array(std::move(v), 1, n).attr("reshape")(n);
  }, py::arg("positions"), py::arg("fps"));
  m.def("hellinger_distance", [](const py::object& a, const py::object& b, double bin_width) {
    if (!(bin_width > 0)) throw py::value_error("bin_width must be positive");
    return tg::hellinger_distance(vector_of(a, "a"), vector_of(b, "b"), bin_width);
  }, py::arg("a"), py::arg("b"), py::arg("bin_width") = 0.05);
}

}  // namespace tgpy
