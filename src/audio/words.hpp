// Word timings in the GENEA 2022 tsv format: one word per line, `start<TAB>end<TAB>word`,
// times in seconds, no header (blank lines are allowed). docs/audio.md.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace transgesture {

struct WordTiming {
  double start = 0, end = 0;  // seconds, 0 <= start <= end
  std::string word;
};

// Parses tsv text; a malformed line (not three tab-separated fields, a time that is not a
// finite number, negative, or end < start) is an Error naming `name`:line.
std::vector<WordTiming> parse_word_tsv(const std::string& text, const std::string& name);
std::vector<WordTiming> read_word_tsv(const std::filesystem::path& path);
// The tsv text of `words` (times with millisecond precision, as GENEA's files).
std::string format_word_tsv(const std::vector<WordTiming>& words);

// Per-frame speech activity (1 = speech) of `frames` frames at `fps`: frame f (time f / fps)
// is speech when it lies inside a word, or inside a gap between words shorter than
// `bridge_s` (pauses between words within a phrase, like the VAD's hangover).
std::vector<uint8_t> speech_from_words(const std::vector<WordTiming>& words, int64_t frames, double fps,
                                       double bridge_s = 0.25);

}  // namespace transgesture
