// Progress for long work: a bar with rate and ETA on a terminal, plain lines otherwise
// (logs, CI). Thread-safe: workers may call advance() concurrently.
#pragma once
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <mutex>
#include <string>

namespace transgesture {

class Progress {
 public:
  // `total` units of work named `unit` (e.g. "takes", "frames"); output goes to `out`.
  Progress(std::string label, size_t total, std::string unit, FILE* out = stderr);
  ~Progress();
  void advance(size_t n = 1);
  void set_note(const std::string& note);  // e.g. the current loss
  void finish();
  bool quiet = false;

 private:
  void draw(bool final_line);
  std::string label_, unit_, note_;
  size_t total_, done_ = 0;
  FILE* out_;
  bool tty_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
  int last_percent_logged_ = -1;
  std::mutex mu_;
};

}  // namespace transgesture
