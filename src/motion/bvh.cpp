// BVH parsing and writing. The hierarchy is read token by token; the frame block, which is
// almost all of a file, is read line by line with std::from_chars (no streams, no locale).
#include "transgesture/bvh.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {

const char* channel_name(Channel c) {
  static const char* const names[] = {"Xposition", "Yposition", "Zposition",
                                      "Xrotation", "Yrotation", "Zrotation"};
  return names[static_cast<int>(c)];
}

namespace {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

// Whitespace tokenizer that knows the current line, for "file:LINE: what" messages.
class Tokens {
 public:
  Tokens(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  // Next token, or empty at end of input. Afterwards line() is the token's line.
  std::string_view next() {
    skip_space();
    const size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  std::string_view expect(const char* what) {
    std::string_view t = next();
    if (t.empty()) error(std::string("unexpected end of file, expected ") + what);
    return t;
  }
  double number(const char* what) {
    std::string_view t = expect(what);
    double v = 0;
    const char* b = t.data();
    if (*b == '+') ++b;
    auto [p, ec] = std::from_chars(b, t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size() || !std::isfinite(v))
      error(std::string("expected ") + what + ", got '" + std::string(t) + "'");
    return v;
  }
  long integer(const char* what) {
    std::string_view t = expect(what);
    long v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size())
      error(std::string("expected ") + what + ", got '" + std::string(t) + "'");
    return v;
  }
  // Moves to the start of the next line (the frame block is read by lines).
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    if (pos_ < text_.size()) { ++pos_; ++line_; }
  }
  [[noreturn]] void error(const std::string& what) const { fail(source_ + ":" + std::to_string(line_), what); }
  size_t pos() const { return pos_; }
  int line() const { return line_; }
  const std::string& source() const { return source_; }

 private:
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view text_;
  const std::string& source_;
  size_t pos_ = 0;
  int line_ = 1;
};

bool parse_channel(std::string_view t, Channel* c) {
  for (int i = 0; i < 6; ++i)
    if (t == channel_name(static_cast<Channel>(i))) { *c = static_cast<Channel>(i); return true; }
  return false;
}

void read_offset(Tokens& tk, Joint& j) {
  if (tk.expect("OFFSET") != "OFFSET") tk.error("expected OFFSET");
  for (double& v : j.offset) v = tk.number("an OFFSET value");
}

void read_channels(Tokens& tk, Joint& j, int* next_channel) {
  const long n = tk.integer("a channel count");
  if (n < 0 || n > 6) tk.error("channel count " + std::to_string(n) + " is not in 0..6");
  j.first_channel = *next_channel;
  for (long i = 0; i < n; ++i) {
    std::string_view t = tk.expect("a channel name");
    Channel c;
    if (!parse_channel(t, &c)) tk.error("unknown channel '" + std::string(t) + "'");
    for (Channel seen : j.channels)
      if (seen == c) tk.error("channel " + std::string(t) + " repeated in joint " + j.name);
    j.channels.push_back(c);
  }
  *next_channel += static_cast<int>(n);
}

// Reads the body of a joint after its name: "{ OFFSET ... CHANNELS ... children }".
void read_joint(Tokens& tk, Skeleton& sk, int parent, std::string name, int* next_channel, int depth) {
  if (depth > 1000) tk.error("hierarchy nested deeper than 1000 joints");
  const int self = static_cast<int>(sk.joints.size());
  sk.joints.push_back(Joint{});
  sk.joints[self].name = std::move(name);
  sk.joints[self].parent = parent;
  if (tk.expect("'{'") != "{") tk.error("expected '{' after joint " + sk.joints[self].name);
  read_offset(tk, sk.joints[self]);
  std::string_view t = tk.expect("CHANNELS or '}'");
  if (t == "CHANNELS") {
    read_channels(tk, sk.joints[self], next_channel);
    t = tk.expect("JOINT, End Site or '}'");
  } else {
    sk.joints[self].first_channel = *next_channel;
  }
  while (t != "}") {
    if (t == "JOINT") {
      std::string child(tk.expect("a joint name"));
      read_joint(tk, sk, self, std::move(child), next_channel, depth + 1);
    } else if (t == "End") {
      if (tk.expect("Site") != "Site") tk.error("expected 'Site' after 'End'");
      Joint end;
      end.name = sk.joints[self].name + "_Nub";
      end.parent = self;
      end.end_site = true;
      end.first_channel = *next_channel;
      if (tk.expect("'{'") != "{") tk.error("expected '{' after End Site");
      read_offset(tk, end);
      if (tk.expect("'}'") != "}") tk.error("expected '}' closing End Site");
      sk.joints.push_back(std::move(end));
    } else {
      tk.error("expected JOINT, End Site or '}', got '" + std::string(t) + "'");
    }
    t = tk.expect("JOINT, End Site or '}' (unbalanced braces?)");
  }
}

// Parses one frame line of exactly `n` numbers into `out`; [b, e) excludes the newline.
void parse_frame_line(const char* b, const char* e, int n, double* out, const Tokens& tk, int line) {
  const char* p = b;
  for (int i = 0; i < n; ++i) {
    while (p < e && is_space(*p)) ++p;
    if (p == e)
      fail(tk.source() + ":" + std::to_string(line),
           "frame has " + std::to_string(i) + " values, expected " + std::to_string(n) + " (one per channel)");
    if (*p == '+') ++p;
    auto [q, ec] = std::from_chars(p, e, out[i]);
    if (ec != std::errc() || (q < e && !is_space(*q)) || !std::isfinite(out[i])) {
      const char* w = p;
      while (w < e && !is_space(*w)) ++w;
      fail(tk.source() + ":" + std::to_string(line),
           "value " + std::to_string(i + 1) + " is not a finite number: '" + std::string(p, std::min<size_t>(w - p, 40)) + "'");
    }
    p = q;
  }
  while (p < e && is_space(*p)) ++p;
  if (p != e)
    fail(tk.source() + ":" + std::to_string(line),
         "frame has more than " + std::to_string(n) + " values (one per channel expected)");
}

void read_frames(std::string_view text, Tokens& tk, Motion& m) {
  const int n = m.skeleton.NumChannels();
  if (tk.expect("Frames:") != "Frames:") tk.error("expected 'Frames:'");
  const long declared = tk.integer("a frame count");
  if (declared <= 0) tk.error("the file declares " + std::to_string(declared) + " frames; at least 1 is needed");
  if (declared > 100000000) tk.error("implausible frame count " + std::to_string(declared));
  if (tk.expect("'Frame Time:'") != "Frame" || tk.expect("'Time:'") != "Time:") tk.error("expected 'Frame Time:'");
  m.frame_time = tk.number("a frame time");
  if (!(m.frame_time > 0)) tk.error("frame time must be positive");
  tk.skip_line();
  int line = tk.line();
  // Each value takes at least two bytes, which bounds the frames that can really follow:
  // a lying header never makes us reserve more than the file could hold.
  const size_t rest = text.size() - tk.pos();
  const size_t max_possible = n > 0 ? rest / (2 * static_cast<size_t>(n)) + 1 : 1;
  m.values.reserve(std::min<size_t>(declared, max_possible) * n);
  const char* p = text.data() + tk.pos();
  const char* end = text.data() + text.size();
  long frames = 0;
  for (; p < end; ++line) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', end - p));
    if (!eol) eol = end;
    const char* q = p;
    while (q < eol && is_space(*q)) ++q;
    if (q != eol) {  // blank lines are allowed anywhere in the frame block
      if (frames == declared)
        fail(tk.source() + ":" + std::to_string(line), "more frame lines than the declared " + std::to_string(declared));
      const size_t at = m.values.size();
      m.values.resize(at + n);
      parse_frame_line(q, eol, n, m.values.data() + at, tk, line);
      ++frames;
    }
    p = eol + (eol < end ? 1 : 0);
  }
  if (frames != declared)
    fail(tk.source() + ":" + std::to_string(line),
         "file ends after " + std::to_string(frames) + " frames, but 'Frames:' declares " + std::to_string(declared));
  m.num_frames = static_cast<int>(frames);
}

// Numbers read from a file come back unchanged: the shortest exact form is used when it is
// short (at most 12 characters: "92.1", "-0.0164155"); computed values such as 1/3 are
// written with 6 decimals and trailing zeros stripped.
void put_number(std::string& out, double v) {
  char buf[64];
  if (v == 0) v = 0;  // turns -0 into 0
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  if (r.ptr - buf <= 12 && !std::memchr(buf, 'e', r.ptr - buf)) {
    out.append(buf, r.ptr);
    return;
  }
  if (std::fabs(v) >= 1e15) {  // keep huge values in exponent form rather than 300 digits
    out.append(buf, r.ptr);
    return;
  }
  // 6 decimals via integers (much faster than a precision-6 to_chars), trailing zeros stripped.
  long long q = std::llround(v * 1e6);
  if (q < 0) { out += '-'; q = -q; }
  long long whole = q / 1000000, frac = q % 1000000;
  out.append(buf, std::to_chars(buf, buf + sizeof buf, whole).ptr);
  if (frac) {
    char d[7] = {'.', '0', '0', '0', '0', '0', '0'};
    for (int i = 6; i >= 1; --i, frac /= 10) d[i] = static_cast<char>('0' + frac % 10);
    int len = 7;
    while (d[len - 1] == '0') --len;
    out.append(d, len);
  }
}

void write_joint(std::string& out, const Skeleton& sk, const std::vector<std::vector<int>>& children, int j,
                 int depth) {
  const Joint& jt = sk.joints[j];
  const std::string ind(depth, '\t');
  if (jt.end_site) {
    out += ind + "End Site\n" + ind + "{\n";
  } else {
    out += ind + (jt.parent < 0 ? "ROOT " : "JOINT ") + jt.name + "\n" + ind + "{\n";
  }
  out += ind + "\tOFFSET";
  for (double v : jt.offset) { out += ' '; put_number(out, v); }
  out += '\n';
  if (!jt.end_site && !jt.channels.empty()) {
    out += ind + "\tCHANNELS " + std::to_string(jt.channels.size());
    for (Channel c : jt.channels) { out += ' '; out += channel_name(c); }
    out += '\n';
  }
  for (int c : children[j]) write_joint(out, sk, children, c, depth + 1);
  out += ind + "}\n";
}

}  // namespace

Motion parse_bvh(const std::string& text, const std::string& source) {
  Tokens tk(text, source);
  Motion m;
  if (tk.next() != "HIERARCHY") tk.error("expected 'HIERARCHY' at the start of a BVH file");
  int next_channel = 0;
  std::string_view t = tk.expect("ROOT");
  while (t == "ROOT") {
    std::string name(tk.expect("a root name"));
    read_joint(tk, m.skeleton, -1, std::move(name), &next_channel, 0);
    t = tk.expect("MOTION");
  }
  if (m.skeleton.joints.empty()) tk.error("expected ROOT, got '" + std::string(t) + "'");
  if (t == "}") tk.error("unbalanced braces: '}' without a matching '{'");
  if (t != "MOTION") tk.error("expected MOTION after the hierarchy, got '" + std::string(t) + "'");
  if (next_channel == 0) tk.error("the hierarchy declares no channels");
  read_frames(text, tk, m);
  return m;
}

Motion read_bvh(const std::filesystem::path& path) { return parse_bvh(read_file(path), path.string()); }

std::string format_bvh(const Motion& m) {
  const Skeleton& sk = m.skeleton;
  const int n = sk.NumChannels();
  if (m.num_frames < 1 || m.values.size() != static_cast<size_t>(m.num_frames) * n)
    fail("format_bvh", "motion has " + std::to_string(m.values.size()) + " values, expected frames (" +
                std::to_string(m.num_frames) + ", at least 1) x channels (" + std::to_string(n) + ")");
  std::vector<std::vector<int>> children(sk.joints.size());
  for (size_t j = 0; j < sk.joints.size(); ++j)
    if (sk.joints[j].parent >= 0) children[sk.joints[j].parent].push_back(static_cast<int>(j));
  std::string out = "HIERARCHY\n";
  for (size_t j = 0; j < sk.joints.size(); ++j)
    if (sk.joints[j].parent < 0) write_joint(out, sk, children, static_cast<int>(j), 0);
  out += "MOTION\nFrames: " + std::to_string(m.num_frames) + "\nFrame Time: ";
  char buf[64];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, m.frame_time).ptr);  // shortest exact form
  out += '\n';
  out.reserve(out.size() + m.values.size() * 10);
  for (int f = 0; f < m.num_frames; ++f) {
    const double* v = m.Frame(f);
    for (int c = 0; c < n; ++c) {
      if (c) out += ' ';
      put_number(out, v[c]);
    }
    out += '\n';
  }
  return out;
}

void write_bvh(const std::filesystem::path& path, const Motion& motion) {
  write_file_atomic(path, format_bvh(motion));
}

}  // namespace transgesture
