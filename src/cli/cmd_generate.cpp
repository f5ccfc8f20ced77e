// `transgesture generate --model M --audio IN.wav --out OUT.bvh [--raw-out OUT.npy]
//  [--smoothing-window 13 --smoothing-order 3 | --no-smoothing] [--precision fp32]`;
// `--audio DIR --out DIR` does every WAV of a folder in parallel, with progress.
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "registry.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"

namespace {
struct Options {
  std::string model, audio, out, raw_out, precision = "fp32";
  int window = 13, order = 3, threads = 0;
  bool no_smoothing = false;
};

transgesture::cli::Register reg([](CLI::App& app) {
  auto* c = app.add_subcommand("generate", "Speech audio -> gesture BVH (a file, or every WAV of a folder)");
  auto opt = std::make_shared<Options>();
  c->add_option("--model,-m", opt->model, "Model file (.safetensors)")->required();
  c->add_option("--audio,-a", opt->audio, "Input WAV, or a folder of WAVs")->required();
  c->add_option("--out,-o", opt->out, "Output .bvh, or a folder when --audio is a folder")->required();
  c->add_option("--raw-out", opt->raw_out,
                "Network outputs (normalised, before smoothing) [frames, D] float32 .npy; with a folder: any "
                "non-empty value writes <stem>.npy next to each BVH");
  c->add_option("--smoothing-window", opt->window, "Savitzky-Golay window (odd)");
  c->add_option("--smoothing-order", opt->order, "Savitzky-Golay polynomial order");
  auto* ns = c->add_flag("--no-smoothing", opt->no_smoothing, "Write the de-normalised network output as is");
  c->get_option("--smoothing-window")->excludes(ns);
  c->get_option("--smoothing-order")->excludes(ns);
  c->add_option("--precision", opt->precision, "Weight storage: fp32 | fp16 | int16 | int8");
  c->add_option("--threads,-j", opt->threads, "Folder mode workers (0 = all cores)")->check(CLI::Range(0, 256));
  c->callback([opt] {
    using namespace transgesture;
    namespace fs = std::filesystem;
    GeneratorOptions go;
    go.precision = parse_precision(opt->precision);
    go.smoothing = !opt->no_smoothing;
    go.smoothing_window = opt->window;
    go.smoothing_order = opt->order;
    const Generator gen = Generator::Load(opt->model, go);
    if (fs::is_directory(opt->audio)) {
      std::string first;
      const int failed = generate_folder(gen, opt->audio, opt->out, !opt->raw_out.empty(), opt->threads, &first);
      if (failed) fail(opt->audio, std::to_string(failed) + " file(s) failed; first: " + first);
      return;
    }
    const int frames = generate_file(gen, opt->audio, opt->out, opt->raw_out);
    std::printf("%s: %d frames at %g fps -> %s\n", opt->audio.c_str(), frames, gen.FrameRate(), opt->out.c_str());
  });
});
}  // namespace
