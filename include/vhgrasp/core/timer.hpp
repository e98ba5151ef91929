#pragma once
/// \file
/// Wall-clock timings of pipeline stages, in milliseconds.

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace vhgrasp {

/// Named durations in insertion order; adding to an existing name accumulates.
class Timings {
 public:
  void Add(const std::string& name, double ms);
  /// Milliseconds recorded under name, 0 when absent.
  double Get(const std::string& name) const;
  bool Has(const std::string& name) const;
  double TotalMs() const;
  /// "name ms, name ms, ..., total ms" with one decimal: the tools' timing line.
  std::string Report() const;
  const std::vector<std::pair<std::string, double>>& entries() const { return entries_; }

 private:
  std::vector<std::pair<std::string, double>> entries_;
};

/// Measures from construction to destruction (or Stop()) and adds the time to a Timings under a name.
class ScopedTimer {
 public:
  ScopedTimer(Timings& timings, std::string name);
  ~ScopedTimer();
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

  /// Records now (once); later calls and the destructor do nothing. Returns the elapsed milliseconds.
  double Stop();
  double ElapsedMs() const;

 private:
  Timings& timings_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
  bool stopped_ = false;
};

}  // namespace vhgrasp
