#include "render/render.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

Image::Image(int w, int h, uint32_t colour) : width(w), height(h), rgb(3ull * w * h) { fill(colour); }

void Image::fill(uint32_t c) {
  for (size_t i = 0; i + 2 < rgb.size(); i += 3)
    rgb[i] = static_cast<uint8_t>(c >> 16), rgb[i + 1] = static_cast<uint8_t>(c >> 8), rgb[i + 2] = static_cast<uint8_t>(c);
}

uint32_t Image::pixel(int x, int y) const {
  const uint8_t* p = at(x, y);
  return (uint32_t{p[0]} << 16) | (uint32_t{p[1]} << 8) | p[2];
}

namespace {

void blend(Image& img, int x, int y, uint32_t c, double a) {
  uint8_t* p = img.at(x, y);
  const double cs[3] = {double((c >> 16) & 0xff), double((c >> 8) & 0xff), double(c & 0xff)};
  for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(std::lround(p[k] * (1 - a) + cs[k] * a));
}

// Pixels (centres at integer coordinates) within `r` + 1 of the segment a-b get coverage
// clamp(r + 0.5 − distance, 0, 1): a capsule with a one-pixel soft edge.
void draw_capsule(Image& img, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double r, uint32_t c) {
  if (!a.allFinite() || !b.allFinite()) return;
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - r - 1)));
  const int x1 = std::min(img.width - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + r + 1)));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - r - 1)));
  const int y1 = std::min(img.height - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + r + 1)));
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double reach = r + 1;
  for (int y = y0; y <= y1; ++y) {
    // Only the part of the segment within `reach` of this row can cover its pixels.
    double t0 = 0, t1 = 1;
    if (std::abs(ab.y()) > 1e-12) {
      t0 = (y - reach - a.y()) / ab.y(), t1 = (y + reach - a.y()) / ab.y();
      if (t0 > t1) std::swap(t0, t1);
      t0 = std::max(t0, 0.0), t1 = std::min(t1, 1.0);
      if (t0 > t1) continue;
    } else if (std::abs(a.y() - y) > reach) {
      continue;
    }
    const double xa = a.x() + t0 * ab.x(), xb = a.x() + t1 * ab.x();
    const int xs = std::max(x0, static_cast<int>(std::floor(std::min(xa, xb) - reach)));
    const int xe = std::min(x1, static_cast<int>(std::ceil(std::max(xa, xb) + reach)));
    for (int x = xs; x <= xe; ++x) {
      const Eigen::Vector2d p(x, y);
      const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const double cov = std::clamp(r + 0.5 - (p - a - t * ab).norm(), 0.0, 1.0);
      if (cov > 0) blend(img, x, y, c, cov);
    }
  }
}

std::string lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

// First joint whose lower-cased name equals one of `exact`, else contains one of `part`.
int find_marker(const Skeleton& s, std::initializer_list<const char*> exact, std::initializer_list<const char*> part) {
  for (const char* e : exact)
    for (size_t i = 0; i < s.joints.size(); ++i)
      if (!s.joints[i].end_site && lower(s.joints[i].name) == e) return static_cast<int>(i);
  for (const char* p : part)
    for (size_t i = 0; i < s.joints.size(); ++i)
      if (!s.joints[i].end_site && lower(s.joints[i].name).find(p) != std::string::npos) return static_cast<int>(i);
  return -1;
}

// Per bone: 1 (2) when its child lies below the left (right) hand joint, else 0.
std::vector<int> finger_bones(const Skeleton& s, const std::vector<std::pair<int, int>>& bones, int lhand, int rhand) {
  std::vector<int> side(s.joints.size(), 0);
  for (size_t i = 0; i < s.joints.size(); ++i) {  // parents precede children
    const int p = s.joints[i].parent;
    if (p < 0) continue;
    if (p == lhand) side[i] = 1;
    else if (p == rhand) side[i] = 2;
    else side[i] = side[p];
  }
  std::vector<int> out;
  for (const auto& b : bones) out.push_back(side[b.second]);
  return out;
}

}  // namespace

void draw_line(Image& img, Eigen::Vector2d a, Eigen::Vector2d b, double thickness, uint32_t colour) {
  draw_capsule(img, a, b, thickness / 2, colour);
}

void draw_disc(Image& img, Eigen::Vector2d c, double radius, uint32_t colour) { draw_capsule(img, c, c, radius, colour); }

View parse_view(const std::string& s) {
  if (s == "front") return View::Front;
  if (s == "side") return View::Side;
  fail("--view", "'" + s + "' is not a view (front, side)");
}

std::array<int, 2> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &tail) != 2)
    fail("--size", "'" + s + "' is not WIDTHxHEIGHT (e.g. 640x480)");
  if (w < 64 || h < 64 || w > 7680 || h > 4320) fail("--size", "'" + s + "' must be within 64x64 .. 7680x4320");
  if (w % 2 || h % 2) fail("--size", "'" + s + "': width and height must be even (H.264 yuv420p)");
  return {w, h};
}

void RenderConfig::Validate() const {
  if (width < 64 || height < 64 || width > 7680 || height > 4320 || width % 2 || height % 2)
    fail("RenderConfig.width/height", "must be even and within 64x64 .. 7680x4320");
  if (sheet_cols < 1 || sheet_rows < 1 || sheet_cols * sheet_rows > 100)
    fail("RenderConfig.sheet_cols/sheet_rows", "must be >= 1 with at most 100 cells");
}

StickRenderer::StickRenderer(const Motion& motion, const Motion* compare, const RenderConfig& config)
    : config_(config) {
  config_.Validate();
  for (const Motion* m : {&motion, compare}) {
    if (!m) continue;
    if (m->num_frames < 1) fail("render", "motion has no frames");
    Figure f;
    f.motion = m;
    const Skeleton& s = m->skeleton;
    int root_children = 0;
    for (const Joint& j : s.joints) root_children += j.parent == 0;
    for (size_t i = 1; i < s.joints.size(); ++i) {
      // A root with a single child is a world/placement node, not a body part.
      if (s.joints[i].parent == 0 && root_children == 1) continue;
      if (s.joints[i].parent >= 0) f.bones.emplace_back(s.joints[i].parent, static_cast<int>(i));
    }
    f.head = find_marker(s, {"b_head", "head"}, {"head"});
    if (f.head >= 0) {
      f.head_group.push_back(f.head);
      for (size_t i = f.head + 1; i < s.joints.size(); ++i)  // parents precede children
        if (std::find(f.head_group.begin(), f.head_group.end(), s.joints[i].parent) != f.head_group.end())
          f.head_group.push_back(static_cast<int>(i));
    }
    // The face's bones would clutter the head disc.
    std::erase_if(f.bones, [&](const std::pair<int, int>& b) {
      return b.second != f.head && std::find(f.head_group.begin(), f.head_group.end(), b.second) != f.head_group.end();
    });
    f.lhand = find_marker(s, {"b_l_wrist", "lefthand", "left_hand", "l_hand", "leftwrist"}, {"lefthand", "l_wrist", "left_wrist"});
    f.rhand = find_marker(s, {"b_r_wrist", "righthand", "right_hand", "r_hand", "rightwrist"}, {"righthand", "r_wrist", "right_wrist"});
    f.bone_hand = finger_bones(s, f.bones, f.lhand, f.rhand);
    f.lo = Eigen::Vector2d::Constant(INFINITY);
    f.hi = Eigen::Vector2d::Constant(-INFINITY);
    ForwardKinematics fk(s);
    for (int t = 0; t < m->num_frames; ++t) {
      fk.compute(m->Frame(t));
      auto grow = [&](int j) {
        const Eigen::Vector2d q = to_plane(fk.positions()[j]);
        f.lo = f.lo.cwiseMin(q);
        f.hi = f.hi.cwiseMax(q);
      };
      for (const auto& [p, c] : f.bones) grow(p), grow(c);
      for (int j : f.head_group) grow(j);
    }
    if (f.bones.empty()) f.lo = f.hi = Eigen::Vector2d::Zero();
    if (!f.lo.allFinite() || !f.hi.allFinite()) fail("render", "joint positions are not finite");
    figs_.push_back(std::move(f));
    fk_.push_back(std::make_unique<ForwardKinematics>(s));
  }
  span_ = 1e-9;
  for (const Figure& f : figs_) span_ = std::max(span_, (f.hi - f.lo).maxCoeff());
}

int StickRenderer::num_finger_bones(int fig) const {
  const auto& h = figs_[fig].bone_hand;
  return static_cast<int>(std::count_if(h.begin(), h.end(), [](int x) { return x != 0; }));
}

double StickRenderer::duration() const { return figs_[0].motion->num_frames * figs_[0].motion->frame_time; }

Eigen::Vector2d StickRenderer::to_plane(const Eigen::Vector3d& p) const {
  // Front: viewer at +Z looking at −Z, so the character's left (+X) is on the right.
  // Side: viewer at the character's right (−X) looking at +X, so its front (+Z) is on the right.
  return config_.view == View::Front ? Eigen::Vector2d(p.x(), p.y()) : Eigen::Vector2d(p.z(), p.y());
}

int StickRenderer::frame_at(const Figure& f, double t) const {
  const double k = std::round(t / f.motion->frame_time);
  return static_cast<int>(std::clamp(k, 0.0, static_cast<double>(f.motion->num_frames - 1)));
}

Eigen::Vector2d StickRenderer::project(int fig, const Eigen::Vector3d& p, int w, int h) const {
  const Figure& f = figs_[fig];
  const double band = std::max(12, h / 10);  // top strip for labels and time stamps
  const double pw = static_cast<double>(w) / num_figures(), ph = h - band;
  double maxw = 1e-9, maxh = 1e-9;
  for (const Figure& g : figs_) maxw = std::max(maxw, g.hi.x() - g.lo.x()), maxh = std::max(maxh, g.hi.y() - g.lo.y());
  const double scale = std::min(0.88 * pw / maxw, 0.88 * ph / maxh);
  const Eigen::Vector2d q = to_plane(p), mid = (f.lo + f.hi) / 2;
  return {pw * (fig + 0.5) + (q.x() - mid.x()) * scale, band + ph / 2 - (q.y() - mid.y()) * scale};
}

std::vector<Eigen::Vector3d> StickRenderer::positions(int fig, double t) const {
  const Figure& f = figs_[fig];
  ForwardKinematics fk(f.motion->skeleton);
  fk.compute(f.motion->Frame(frame_at(f, t)));
  return fk.positions();
}

void StickRenderer::draw(double t, Image& img, bool labels) const {
  const RenderColours& col = config_.colours;
  img.fill(col.background);
  const double unit = std::min(img.width / num_figures(), img.height) / 480.0;
  const double bone_w = std::max(1.5, 5.0 * unit), head_r = std::max(3.0, 18.0 * unit),
               hand_r = std::max(2.0, 7.0 * unit);
  for (int k = 0; k < num_figures(); ++k) {
    const Figure& f = figs_[k];
    fk_[k]->compute(f.motion->Frame(frame_at(f, t)));
    const std::vector<Eigen::Vector3d>& pos = fk_[k]->positions();
    auto px = [&](int j) { return project(k, pos[j], img.width, img.height); };
    const uint32_t hand_col[3] = {col.bone, col.left_hand, col.right_hand};
    bool fingers[3] = {false, false, false};
    for (int pass = 0; pass < 2; ++pass)  // fingers last, in front of the body
      for (size_t b = 0; b < f.bones.size(); ++b) {
        const int h = f.bone_hand[b];
        if ((h != 0) != (pass == 1)) continue;
        fingers[h] = true;
        draw_line(img, px(f.bones[b].first), px(f.bones[b].second), h ? std::max(1.0, 0.35 * bone_w) : bone_w, hand_col[h]);
      }
    // With fingers, a smaller disc leaves them visible.
    if (f.lhand >= 0) draw_disc(img, px(f.lhand), fingers[1] ? 0.5 * hand_r : hand_r, col.left_hand);
    if (f.rhand >= 0) draw_disc(img, px(f.rhand), fingers[2] ? 0.5 * hand_r : hand_r, col.right_hand);
    if (f.head >= 0) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int j : f.head_group) c += pos[j];
      draw_disc(img, project(k, c / static_cast<double>(f.head_group.size()), img.width, img.height), head_r, col.head);
    }
  }
  if (labels && num_figures() == 2) {
    const int scale = std::max(1, img.height / 240), pw = img.width / 2;
    const std::string names[2] = {config_.label_left, config_.label_right};
    for (int k = 0; k < 2; ++k)
      draw_text(img, pw * k + (pw - text_width(names[k], scale)) / 2, 3 * scale, names[k], scale, col.text);
    for (int y = 0; y < img.height; ++y) blend(img, pw, y, col.text, 0.3);  // divider
  }
}

Image render_contact_sheet(const Motion& motion, const Motion* compare, const RenderConfig& config) {
  const StickRenderer r(motion, compare, config);
  const int cw = config.width / 2, ch = config.height / 2, cells = config.sheet_cols * config.sheet_rows;
  Image sheet(cw * config.sheet_cols, ch * config.sheet_rows, config.colours.background);
  Image cell(cw, ch);
  const int n = std::min(cells, motion.num_frames);
  const double last = (motion.num_frames - 1) * motion.frame_time;
  for (int i = 0; i < n; ++i) {
    const double t = n > 1 ? last * i / (n - 1) : 0.0;
    r.draw(t, cell, true);
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.2f s", t);
    const int scale = std::max(1, ch / 240);
    draw_text(cell, 3 * scale, ch - 10 * scale, stamp, scale, config.colours.text);
    for (int x = 0; x < cw; ++x) blend(cell, x, ch - 1, 0x000000, 0.35);  // grid lines
    for (int y = 0; y < ch; ++y) blend(cell, cw - 1, y, 0x000000, 0.35);
    const int ox = (i % config.sheet_cols) * cw, oy = (i / config.sheet_cols) * ch;
    for (int y = 0; y < ch; ++y) std::copy_n(cell.at(0, y), 3 * cw, sheet.at(ox, oy + y));
  }
  return sheet;
}

}  // namespace transgesture
