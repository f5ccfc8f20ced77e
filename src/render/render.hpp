// Stick-figure rendering of BVH motion: bones from forward kinematics in an orthographic
// view (Y up; front view looks at the character's front, i.e. from +Z for GENEA), with head
// and hands marked and a camera framing fitted once to the whole clip. Outputs: an MP4
// (raw frames piped to ffmpeg, muxed with audio) or a PNG contact sheet (own encoder).
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture {

// 8-bit RGB image, row major, 3 bytes per pixel.
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  Image() = default;
  Image(int w, int h, uint32_t colour = 0xffffff);
  void fill(uint32_t colour);
  uint8_t* at(int x, int y) { return rgb.data() + 3 * (static_cast<size_t>(y) * width + x); }
  const uint8_t* at(int x, int y) const { return rgb.data() + 3 * (static_cast<size_t>(y) * width + x); }
  uint32_t pixel(int x, int y) const;  // 0xRRGGBB
};

// PNG (8-bit truecolour, stored deflate blocks, CRC-32 and Adler-32 computed here).
std::string encode_png(const Image& image);
void write_png(const std::filesystem::path& path, const Image& image);  // atomic
uint32_t crc32(const uint8_t* data, size_t n, uint32_t crc = 0);
uint32_t adler32(const uint8_t* data, size_t n, uint32_t adler = 1);

// Drawing primitives (anti-aliased by pixel coverage of the distance to the shape).
void draw_line(Image& img, Eigen::Vector2d a, Eigen::Vector2d b, double thickness, uint32_t colour);
void draw_disc(Image& img, Eigen::Vector2d c, double radius, uint32_t colour);
// Embedded 5x7 font: digits, lowercase letters, space and ". : - | /"; others draw as a box.
// (x, y) is the top-left corner; each glyph is 6·scale wide. Returns the drawn width.
int draw_text(Image& img, int x, int y, const std::string& text, int scale, uint32_t colour);
int text_width(const std::string& text, int scale);

enum class View { Front, Side };
View parse_view(const std::string& s);  // "front" | "side", else Error
// "640x480" -> {640, 480}; both even, 64..7680 x 64..4320, else Error naming --size.
std::array<int, 2> parse_size(const std::string& s);

struct RenderColours {
  uint32_t background = 0xf4f4f0, bone = 0x2a3b4c, head = 0xd0402b, left_hand = 0x2f7fd0,
           right_hand = 0x2faa4f, text = 0x202020;
};

struct RenderConfig {
  int width = 640, height = 480;  // video frame / contact-sheet cell is half of each
  View view = View::Front;
  std::string label_left = "generated", label_right = "ground truth";  // compare mode
  int sheet_cols = 4, sheet_rows = 3;
  RenderColours colours;
  void Validate() const;
};

// Draws one or two motions (side by side, sharing one scale) at time t seconds into an image.
// draw() reuses internal buffers: one renderer per thread.
class StickRenderer {
 public:
  // `compare` may be null; both motions must outlive the renderer.
  StickRenderer(const Motion& motion, const Motion* compare, const RenderConfig& config);
  int num_figures() const { return static_cast<int>(figs_.size()); }
  double duration() const;  // of the main motion, num_frames · frame_time
  // Draws the figures at time t (each motion's nearest frame) into `img` (any size).
  void draw(double t, Image& img, bool labels) const;
  // Pixel position of world point p of figure `fig` in an image of size w x h.
  Eigen::Vector2d project(int fig, const Eigen::Vector3d& p, int w, int h) const;
  // World positions of figure `fig`'s joints at time t (FK; end sites included).
  std::vector<Eigen::Vector3d> positions(int fig, double t) const;
  // Joints marked with discs: head, left hand, right hand (-1 when not found by name). The
  // head disc sits at the mean of the head joint and all its descendants (the skull's centre).
  int head_joint(int fig) const { return figs_[fig].head; }
  int left_hand_joint(int fig) const { return figs_[fig].lhand; }
  int right_hand_joint(int fig) const { return figs_[fig].rhand; }
  // Bones below the hand joints (finger chains), drawn thinner in the hand's colour.
  int num_finger_bones(int fig) const;

 private:
  struct Figure {
    const Motion* motion;
    std::vector<std::pair<int, int>> bones;  // (parent, child) joint indices drawn
    std::vector<int> bone_hand;              // per bone: 0 body, 1 left-hand finger, 2 right-hand finger
    int head = -1, lhand = -1, rhand = -1;
    std::vector<int> head_group;             // head joint and its descendants
    Eigen::Vector2d lo, hi;                  // view-plane bounding box over the clip
  };
  Eigen::Vector2d to_plane(const Eigen::Vector3d& p) const;
  int frame_at(const Figure& f, double t) const;
  RenderConfig config_;
  std::vector<Figure> figs_;
  double span_ = 1;  // larger view-plane extent of all figures (world units)
  mutable std::vector<std::unique_ptr<ForwardKinematics>> fk_;  // draw() reuses these buffers
};

// The contact sheet: sheet_cols x sheet_rows evenly spaced frames with time stamps, each cell
// width/2 x height/2 pixels.
Image render_contact_sheet(const Motion& motion, const Motion* compare, const RenderConfig& config);

// Renders the main motion's frames at its frame rate into `out` (.mp4) with ffmpeg, muxing
// `audio` if not empty; written to a temporary sibling, then renamed. Error if ffmpeg is
// missing or fails (with its last stderr line).
void render_video(const std::filesystem::path& out, const Motion& motion, const Motion* compare,
                  const std::filesystem::path& audio, const RenderConfig& config, bool show_progress);

// What the CLI calls: reads the files, picks video or contact sheet by `out`'s extension.
void render_file(const std::filesystem::path& bvh, const std::filesystem::path& audio,
                 const std::filesystem::path& compare_bvh, const std::filesystem::path& out,
                 const RenderConfig& config, bool show_progress);

}  // namespace transgesture
