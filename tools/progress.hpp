#pragma once
// Progress of long work on stderr, one way for every tool: on a terminal a bar redrawn in place; otherwise (a
// log, a pipe, a Slurm job) a plain line at most every interval_s seconds and at the end, so that logs stay
// readable.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>

namespace vhgrasp::cli {

/// "42 s", "3 min 05 s", "2 h 07 min".
inline std::string Duration(double s) {
  std::ostringstream o;
  if (s >= 3600) {
    o << static_cast<int>(s / 3600) << " h " << std::setw(2) << std::setfill('0')
      << static_cast<int>(s / 60) % 60 << " min";
  } else if (s >= 60) {
    o << static_cast<int>(s / 60) << " min " << std::setw(2) << std::setfill('0') << static_cast<int>(s) % 60
      << " s";
  } else {
    o << std::fixed << std::setprecision(0) << s << " s";
  }
  return o.str();
}

class Progress {
 public:
  /// tool prefixes the plain lines ("vhgrasp-quality: grasps 3 / 10, ..."); unit names the items ("grasps").
  /// quiet: print nothing.
  Progress(std::string tool, std::string unit, bool quiet, double interval_s = 10.0)
      : tool_(std::move(tool)),
        unit_(std::move(unit)),
        quiet_(quiet),
        tty_(::isatty(STDERR_FILENO) != 0),
        interval_(interval_s) {}

  /// done of total items. The rate (and the ETA) counts only what was done since the first call, so that work
  /// resumed from an earlier run does not inflate it.
  void Update(long long done, long long total) {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (!started_) {
      started_ = true;
      start_ = now;
      first_done_ = done;
    }
    const bool last = done >= total;
    if (!tty_ && !last && printed_ && now - last_line_ < interval_) return;
    printed_ = true;
    last_line_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done - first_done_) / elapsed : 0.0;
    std::ostringstream line;
    line << unit_ << " " << done << " / " << total;
    if (rate > 0) {
      line << ", " << std::fixed << std::setprecision(2) << rate << " " << unit_ << "/s";
      if (!last) line << ", ETA " << Duration(static_cast<double>(total - done) / rate);
    }
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(kWidth * std::min(done, total) / std::max<long long>(1, total));
      std::cerr << "\r[" << std::string(static_cast<std::size_t>(filled), '#')
                << std::string(static_cast<std::size_t>(kWidth - filled), '.') << "] " << line.str() << "   "
                << (last ? "\n" : "") << std::flush;
    } else {
      std::cerr << tool_ << ": " << line.str() << "\n";
    }
  }

 private:
  std::string tool_;
  std::string unit_;
  bool quiet_;
  bool tty_;
  std::chrono::duration<double> interval_;
  bool started_ = false;
  bool printed_ = false;
  long long first_done_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_line_;
};

}  // namespace vhgrasp::cli
