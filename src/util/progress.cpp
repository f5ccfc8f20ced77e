#include "util/progress.hpp"

#include <unistd.h>

namespace transgesture {

Progress::Progress(std::string label, size_t total, std::string unit, FILE* out)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), out_(out),
      tty_(isatty(fileno(out)) != 0), start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::advance(size_t n) {
  std::lock_guard<std::mutex> lock(mu_);
  done_ += n;
  const auto now = std::chrono::steady_clock::now();
  // Terminals redraw at most 10 times a second; logs get a line every 10%.
  if (tty_ && now - last_draw_ > std::chrono::milliseconds(100)) {
    last_draw_ = now;
    draw(false);
  } else if (!tty_ && total_ > 0) {
    const int pct = static_cast<int>(100.0 * done_ / total_) / 10 * 10;
    if (pct > last_percent_logged_ && done_ < total_) {
      last_percent_logged_ = pct;
      draw(false);
    }
  }
}

void Progress::set_note(const std::string& note) {
  std::lock_guard<std::mutex> lock(mu_);
  note_ = note;
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  finished_ = true;
  draw(true);
}

void Progress::draw(bool final_line) {
  if (quiet) return;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = secs > 0 ? done_ / secs : 0.0;
  const double frac = total_ ? static_cast<double>(done_) / total_ : 1.0;
  const double eta = rate > 0 && total_ > done_ ? (total_ - done_) / rate : 0.0;
  char stats[160];
  std::snprintf(stats, sizeof stats, "%zu/%zu %s  %.1f %s/s  %s %.0fs", done_, total_, unit_.c_str(), rate,
                unit_.c_str(), final_line ? "took" : "ETA", final_line ? secs : eta);
  if (tty_) {
    const int width = 28;
    const int filled = static_cast<int>(frac * width);
    std::string bar(filled, '#');
    bar.append(width - filled, '.');
    std::fprintf(out_, "\r\033[K%s [%s] %3.0f%% %s %s%s", label_.c_str(), bar.c_str(), frac * 100, stats,
                 note_.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(out_, "%s: %3.0f%% %s %s\n", label_.c_str(), frac * 100, stats, note_.c_str());
  }
  std::fflush(out_);
}

}  // namespace transgesture
