// `transgesture render`: a stick-figure MP4 (muxed with audio) or PNG contact sheet of a BVH,
// optionally side by side with ground truth.
#include <cstdio>
#include <memory>
#include <string>

#include "registry.hpp"
#include "render/render.hpp"

namespace {

struct Args {
  std::string bvh, audio, out, compare, view = "front", size = "640x480";
};

void run(const Args& a) {
  transgesture::RenderConfig config;
  const auto wh = transgesture::parse_size(a.size);
  config.width = wh[0];
  config.height = wh[1];
  config.view = transgesture::parse_view(a.view);
  transgesture::render_file(a.bvh, a.audio, a.compare, a.out, config, true);
  std::printf("wrote %s\n", a.out.c_str());
}

transgesture::cli::Register reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand("render", "Draw a BVH as a stick figure: MP4 video (ffmpeg) or PNG contact sheet");
  c->add_option("--bvh", a->bvh, "BVH file to draw")->required();
  c->add_option("--audio", a->audio, "Audio to mux into the video");
  c->add_option("--out", a->out, "Output .mp4 (video) or .png (contact sheet of 12 frames)")->required();
  c->add_option("--compare", a->compare, "Ground-truth BVH drawn beside it (labels: generated | ground truth)");
  c->add_option("--view", a->view, "front (default) or side");
  c->add_option("--size", a->size, "Video frame size WIDTHxHEIGHT (default 640x480; sheet cells are half)");
  c->callback([a] { run(*a); });
});

}  // namespace
