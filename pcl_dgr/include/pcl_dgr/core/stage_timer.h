#pragma once
/// @file Wall-clock time per pipeline stage, kept in the order the stages ran.

#include <chrono>
#include <string>
#include <utility>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Seconds spent per named stage; adding to an existing stage accumulates.
struct StageTimings {
  std::vector<std::pair<std::string, double>> stages;

  void add(const std::string& name, double seconds)
  {
    for (auto& s : stages)
      if (s.first == name) {
        s.second += seconds;
        return;
      }
    stages.emplace_back(name, seconds);
  }
  /// @brief Seconds of one stage (0 when it did not run).
  double get(const std::string& name) const
  {
    for (const auto& s : stages)
      if (s.first == name)
        return s.second;
    return 0.0;
  }
  double total() const
  {
    double t = 0.0;
    for (const auto& s : stages)
      t += s.second;
    return t;
  }
  void append(const StageTimings& other)
  {
    for (const auto& s : other.stages)
      add(s.first, s.second);
  }
};

/// @brief Measures one stage from construction to stop() (or destruction).
class ScopedStageTimer {
public:
  ScopedStageTimer(StageTimings& timings, std::string name)
      : timings_(&timings), name_(std::move(name)), start_(std::chrono::steady_clock::now())
  {}
  ~ScopedStageTimer() { stop(); }
  ScopedStageTimer(const ScopedStageTimer&) = delete;
  ScopedStageTimer& operator=(const ScopedStageTimer&) = delete;

  void stop()
  {
    if (!timings_)
      return;
    timings_->add(name_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
    timings_ = nullptr;
  }

private:
  StageTimings* timings_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
};

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
