#include "vmst/core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace vmst {

Progress::Progress(std::string label, std::int64_t total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(std::max<std::int64_t>(total, 1)),
      is_terminal_(isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (is_terminal_) draw(true);
}

void Progress::update(std::int64_t done) {
  done_ = std::min(done, total_);
  if (!is_terminal_) return;
  auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(200) && done_ < total_) return;
  last_draw_ = now;
  draw(false);
}

void Progress::draw(bool final_line) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fraction = static_cast<double>(done_) / static_cast<double>(total_);
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  const double remaining = rate > 0 ? static_cast<double>(total_ - done_) / rate : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%-24s [%s] %5.1f%%  %.3g %s/s  %s %.0f s\033[K", label_.c_str(), bar.c_str(),
               100.0 * fraction, rate, unit_.c_str(), final_line ? "took" : "eta", final_line ? elapsed : remaining);
  if (final_line) std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace vmst
