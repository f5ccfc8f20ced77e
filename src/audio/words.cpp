// GENEA tsv word timings (see words.hpp).
#include "audio/words.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {

namespace {

// A whole field as a finite number >= 0; false otherwise.
bool parse_time(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out) && out >= 0;
}

}  // namespace

std::vector<WordTiming> parse_word_tsv(const std::string& text, const std::string& name) {
  std::vector<WordTiming> words;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = name + ":" + std::to_string(number);
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, '\t');) f.push_back(x);
    if (f.size() != 3) fail(where, "expected start<TAB>end<TAB>word, got " + std::to_string(f.size()) + " field(s)");
    WordTiming w;
    if (!parse_time(f[0], w.start)) fail(where, "start '" + f[0] + "' is not a time in seconds >= 0");
    if (!parse_time(f[1], w.end)) fail(where, "end '" + f[1] + "' is not a time in seconds >= 0");
    if (w.end < w.start) fail(where, "end " + f[1] + " is before start " + f[0]);
    w.word = f[2];
    words.push_back(std::move(w));
  }
  return words;
}

std::vector<WordTiming> read_word_tsv(const std::filesystem::path& path) {
  return parse_word_tsv(read_file(path), path.string());
}

std::string format_word_tsv(const std::vector<WordTiming>& words) {
  std::string out;
  char buf[64];
  for (const WordTiming& w : words) {
    std::snprintf(buf, sizeof buf, "%.3f\t%.3f\t", w.start, w.end);
    out += buf + w.word + "\n";
  }
  return out;
}

std::vector<uint8_t> speech_from_words(const std::vector<WordTiming>& words, int64_t frames, double fps,
                                       double bridge_s) {
  if (frames < 0 || !(fps > 0)) fail("speech_from_words", "need frames >= 0 and fps > 0");
  std::vector<WordTiming> w = words;
  std::sort(w.begin(), w.end(), [](const WordTiming& a, const WordTiming& b) { return a.start < b.start; });
  // Merge words and short gaps into spans, then mark the frames inside them.
  std::vector<std::pair<double, double>> spans;
  for (const WordTiming& x : w) {
    if (!spans.empty() && x.start - spans.back().second < bridge_s) spans.back().second = std::max(spans.back().second, x.end);
    else spans.emplace_back(x.start, x.end);
  }
  std::vector<uint8_t> out(static_cast<size_t>(frames), 0);
  for (const auto& [a, b] : spans) {
    const int64_t f0 = std::max<int64_t>(0, static_cast<int64_t>(std::ceil(a * fps)));
    const int64_t f1 = std::min<int64_t>(frames, static_cast<int64_t>(std::ceil(b * fps)));
    for (int64_t f = f0; f < f1; ++f) out[static_cast<size_t>(f)] = 1;
  }
  return out;
}

}  // namespace transgesture
