// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// histogram.h: a fixed-bucket histogram for pocketd's metrics (Prometheus
// semantics: cumulative buckets, a sum and a count). Thread-safe, no gRPC.

#ifndef POCKETING_SERVER_HISTOGRAM_H_
#define POCKETING_SERVER_HISTOGRAM_H_

#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

namespace pocketing::server {

// Histogram counts observations into buckets with the given upper bounds
// (ascending; +Inf is implied).
class Histogram {
 public:
  // Snapshot is a consistent copy: cumulative[i] counts observations <=
  // bounds[i]; count and sum cover all of them.
  struct Snapshot {
    std::vector<double> bounds;
    std::vector<uint64_t> cumulative;
    uint64_t count = 0;
    double sum = 0.0;
  };

  explicit Histogram(std::vector<double> bounds)
      : bounds_(std::move(bounds)), counts_(bounds_.size(), 0) {}

  // Observe adds one observation.
  void Observe(double value) {
    std::lock_guard<std::mutex> lock(mu_);
    for (size_t i = 0; i < bounds_.size(); ++i) {
      if (value <= bounds_[i]) {
        ++counts_[i];
        break;
      }
    }
    ++count_;
    sum_ += value;
  }

  // snapshot returns the histogram now.
  Snapshot snapshot() const {
    std::lock_guard<std::mutex> lock(mu_);
    Snapshot s;
    s.bounds = bounds_;
    s.cumulative.resize(bounds_.size());
    uint64_t running = 0;
    for (size_t i = 0; i < bounds_.size(); ++i) s.cumulative[i] = running += counts_[i];
    s.count = count_;
    s.sum = sum_;
    return s;
  }

 private:
  const std::vector<double> bounds_;
  mutable std::mutex mu_;
  std::vector<uint64_t> counts_;  // per bucket, not cumulative
  uint64_t count_ = 0;
  double sum_ = 0.0;
};

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_HISTOGRAM_H_
