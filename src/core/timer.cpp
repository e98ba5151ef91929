#include "vhgrasp/core/timer.hpp"

#include <cstdio>

#include <algorithm>
#include <numeric>

namespace vhgrasp {

void Timings::Add(const std::string& name, double ms) {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const auto& e) { return e.first == name; });
  if (it == entries_.end()) {
    entries_.emplace_back(name, ms);
  } else {
    it->second += ms;
  }
}

double Timings::Get(const std::string& name) const {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const auto& e) { return e.first == name; });
  return it == entries_.end() ? 0.0 : it->second;
}

bool Timings::Has(const std::string& name) const {
  return std::any_of(entries_.begin(), entries_.end(), [&](const auto& e) { return e.first == name; });
}

double Timings::TotalMs() const {
  return std::accumulate(entries_.begin(), entries_.end(), 0.0,
                         [](double sum, const auto& e) { return sum + e.second; });
}

ScopedTimer::ScopedTimer(Timings& timings, std::string name)
    : timings_(timings), name_(std::move(name)), start_(std::chrono::steady_clock::now()) {}

ScopedTimer::~ScopedTimer() { Stop(); }

double ScopedTimer::ElapsedMs() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
}

double ScopedTimer::Stop() {
  const double ms = ElapsedMs();
  if (!stopped_) {
    timings_.Add(name_, ms);
    stopped_ = true;
  }
  return ms;
}

std::string Timings::Report() const {
  std::string out;
  char buf[64];
  for (const auto& [name, ms] : entries_) {
    std::snprintf(buf, sizeof buf, " %.1f, ", ms);
    out += name + buf;
  }
  std::snprintf(buf, sizeof buf, "total %.1f", TotalMs());
  return out + buf;
}

}  // namespace vhgrasp
