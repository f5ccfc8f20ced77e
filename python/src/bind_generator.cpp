// Generator, Stream and the offline result (Result) for Python.
#include <algorithm>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common.hpp"
#include "py_motion.hpp"
#include "transgesture/transgesture.hpp"

namespace tgpy {

namespace tg = transgesture;

namespace {

// The Python Generator: the immutable model plus one StepBatch for step() (a thread that
// finds it busy uses a batch of its own).
struct PyGenerator {
  tg::Generator gen;
  tg::StreamOptions stream;  // the look-ahead of every generate() and stream() of it
  std::mutex batch_mu;
  std::unique_ptr<tg::StepBatch> batch;
  PyGenerator(tg::Generator g, tg::StreamOptions so) : gen(std::move(g)), stream(so) {}
};

// A Stream is not thread-safe; the mutex makes concurrent calls from Python threads wait
// instead of racing.
struct PyStream {
  tg::Stream s;
  std::mutex mu;
  std::shared_ptr<PyGenerator> owner;
};

// Offline output: the motion (frames viewed in place as .frames) and the raw network output,
// both at the model's rate; `gen` resamples for to_bvh (the capture rate by default).
struct Result {
  tg::Motion motion;
  std::vector<float> raw;
  int output_dim = 0;
  std::shared_ptr<const tg::Generator> gen;
};

constexpr int kBatchCapacity = 32;

// lookahead: the latency dial of the CLI's --lookahead and the server's lookahead=K (frames
// of look-ahead inside the model's smoothing window; below the maximum a one-sided fit).
std::shared_ptr<PyGenerator> load(const std::filesystem::path& path, const std::string& precision,
                                  bool smoothing, const py::object& lookahead) {
  tg::GeneratorOptions o;
  o.precision = tg::parse_precision(precision);
  o.smoothing = smoothing;
  tg::StreamOptions so;
  if (!lookahead.is_none()) {
    so.lookahead = lookahead.cast<int>();  // None is the library's -1 (the maximum); -1 itself is not
    if (so.lookahead < 0) throw py::value_error("lookahead must be >= 0 frames, got " + std::to_string(so.lookahead));
  }
  std::shared_ptr<PyGenerator> g;
  {
    py::gil_scoped_release nogil;
    g = std::make_shared<PyGenerator>(tg::Generator::Load(path, o), so);
  }
  try {
    so.Validate(g->gen);  // the library's bounds (0 frames without smoothing)
  } catch (const tg::Error& e) {
    throw py::value_error(e.what());
  }
  return g;
}

py::dict info(const PyGenerator& g) {
  const tg::Generator& gen = g.gen;
  const tg::Skeleton& sk = gen.GetSkeleton();
  py::list joints, channels;
  for (int j : gen.PredictedJoints()) joints.append(sk.joints[size_t(j)].name);
  for (const std::string& c : channel_names(sk)) channels.append(c);
  const tg::GeneratorOptions& o = gen.Options();
  py::dict d;
  d["joints"] = joints;
  d["channels"] = channels;
  d["fps"] = gen.FrameRate();
  d["capture_fps"] = gen.CaptureFrameRate();
  d["sample_rate"] = gen.SampleRate();
  d["latency_seconds"] = gen.LookaheadSeconds(g.stream.lookahead);
  d["output_dim"] = gen.OutputDim();
  d["num_channels"] = gen.NumChannels();
  d["precision"] = tg::to_string(o.precision);
  d["smoothing"] = o.smoothing;
  d["smoothing_window"] = o.smoothing ? o.smoothing_window : 1;
  d["smoothing_order"] = o.smoothing_order;
  d["lookahead"] = g.stream.lookahead < 0 ? gen.SmoothingLookahead() : g.stream.lookahead;
  d["feature_lookahead_samples"] = gen.FeatureLookahead();
  return d;
}

// Offline generation from samples read in place: the library's generate() loop (one-second
// chunks, Decode after each), without copying the array into an Audio.
Result generate_samples(const tg::Generator& gen, const tg::StreamOptions& so, const float* x, size_t n, int rate) {
  if (n == 0) tg::fail("audio", "audio has no samples");
  Result r;
  r.motion.skeleton = gen.GetSkeleton();
  r.motion.frame_time = 1.0 / gen.FrameRate();
  r.output_dim = gen.OutputDim();
  const size_t c = size_t(gen.NumChannels()), d = size_t(gen.OutputDim());
  tg::Stream s = gen.CreateStream(so);
  auto drain = [&] {
    const size_t k = size_t(s.NumFramesReady() - s.NextFrame());
    if (k == 0) return;
    const size_t b0 = r.motion.values.size(), r0 = r.raw.size();
    r.motion.values.resize(b0 + k * c);
    r.raw.resize(r0 + k * d);
    s.GetFrames(k, r.motion.values.data() + b0, r.raw.data() + r0);
  };
  const size_t chunk = size_t(rate);
  for (size_t i = 0; i < n; i += chunk) {
    s.AcceptWaveform(rate, x + i, std::min(chunk, n - i));
    s.Decode();
    drain();
  }
  s.InputFinished();
  s.Decode();
  drain();
  r.motion.num_frames = int(r.raw.size() / d);
  if (r.motion.num_frames == 0) tg::fail("audio", "audio too short for one frame");
  return r;
}

Result generate(const PyGenerator& g, const py::object& audio, const py::object& rate) {
  if (is_path_like(audio)) {
    if (!rate.is_none()) throw py::value_error("rate is only for sample arrays (a file has its own rate)");
    const auto path = audio.cast<std::filesystem::path>();
    py::gil_scoped_release nogil;
    tg::Generated out = tg::generate(g.gen, tg::read_audio(path), path.string(), g.stream);
    return Result{std::move(out.motion), std::move(out.raw), g.gen.OutputDim(), std::make_shared<tg::Generator>(g.gen)};
  }
  const auto a = audio_array(audio, "audio");
  const int r = checked_rate(rate, "generate");
  py::gil_scoped_release nogil;
  Result res = generate_samples(g.gen, g.stream, a.data(), size_t(a.size()), r);
  res.gen = std::make_shared<tg::Generator>(g.gen);
  return res;
}

py::object get_frames(PyStream& ps, const py::object& max_frames, bool raw) {
  std::vector<double> bvh;
  std::vector<float> rv;
  size_t n = 0;
  const size_t c = size_t(ps.owner->gen.NumChannels()), d = size_t(ps.owner->gen.OutputDim());
  {
    std::lock_guard<std::mutex> lock(ps.mu);
    n = size_t(ps.s.NumFramesReady() - ps.s.NextFrame());
    if (!max_frames.is_none()) {
      const long long m = max_frames.cast<long long>();
      if (m < 0) throw py::value_error("max_frames must be >= 0");
      n = std::min(n, size_t(m));
    }
    bvh.resize(n * c);
    if (raw) rv.resize(n * d);
    n = ps.s.GetFrames(n, bvh.data(), raw ? rv.data() : nullptr);
  }
  py::array_t<double> frames = owning_array(std::move(bvh), n, c);
  if (!raw) return frames;
  return py::make_tuple(frames, owning_array(std::move(rv), n, d));
}

int step(PyGenerator& g, const std::vector<PyStream*>& streams) {
  std::vector<PyStream*> sorted(streams);
  for (PyStream* p : sorted)
    if (p == nullptr) throw py::type_error("step: streams must be Stream objects, not None");
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
    throw py::value_error("step: the same stream appears twice");
  for (PyStream* p : sorted)
    if (p->owner.get() != &g) throw py::value_error("step: every stream must come from this generator");
  std::vector<tg::Stream*> raw;
  for (PyStream* p : streams) raw.push_back(&p->s);
  py::gil_scoped_release nogil;
  std::vector<std::unique_lock<std::mutex>> locks;  // address order: no deadlock between steps
  for (PyStream* p : sorted) locks.emplace_back(p->mu);
  std::unique_lock<std::mutex> batch_lock(g.batch_mu, std::try_to_lock);
  if (batch_lock.owns_lock()) {
    if (!g.batch) g.batch = std::make_unique<tg::StepBatch>(g.gen, kBatchCapacity);
    return g.gen.Step(raw, *g.batch);
  }
  tg::StepBatch own(g.gen, kBatchCapacity);
  return g.gen.Step(raw, own);
}

}  // namespace

void bind_generator(py::module_& m) {
  py::class_<Result>(m, "Result", "Output of Generator.generate")
      .def_property_readonly("frames", [](py::object self) {
        Result& r = self.cast<Result&>();
        return view_array(r.motion.values.data(), size_t(r.motion.num_frames),
                          size_t(r.motion.skeleton.NumChannels()), self);
      })
      .def_property_readonly("raw", [](py::object self) {
        Result& r = self.cast<Result&>();
        return view_array(r.raw.data(), size_t(r.motion.num_frames), size_t(r.output_dim), self);
      })
      .def_property_readonly("fps", [](const Result& r) { return r.motion.FrameRate(); })
      .def_property_readonly("num_frames", [](const Result& r) { return r.motion.num_frames; })
      .def_property_readonly("bvh", [](const Result& r) { return PyBvh{r.motion}; })
      .def("to_bvh", [](const Result& r, const std::filesystem::path& p, const py::object& fps) {
        const double f = fps.is_none() ? tg::kCaptureFps : fps.cast<double>();
        py::gil_scoped_release nogil;
        tg::write_bvh(p, tg::output_motion(*r.gen, r.motion, f));
      }, py::arg("path"), py::arg("fps") = py::none(),
         "Writes the BVH at `fps` (default: the frame rate of the capture the model was trained on)")
      .def("__len__", [](const Result& r) { return r.motion.num_frames; })
      .def("__repr__", [](const Result& r) {
        return "<transgesture.Result " + std::to_string(r.motion.num_frames) + " frames at " +
               std::to_string(r.motion.FrameRate()) + " fps>";
      });

  py::class_<PyStream>(m, "Stream", "A live session: audio in, BVH frames out")
      .def("accept_waveform", [](PyStream& ps, const py::object& samples, int rate) {
        const auto a = audio_array(samples, "samples");
        if (rate <= 0) throw py::value_error("accept_waveform: rate must be positive, got " + std::to_string(rate));
        py::gil_scoped_release nogil;
        std::lock_guard<std::mutex> lock(ps.mu);
        ps.s.AcceptWaveform(rate, a.data(), size_t(a.size()));
      }, py::arg("samples"), py::arg("rate"))
      .def("input_finished", [](PyStream& ps) {
        std::lock_guard<std::mutex> lock(ps.mu);
        ps.s.InputFinished();
      })
      .def("decode", [](PyStream& ps) {
        py::gil_scoped_release nogil;
        std::lock_guard<std::mutex> lock(ps.mu);
        ps.s.Decode();
      })
      .def("reset", [](PyStream& ps) {
        std::lock_guard<std::mutex> lock(ps.mu);
        ps.s.Reset();
      })
      .def("get_frames", &get_frames, py::arg("max_frames") = py::none(), py::arg("raw") = false)
      .def_property_readonly("done", [](PyStream& ps) {
        std::lock_guard<std::mutex> lock(ps.mu);
        return ps.s.Done();
      })
      .def_property_readonly("num_frames_ready", [](PyStream& ps) {
        std::lock_guard<std::mutex> lock(ps.mu);
        return ps.s.NumFramesReady();
      })
      .def_property_readonly("next_frame", [](PyStream& ps) {
        std::lock_guard<std::mutex> lock(ps.mu);
        return ps.s.NextFrame();
      })
      .def_property_readonly("pending_steps", [](PyStream& ps) {
        std::lock_guard<std::mutex> lock(ps.mu);
        return ps.s.PendingSteps();
      });

  py::class_<PyGenerator, std::shared_ptr<PyGenerator>>(m, "Generator", "A loaded model (share it across threads)")
      .def_static("load", &load, py::arg("path"), py::arg("precision") = "fp32", py::arg("smoothing") = true,
                  py::arg("lookahead") = py::none())
      .def("generate", &generate, py::arg("audio"), py::arg("rate") = py::none())
      .def("create_stream", [](const std::shared_ptr<PyGenerator>& g) {
        return std::unique_ptr<PyStream>(new PyStream{g->gen.CreateStream(g->stream), {}, g});
      })
      .def("step", &step, py::arg("streams"))
      .def_property_readonly("info", &info)
      .def_property_readonly("skeleton", [](const PyGenerator& g) {
        tg::Motion m;
        m.skeleton = g.gen.GetSkeleton();
        m.frame_time = 1.0 / g.gen.FrameRate();
        return PyBvh{std::move(m)};
      })
      .def("__repr__", [](const PyGenerator& g) {
        return "<transgesture.Generator " + std::to_string(g.gen.OutputDim()) + " outputs, " +
               tg::to_string(g.gen.Options().precision) + ">";
      });
}

}  // namespace tgpy
