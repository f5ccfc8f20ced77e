// `transgesture bvh info`: what a BVH file holds.
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "registry.hpp"
#include "transgesture/bvh.hpp"

namespace {

void run_info(const std::string& path) {
  const transgesture::Motion m = transgesture::read_bvh(path);
  int joints = 0, ends = 0;
  std::map<std::string, int> layouts;  // channel layout -> number of joints
  for (const transgesture::Joint& j : m.skeleton.joints) {
    if (j.end_site) { ++ends; continue; }
    ++joints;
    std::string l = std::to_string(j.channels.size()) + ":";
    for (transgesture::Channel c : j.channels) l += std::string(" ") + transgesture::channel_name(c);
    ++layouts[l];
  }
  std::printf("file: %s\n", path.c_str());
  std::printf("root: %s\n", m.skeleton.joints.front().name.c_str());
  std::printf("joints: %d (+%d end sites)\n", joints, ends);
  std::printf("channels: %d\n", m.skeleton.NumChannels());
  for (const auto& [l, n] : layouts) std::printf("  %d joints with %s\n", n, l.c_str());
  std::printf("frames: %d\n", m.num_frames);
  std::printf("fps: %.6g (frame time %.9g s)\n", m.FrameRate(), m.frame_time);
  std::printf("duration: %.3f s\n", m.num_frames * m.frame_time);
}

transgesture::cli::Register reg([](CLI::App& app) {
  CLI::App* g = transgesture::cli::group(app, "bvh", "Inspect BVH files");
  auto path = std::make_shared<std::string>();
  CLI::App* info = g->add_subcommand("info", "Print joints, channels, frames, fps and duration");
  info->add_option("input", *path, "BVH file")->required();
  info->callback([path] { run_info(*path); });
});

}  // namespace
