// BVH files, forward kinematics, exp-map features, MFCC features and evaluation metrics.
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "eval/metrics.hpp"
#include "motion/motion_features.hpp"
#include "motion/skeleton.hpp"
#include "py_motion.hpp"
#include "transgesture/error.hpp"
#include "transgesture/mfcc.hpp"

namespace tgpy {

namespace tg = transgesture;

namespace {

// A row-major Eigen matrix handed to NumPy without a copy.
py::array_t<double> matrix_array(tg::FrameMatrix&& m) {
  auto* heap = new tg::FrameMatrix(std::move(m));
  py::capsule owner(heap, [](void* p) { delete static_cast<tg::FrameMatrix*>(p); });
  const size_t r = size_t(heap->rows()), c = size_t(heap->cols());
  return py::array_t<double>({r, c}, {c * sizeof(double), sizeof(double)}, heap->data(), owner);
}

// A 2-D float64 array with `cols` columns, copied into `out` (any dtype NumPy casts safely).
size_t read_matrix(const py::handle& obj, size_t cols, const char* what, std::vector<double>& out) {
  if (!py::isinstance<py::array>(obj)) throw py::type_error(std::string(what) + " must be a 2-D NumPy array");
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be numeric");
  if (a.ndim() != 2 || size_t(a.shape(1)) != cols)
    throw py::value_error(std::string(what) + " must have shape (frames, " + std::to_string(cols) + "), got " +
                          shape_of(a));
  out.assign(a.data(), a.data() + a.size());
  return size_t(a.shape(0));
}

void set_values(PyBvh& b, const py::object& values) {
  std::vector<double> v;
  const size_t n = read_matrix(values, size_t(b.motion.skeleton.NumChannels()), "values", v);
  b.motion.values = std::move(v);
  b.motion.num_frames = int(n);
}

py::array_t<float> mfcc(const py::object& samples, int rate) {
  const auto a = audio_array(samples, "samples");
  if (rate <= 0) throw py::value_error("mfcc: rate must be positive, got " + std::to_string(rate));
  std::vector<float> out;
  size_t dim = 0;
  {
    py::gil_scoped_release nogil;
    tg::MfccExtractor ex{tg::MfccConfig{}};
    ex.AcceptWaveform(rate, a.data(), size_t(a.size()));
    ex.InputFinished();
    dim = size_t(ex.Dim());
    for (int64_t i = ex.FirstAvailableFrame(); i < ex.NumFramesReady(); ++i) {
      const float* f = ex.Frame(i);
      out.insert(out.end(), f, f + dim);
    }
  }
  return owning_array(std::move(out), out.size() / dim, dim);
}

PyBvh from_expmaps(const py::object& expmaps, const PyBvh& like, const std::string& joints,
                   const std::string& pose, const py::object& frame_time) {
  const std::vector<int> idx = tg::resolve_joint_set(like.motion.skeleton, joints);
  std::vector<double> v;
  const size_t n = read_matrix(expmaps, 3 * idx.size(), "expmaps", v);
  tg::TemplatePose tp;
  if (pose == "rest") tp = tg::TemplatePose::RestFrame;
  else if (pose == "mean") tp = tg::TemplatePose::Mean;
  else throw py::value_error("pose must be \"rest\" or \"mean\", got \"" + pose + "\"");
  const double ft = frame_time.is_none() ? like.motion.frame_time : frame_time.cast<double>();
  py::gil_scoped_release nogil;
  const tg::FrameMatrix e = Eigen::Map<const tg::FrameMatrix>(v.data(), Eigen::Index(n), Eigen::Index(3 * idx.size()));
  return PyBvh{tg::motion_from_expmaps(like.motion.skeleton, tg::template_frame(like.motion, tp), idx, e, ft)};
}

py::object evaluate(const std::filesystem::path& pred, const std::filesystem::path& gt, const std::string& joints,
                    double bin_width, double fps, bool positions_on_joint_set) {
  tg::EvalConfig c;
  c.joints = joints;
  c.bin_width = bin_width;
  c.fps = fps;
  c.positions_on_joint_set = positions_on_joint_set;
  std::string text;
  {
    py::gil_scoped_release nogil;
    c.Validate();
    text = tg::evaluate_paths(pred, gt, c).to_json().dump();
  }
  return py::module_::import("json").attr("loads")(text);
}

}  // namespace

void bind_motion(py::module_& m) {
  py::class_<PyBvh>(m, "Bvh", "A BVH motion: skeleton, frame time and values [frames, channels]")
      .def_property_readonly("joint_names", [](const PyBvh& b) {
        std::vector<std::string> n;
        for (const tg::Joint& j : b.motion.skeleton.joints) n.push_back(j.name);
        return n;
      })
      .def_property_readonly("parents", [](const PyBvh& b) {
        std::vector<int> p;
        for (const tg::Joint& j : b.motion.skeleton.joints) p.push_back(j.parent);
        return p;
      })
      .def_property_readonly("offsets", [](const PyBvh& b) {
        std::vector<double> o;
        for (const tg::Joint& j : b.motion.skeleton.joints) o.insert(o.end(), j.offset.begin(), j.offset.end());
        const size_t n = b.motion.skeleton.joints.size();
        return owning_array(std::move(o), n, 3);
      })
      .def_property_readonly("channels", [](const PyBvh& b) {
        std::vector<std::vector<std::string>> c;
        for (const tg::Joint& j : b.motion.skeleton.joints) {
          c.emplace_back();
          for (tg::Channel ch : j.channels) c.back().push_back(tg::channel_name(ch));
        }
        return c;
      })
      .def_property_readonly("end_sites", [](const PyBvh& b) {
        std::vector<bool> e;
        for (const tg::Joint& j : b.motion.skeleton.joints) e.push_back(j.end_site);
        return e;
      })
      .def_property_readonly("channel_names", [](const PyBvh& b) { return channel_names(b.motion.skeleton); })
      .def_property_readonly("num_frames", [](const PyBvh& b) { return b.motion.num_frames; })
      .def_property_readonly("num_channels", [](const PyBvh& b) { return b.motion.skeleton.NumChannels(); })
      .def_property("frame_time", [](const PyBvh& b) { return b.motion.frame_time; },
                    [](PyBvh& b, double t) {
                      if (!(t > 0)) throw py::value_error("frame_time must be positive");
                      b.motion.frame_time = t;
                    })
      .def_property_readonly("fps", [](const PyBvh& b) { return b.motion.FrameRate(); })
      .def_property("values", [](py::object self) {
        PyBvh& b = self.cast<PyBvh&>();
        return view_array(b.motion.values.data(), size_t(b.motion.num_frames),
                          size_t(b.motion.skeleton.NumChannels()), self);
      }, &set_values)
      .def("copy", [](const PyBvh& b) { return PyBvh{b.motion}; })
      .def("__repr__", [](const PyBvh& b) {
        return "<transgesture.Bvh " + std::to_string(b.motion.skeleton.joints.size()) + " joints, " +
               std::to_string(b.motion.num_frames) + " frames>";
      });

  m.def("read_bvh", [](const std::filesystem::path& p) {
    py::gil_scoped_release nogil;
    return PyBvh{tg::read_bvh(p)};
  }, py::arg("path"));
  m.def("parse_bvh", [](const std::string& text) { return PyBvh{tg::parse_bvh(text)}; }, py::arg("text"));
  m.def("write_bvh", [](const std::filesystem::path& p, const PyBvh& b) {
    py::gil_scoped_release nogil;
    tg::write_bvh(p, b.motion);
  }, py::arg("path"), py::arg("bvh"));
  m.def("format_bvh", [](const PyBvh& b) { return tg::format_bvh(b.motion); }, py::arg("bvh"));
  // The arrays are made after the GIL is back (release only around the computation).
  m.def("positions", [](const PyBvh& b) {
    tg::FrameMatrix p;
    {
      py::gil_scoped_release nogil;
      p = tg::joint_positions(b.motion);
    }
    return matrix_array(std::move(p));
  }, py::arg("bvh"));
  m.def("expmaps", [](const PyBvh& b, const std::string& joints) {
    tg::FrameMatrix e;
    {
      py::gil_scoped_release nogil;
      e = tg::motion_expmaps(b.motion, tg::resolve_joint_set(b.motion.skeleton, joints));
    }
    return matrix_array(std::move(e));
  }, py::arg("bvh"), py::arg("joints") = "upper-body");
  m.def("joint_set", [](const PyBvh& b, const std::string& joints) {
    std::vector<std::string> names;
    for (int i : tg::resolve_joint_set(b.motion.skeleton, joints)) names.push_back(b.motion.skeleton.joints[size_t(i)].name);
    return names;
  }, py::arg("bvh"), py::arg("joints") = "upper-body");
  m.def("from_expmaps", &from_expmaps, py::arg("expmaps"), py::arg("like"), py::arg("joints") = "upper-body",
        py::arg("pose") = "rest", py::arg("frame_time") = py::none());
  m.def("mfcc", &mfcc, py::arg("samples"), py::arg("rate"));
  m.def("evaluate", &evaluate, py::arg("pred"), py::arg("gt"), py::arg("joints") = "upper-body",
        py::arg("bin_width") = 0.05, py::arg("fps") = 30.0, py::arg("positions_on_joint_set") = false);
}

}  // namespace tgpy
