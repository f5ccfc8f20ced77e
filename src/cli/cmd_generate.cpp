// `transgesture generate --model M --audio IN.wav --out OUT.bvh [--raw-out OUT.npy] [--fps F|model]
//  [--smoothing-window 13 --smoothing-order 3 | --no-smoothing] [--lookahead K] [--precision fp32]
//  [--to T.bvh [--map M]]`;
// `--audio DIR --out DIR` does every WAV of a folder in parallel, with progress.
// The BVH is at the training capture's frame rate unless --fps says otherwise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include "registry.hpp"
#include "retarget/rig.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"
#include "util/npy.hpp"

namespace {
struct Options {
  std::string model, audio, out, raw_out, precision = "fp32", fps, to, map;
  int window = 13, order = 3, threads = 0, lookahead = -1;
  bool no_smoothing = false;
};

// generate --to: the clip generated, then moved onto the target skeleton (docs/retarget.md).
int generate_retargeted(const transgesture::Generator& gen, const Options& o, double fps,
                        const transgesture::StreamOptions& so) {
  using namespace transgesture;
  const Generated g = generate(gen, read_audio(o.audio), o.audio, so);
  const Motion m = retarget_to_file(output_motion(gen, g.motion, fps), "the model's skeleton", {}, o.to, o.map);
  write_bvh(o.out, m);
  if (!o.raw_out.empty()) write_npy(o.raw_out, g.raw.data(), size_t(g.motion.num_frames), size_t(gen.OutputDim()));
  return m.num_frames;
}

// --fps: "model", or a number in (0, 1000]; empty = the capture rate.
double parse_fps(const std::string& s, double model_fps) {
  if (s.empty()) return transgesture::kCaptureFps;
  if (s == "model") return model_fps;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == 0 && std::isfinite(v) && v > 0 && v <= 1000 ? v : -1;
}

transgesture::cli::Register reg([](CLI::App& app) {
  auto* c = app.add_subcommand("generate", "Speech audio -> gesture BVH (a file, or every WAV of a folder)");
  auto opt = std::make_shared<Options>();
  c->add_option("--model,-m", opt->model, "Model file (.safetensors)")->required();
  c->add_option("--audio,-a", opt->audio, "Input WAV, or a folder of WAVs")->required();
  c->add_option("--out,-o", opt->out, "Output .bvh, or a folder when --audio is a folder")->required();
  c->add_option("--raw-out", opt->raw_out,
                "Network outputs (normalised, before smoothing) [frames, D] float32 .npy; with a folder: any "
                "non-empty value writes <stem>.npy next to each BVH");
  c->add_option("--fps", opt->fps,
                "BVH frame rate: a number in (0, 1000], or 'model' for the model's rate; default: the frame "
                "rate of the capture the model was trained on (--raw-out stays at the model's rate)")
      ->check([](const std::string& s) {
        return parse_fps(s, 1) > 0 ? std::string() : "must be a number in (0, 1000] or 'model', got '" + s + "'";
      });
  c->add_option("--smoothing-window", opt->window, "Savitzky-Golay window (odd)");
  c->add_option("--smoothing-order", opt->order, "Savitzky-Golay polynomial order");
  auto* ns = c->add_flag("--no-smoothing", opt->no_smoothing, "Write the de-normalised network output as is");
  c->get_option("--smoothing-window")->excludes(ns);
  c->get_option("--smoothing-order")->excludes(ns);
  c->add_option("--precision", opt->precision, "Weight storage: fp32 | fp16 | int16 | int8");
  c->add_option("--to", opt->to, "Write the BVH on this skeleton instead (retargeted; one audio file)");
  c->add_option("--map", opt->map, "Humanoid map of the --to skeleton (JSON; default: built in)")->needs("--to");
  c->add_option("--lookahead", opt->lookahead,
                "Smoothing look-ahead in frames, 0 (causal) to (window-1)/2 (the default, centred); what "
                "`stream --lookahead` and the server's lookahead=K give")
      ->check(CLI::Range(0, 50000));
  c->add_option("--threads,-j", opt->threads,
                 "Folder mode: files at once (0 = all cores); one file: 2 shares each product over two cores "
                 "(0 = 2 when the machine has two)")
      ->check(CLI::Range(0, 256));
  c->callback([opt] {
    using namespace transgesture;
    namespace fs = std::filesystem;
    GeneratorOptions go;
    go.precision = parse_precision(opt->precision);
    go.smoothing = !opt->no_smoothing;
    go.smoothing_window = opt->window;
    go.smoothing_order = opt->order;
    const Generator gen = Generator::Load(opt->model, go);
    const double fps = parse_fps(opt->fps, gen.FrameRate());
    if (!opt->to.empty() && fs::is_directory(opt->audio))
      throw CLI::ValidationError("--to", "works with one audio file, not a folder");
    StreamOptions so{opt->lookahead};
    if (fs::is_directory(opt->audio)) {
      std::string first;
      const int failed = generate_folder(gen, opt->audio, opt->out, !opt->raw_out.empty(), opt->threads, &first, fps, so);
      if (failed) fail(opt->audio, std::to_string(failed) + " file(s) failed; first: " + first);
      return;
    }
    const unsigned cores = std::thread::hardware_concurrency();
    so.threads = opt->threads == 0 ? (cores >= 2 ? 2 : 1) : std::min(opt->threads, 2);
    const int frames = opt->to.empty() ? generate_file(gen, opt->audio, opt->out, opt->raw_out, fps, so)
                                       : generate_retargeted(gen, *opt, fps, so);
    std::printf("%s: %d frames at %g fps -> %s\n", opt->audio.c_str(), frames,
                fps == kCaptureFps ? gen.CaptureFrameRate() : fps, opt->out.c_str());
  });
});
}  // namespace
