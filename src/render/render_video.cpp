// MP4 output through ffmpeg (run as a program, raw RGB24 frames on its stdin) and the
// file-level entry point used by the CLI.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "render/render.hpp"
#include "transgesture/audio.hpp"
#include "transgesture/error.hpp"
#include "util/progress.hpp"

namespace transgesture {

namespace fs = std::filesystem;

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && access((fs::path(dir) / program).c_str(), X_OK) == 0) return true;
  return false;
}

std::string last_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last.empty() ? "(no message)" : last;
}

// Ignores SIGPIPE while writing to ffmpeg, so its early exit is an error, not our death.
struct IgnoreSigpipe {
  struct sigaction old {};
  IgnoreSigpipe() {
    struct sigaction sa {};
    sa.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &sa, &old);
  }
  ~IgnoreSigpipe() { sigaction(SIGPIPE, &old, nullptr); }
};

std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

void render_video(const fs::path& out, const Motion& motion, const Motion* compare, const fs::path& audio,
                  const RenderConfig& config, bool show_progress) {
  config.Validate();
  if (!on_path("ffmpeg")) fail(out.string(), "ffmpeg not found on PATH; install it (scripts/setup does) to render video");
  const StickRenderer renderer(motion, compare, config);
  const std::string tag = std::to_string(getpid());
  const std::string stem = out.stem().string();  // named: "." + a temporary warns falsely (GCC 12 -Wrestrict)
  const fs::path tmp = out.parent_path() / ("." + stem + ".tmp" + tag + ".mp4");
  const fs::path log = fs::temp_directory_path() / ("transgesture_ffmpeg_" + tag + ".log");
  char fps[32];
  std::snprintf(fps, sizeof fps, "%.9g", motion.FrameRate());
  std::string cmd = "ffmpeg -hide_banner -loglevel error -nostdin -f rawvideo -pix_fmt rgb24 -s " +
                    std::to_string(config.width) + "x" + std::to_string(config.height) + " -r " + fps + " -i -";
  if (!audio.empty()) cmd += " -i " + shell_quote(audio.string());
  cmd += " -c:v libx264 -pix_fmt yuv420p";
  if (!audio.empty()) cmd += " -c:a aac -shortest";
  cmd += " -y " + shell_quote(tmp.string()) + " 2> " + shell_quote(log.string());
  auto cleanup = [&] {
    std::error_code ec;
    fs::remove(tmp, ec);
    fs::remove(log, ec);
  };
  IgnoreSigpipe guard;
  FILE* pipe = popen(cmd.c_str(), "w");
  if (!pipe) fail(out.string(), "cannot start ffmpeg");
  Image img(config.width, config.height);
  Progress progress("render", static_cast<size_t>(motion.num_frames), "frames");
  progress.quiet = !show_progress;
  bool write_ok = true;
  for (int f = 0; f < motion.num_frames && write_ok; ++f) {
    renderer.draw(f * motion.frame_time, img, true);
    write_ok = std::fwrite(img.rgb.data(), 1, img.rgb.size(), pipe) == img.rgb.size();
    progress.advance();
  }
  const int status = pclose(pipe);
  progress.finish();
  if (!write_ok || status != 0) {
    const std::string msg = last_line(log);
    cleanup();
    fail(out.string(), "ffmpeg failed (exit status " + std::to_string(status) + "): " + msg);
  }
  std::error_code ec;
  fs::rename(tmp, out, ec);
  if (ec) {
    cleanup();
    fail(out.string(), "cannot rename temporary video into place: " + ec.message());
  }
  fs::remove(log, ec);
}

void render_file(const fs::path& bvh, const fs::path& audio, const fs::path& compare_bvh, const fs::path& out,
                 const RenderConfig& config, bool show_progress) {
  config.Validate();
  const std::string ext = lower_ext(out);
  if (ext != ".mp4" && ext != ".png")
    fail(out.string(), "unknown output extension '" + ext + "' (use .mp4 for video or .png for a contact sheet)");
  const Motion motion = read_bvh(bvh);
  Motion compare;
  if (!compare_bvh.empty()) compare = read_bvh(compare_bvh);
  const Motion* cmp = compare_bvh.empty() ? nullptr : &compare;
  if (ext == ".png") {
    write_png(out, render_contact_sheet(motion, cmp, config));
    return;
  }
  if (!audio.empty()) read_audio(audio);  // a clear Error for a missing or unreadable file
  render_video(out, motion, cmp, audio, config, show_progress);
}

}  // namespace transgesture
