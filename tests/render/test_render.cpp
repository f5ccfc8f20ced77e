// Rendering: the PNG encoder read back by an independent decoder, figure pixels where FK
// says the joints project, compare mode, the contact sheet, MP4 via ffmpeg, bad input.
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "data/synth.hpp"
#include "motion/skeleton.hpp"
#include "render/render.hpp"
#include "transgesture/audio.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace tg = transgesture;
namespace fs = std::filesystem;

namespace {

// Bitwise CRC-32 and Adler-32, written independently of the encoder's table version.
uint32_t slow_crc(const std::string& s) {
  uint32_t c = 0xffffffffu;
  for (unsigned char b : s) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1)));
  }
  return ~c;
}
uint32_t slow_adler(const std::string& s) {
  uint64_t a = 1, b = 0;
  for (unsigned char x : s) a = (a + x) % 65521, b = (b + a) % 65521;
  return static_cast<uint32_t>(b << 16 | a);
}
uint32_t be32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(s.at(at + i));
  return v;
}

// Minimal PNG reader for what the encoder claims to write: RGB8, stored deflate, filter 0.
tg::Image decode_png(const std::string& png) {
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  size_t at = 8;
  int w = 0, h = 0;
  std::string idat;
  bool end = false;
  while (at < png.size()) {
    const uint32_t len = be32(png, at);
    const std::string type = png.substr(at + 4, 4), data = png.substr(at + 8, len);
    EXPECT_EQ(be32(png, at + 8 + len), slow_crc(type + data)) << type;
    if (type == "IHDR") {
      w = static_cast<int>(be32(data, 0)), h = static_cast<int>(be32(data, 4));
      EXPECT_EQ(data.substr(8, 5), std::string("\x08\x02\x00\x00\x00", 5));
    } else if (type == "IDAT") {
      idat += data;
    } else if (type == "IEND") {
      end = true;
    }
    at += 12 + len;
  }
  EXPECT_TRUE(end);
  EXPECT_EQ((static_cast<unsigned char>(idat[0]) * 256 + static_cast<unsigned char>(idat[1])) % 31, 0);  // zlib FCHECK
  std::string raw;
  size_t p = 2;
  for (bool last = false; !last;) {
    const unsigned char hdr = static_cast<unsigned char>(idat.at(p));
    last = hdr & 1;
    EXPECT_EQ((hdr >> 1) & 3, 0) << "not a stored block";
    const unsigned len = static_cast<unsigned char>(idat[p + 1]) | static_cast<unsigned char>(idat[p + 2]) << 8;
    const unsigned nlen = static_cast<unsigned char>(idat[p + 3]) | static_cast<unsigned char>(idat[p + 4]) << 8;
    EXPECT_EQ(len ^ 0xffffu, nlen);
    raw += idat.substr(p + 5, len);
    p += 5 + len;
  }
  EXPECT_EQ(be32(idat, p), slow_adler(raw));
  tg::Image img(w, h);
  EXPECT_EQ(raw.size(), static_cast<size_t>(h) * (3 * w + 1));
  for (int y = 0; y < h; ++y) {
    EXPECT_EQ(raw[y * (3 * w + 1)], 0);
    std::copy_n(raw.data() + y * (3 * w + 1) + 1, 3 * w, reinterpret_cast<char*>(img.at(0, y)));
  }
  return img;
}

// A take cut to `seconds` (synth takes are at least 3 s long).
tg::SynthTake take(double seconds, int index = 0) {
  tg::SynthConfig c;
  c.take_minutes = 0.05;
  c.sample_rate = 16000;
  tg::SynthTake t = tg::synth_take(c, index, 11 + index);
  t.motion.num_frames = static_cast<int>(std::lround(seconds * c.fps));
  t.motion.values.resize(static_cast<size_t>(t.motion.num_frames) * t.motion.skeleton.NumChannels());
  t.audio.samples.resize(static_cast<size_t>(seconds * c.sample_rate));
  return t;
}

// Mean of the head joint and its descendants, from joint_positions (what the disc marks).
Eigen::Vector3d head_centre(const tg::Motion& m, int frame) {
  const tg::FrameMatrix p = tg::joint_positions(m);
  const int head = m.skeleton.Require("b_head");
  std::vector<bool> in(m.skeleton.joints.size(), false);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t j = 0; j < in.size(); ++j) {
    in[j] = static_cast<int>(j) == head || (m.skeleton.joints[j].parent >= 0 && in[m.skeleton.joints[j].parent]);
    if (in[j]) sum += p.block<1, 3>(frame, 3 * j).transpose(), ++n;
  }
  return sum / n;
}

uint32_t pixel_at(const tg::Image& img, const Eigen::Vector2d& q) {
  return img.pixel(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
}

int non_background(const tg::Image& img, int x0, int x1, int y0, uint32_t bg) {
  int n = 0;
  for (int y = y0; y < img.height; ++y)
    for (int x = x0; x < x1; ++x) n += img.pixel(x, y) != bg;
  return n;
}

}  // namespace

TEST(Png, ChecksumsMatchKnownValues) {
  const std::string s = "123456789";
  EXPECT_EQ(tg::crc32(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0xCBF43926u);
  const std::string w = "Wikipedia";
  EXPECT_EQ(tg::adler32(reinterpret_cast<const uint8_t*>(w.data()), w.size()), 0x11E60398u);
}

TEST(Png, EncodesPixelsThatDecodeBack) {
  tg::Image img(203, 150);  // 91k bytes of rows: two stored blocks
  uint32_t x = 12345;
  for (uint8_t& b : img.rgb) b = static_cast<uint8_t>((x = x * 1103515245u + 12345u) >> 24);
  const tg::Image back = decode_png(tg::encode_png(img));
  EXPECT_EQ(back.width, 203);
  EXPECT_EQ(back.height, 150);
  EXPECT_EQ(back.rgb, img.rgb);
  EXPECT_THROW(tg::encode_png(tg::Image()), tg::Error);
}

TEST(Renderer, FigurePixelsWhereJointsProject) {
  const tg::Motion m = take(2).motion;
  const tg::RenderConfig cfg;
  const tg::StickRenderer r(m, nullptr, cfg);
  tg::Image img(640, 480);
  const int f = 20;
  r.draw(f * m.frame_time, img, true);
  EXPECT_EQ(pixel_at(img, r.project(0, head_centre(m, f), 640, 480)), cfg.colours.head);
  const tg::FrameMatrix p = tg::joint_positions(m);
  auto at = [&](const char* name) {
    const int j = m.skeleton.Require(name);
    return r.project(0, p.block<1, 3>(f, 3 * j).transpose(), 640, 480);
  };
  EXPECT_EQ(pixel_at(img, at("b_l_wrist")), cfg.colours.left_hand);
  EXPECT_EQ(pixel_at(img, at("b_r_wrist")), cfg.colours.right_hand);
  EXPECT_EQ(pixel_at(img, (at("b_l_forearm") + at("b_l_arm")) / 2), cfg.colours.bone);  // mid upper arm
  EXPECT_EQ(img.pixel(3, 3), cfg.colours.background);
  EXPECT_EQ(img.pixel(636, 470), cfg.colours.background);
  // Front view: the character's left (+X) is on the viewer's right; up is up.
  EXPECT_GT(at("b_l_wrist").x(), at("b_r_wrist").x());
  EXPECT_LT(at("b_head").y(), at("b_root").y());
}

TEST(Renderer, ProjectionAxesAndFixedFramingOverTheClip) {
  const tg::Motion m = take(2).motion;
  for (tg::View v : {tg::View::Front, tg::View::Side}) {
    tg::RenderConfig cfg;
    cfg.view = v;
    const tg::StickRenderer r(m, nullptr, cfg);
    const Eigen::Vector3d o(0, 100, 0);
    const Eigen::Vector2d q0 = r.project(0, o, 640, 480);
    const Eigen::Vector2d dx = r.project(0, o + Eigen::Vector3d::UnitX(), 640, 480) - q0;
    const Eigen::Vector2d dy = r.project(0, o + Eigen::Vector3d::UnitY(), 640, 480) - q0;
    const Eigen::Vector2d dz = r.project(0, o + Eigen::Vector3d::UnitZ(), 640, 480) - q0;
    EXPECT_LT(dy.y(), 0);
    EXPECT_NEAR(dy.x(), 0, 1e-12);
    if (v == tg::View::Front) {
      EXPECT_GT(dx.x(), 0);
      EXPECT_NEAR(dz.norm(), 0, 1e-12);
    } else {  // from the character's right: its front (+Z) points right
      EXPECT_GT(dz.x(), 0);
      EXPECT_NEAR(dx.norm(), 0, 1e-12);
    }
    const tg::FrameMatrix p = tg::joint_positions(m);
    for (int f = 0; f < m.num_frames; ++f)
      for (Eigen::Index j = 1; j < p.cols() / 3; ++j) {  // every joint but the world root
        const Eigen::Vector2d q = r.project(0, p.block<1, 3>(f, 3 * j).transpose(), 640, 480);
        ASSERT_TRUE(q.x() > 0 && q.x() < 640 && q.y() > 40 && q.y() < 480) << "frame " << f << " joint " << j;
      }
  }
}

TEST(Renderer, CompareModeDrawsTwoLabelledFigures) {
  const tg::Motion a = take(2, 0).motion, b = take(2, 1).motion;
  const tg::RenderConfig cfg;
  const tg::StickRenderer r(a, &b, cfg);
  ASSERT_EQ(r.num_figures(), 2);
  tg::Image img(640, 480);
  r.draw(0.5, img, true);
  const int band = 48;
  EXPECT_GT(non_background(img, 0, 318, band, cfg.colours.background), 1000);
  EXPECT_GT(non_background(img, 322, 640, band, cfg.colours.background), 1000);
  const Eigen::Vector2d h0 = r.project(0, head_centre(a, 15), 640, 480), h1 = r.project(1, head_centre(b, 15), 640, 480);
  EXPECT_LT(h0.x(), 320);
  EXPECT_GT(h1.x(), 320);
  EXPECT_EQ(pixel_at(img, h1), cfg.colours.head);
  int text_left = 0, text_right = 0;  // label pixels in the top strip
  for (int y = 0; y < band; ++y)
    for (int x = 0; x < 640; ++x)
      if (img.pixel(x, y) == cfg.colours.text) (x < 320 ? text_left : text_right)++;
  EXPECT_GT(text_left, 20);
  EXPECT_GT(text_right, text_left);  // "ground truth" has more letters than "generated"
}

TEST(Renderer, ContactSheetPngDecodes) {
  const tg::Motion m = take(2).motion;
  const fs::path dir = fs::temp_directory_path() / "tg_render_sheet";
  fs::create_directories(dir);
  tg::write_bvh(dir / "a.bvh", m);
  tg::render_file(dir / "a.bvh", {}, {}, dir / "sheet.png", {}, false);
  const tg::Image img = decode_png(tg::read_file(dir / "sheet.png"));
  ASSERT_EQ(img.width, 4 * 320);
  ASSERT_EQ(img.height, 3 * 240);
  const tg::RenderConfig cfg;
  for (int cell = 0; cell < 12; ++cell) {  // every cell holds a figure with a head disc
    int head = 0;
    for (int y = (cell / 4) * 240; y < (cell / 4 + 1) * 240; ++y)
      for (int x = (cell % 4) * 320; x < (cell % 4 + 1) * 320; ++x) head += img.pixel(x, y) == cfg.colours.head;
    EXPECT_GT(head, 30) << "cell " << cell;
  }
}

namespace {
std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[256];
  while (fgets(buf, sizeof buf, p)) out += buf;
  pclose(p);
  return out;
}
}  // namespace

TEST(RenderVideo, Mp4HasFramesSizeAndAudio) {
  ASSERT_EQ(std::system("command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null"), 0)
      << "ffmpeg/ffprobe not on PATH: install them (scripts/setup does)";
  const tg::SynthTake t = take(2);
  ASSERT_EQ(t.motion.num_frames, 60);
  const fs::path dir = fs::temp_directory_path() / "tg_render_video";
  fs::remove_all(dir);
  fs::create_directories(dir);
  tg::write_bvh(dir / "a.bvh", t.motion);
  tg::write_wav(dir / "a.wav", t.audio);
  const std::string cli = TG_CLI_PATH;
  ASSERT_EQ(std::system((cli + " render --bvh " + (dir / "a.bvh").string() + " --audio " + (dir / "a.wav").string() +
                         " --compare " + (dir / "a.bvh").string() + " --size 320x240 --out " +
                         (dir / "v.mp4").string() + " 2>/dev/null >/dev/null").c_str()),
            0);
  const std::string probe = "ffprobe -v error -count_frames -show_entries stream=codec_type,width,height,nb_read_frames "
                            "-of csv=p=0 " + (dir / "v.mp4").string();
  const std::string info = run(probe);
  EXPECT_NE(info.find("video,320,240,60"), std::string::npos) << info;
  EXPECT_NE(info.find("audio"), std::string::npos) << info;
  for (const auto& e : fs::directory_iterator(dir))  // no temporary left behind
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  // ffmpeg failing (unreadable audio) is an Error quoting it, and leaves no output.
  try {
    tg::render_video(dir / "bad.mp4", t.motion, nullptr, dir / "missing.wav", {}, false);
    ADD_FAILURE() << "no error";
  } catch (const tg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("ffmpeg failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("missing.wav"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "bad.mp4"));
}

TEST(RenderErrors, BadInputIsAnError) {
  for (const char* s : {"640", "641x480", "0x0", "abcxdef", "640x480x", "100000x480", "-640x480"})
    EXPECT_THROW(tg::parse_size(s), tg::Error) << s;
  EXPECT_EQ(tg::parse_size("320x240"), (std::array<int, 2>{320, 240}));
  EXPECT_THROW(tg::parse_view("top"), tg::Error);
  EXPECT_EQ(tg::parse_view("side"), tg::View::Side);
  const fs::path dir = fs::temp_directory_path() / "tg_render_errors";
  fs::create_directories(dir);
  EXPECT_THROW(tg::render_file(dir / "missing.bvh", {}, {}, dir / "o.png", {}, false), tg::Error);
  tg::write_bvh(dir / "a.bvh", take(1).motion);
  EXPECT_THROW(tg::render_file(dir / "a.bvh", {}, {}, dir / "o.gif", {}, false), tg::Error);
  EXPECT_THROW(tg::render_file(dir / "a.bvh", dir / "missing.wav", {}, dir / "o.mp4", {}, false), tg::Error);
  EXPECT_THROW(tg::render_file(dir / "a.bvh", {}, dir / "missing.bvh", dir / "o.png", {}, false), tg::Error);
  const std::string cli = std::string(TG_CLI_PATH) + " render --bvh " + (dir / "a.bvh").string();
  EXPECT_NE(std::system((cli + " --out " + (dir / "o.png").string() + " --view top 2>/dev/null").c_str()), 0);
  EXPECT_NE(std::system((cli + " --out " + (dir / "o.png").string() + " --size 12 2>/dev/null").c_str()), 0);
  EXPECT_NE(std::system((cli + " --out " + (dir / "o.avi").string() + " 2>/dev/null").c_str()), 0);
  EXPECT_FALSE(fs::exists(dir / "o.png"));
  // No ffmpeg on PATH: a clear error, no output.
  const fs::path err = dir / "err.txt";
  EXPECT_NE(std::system(("PATH=/nonexistent " + cli + " --out " + (dir / "o.mp4").string() + " 2> " + err.string()).c_str()), 0);
  EXPECT_NE(tg::read_file(err).find("ffmpeg not found"), std::string::npos) << tg::read_file(err);
  EXPECT_FALSE(fs::exists(dir / "o.mp4"));
}

TEST(Renderer, DrawsFingerChainsThinInTheHandColours) {
  const tg::Motion m = take(2).motion;
  const tg::RenderConfig cfg;
  const tg::StickRenderer r(m, nullptr, cfg);
  EXPECT_EQ(r.num_finger_bones(0), 42);  // per hand: thumb0-3 + end, 4 fingers x (3 + end)
  tg::Image img(1280, 960);
  const int f = 30;
  r.draw(f * m.frame_time, img, false);
  const tg::FrameMatrix p = tg::joint_positions(m);
  auto at = [&](const char* name) {
    const int j = m.skeleton.Require(name);
    return r.project(0, p.block<1, 3>(f, 3 * j).transpose(), 1280, 960);
  };
  // The middle of a finger's second bone is drawn in its hand's colour.
  EXPECT_EQ(pixel_at(img, (at("b_l_middle2") + at("b_l_middle3")) / 2), cfg.colours.left_hand);
  EXPECT_EQ(pixel_at(img, (at("b_r_middle2") + at("b_r_middle3")) / 2), cfg.colours.right_hand);
}
