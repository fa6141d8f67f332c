// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// internal/band_queue.h: the fast march's priority queue, an "untidy"
// bucket queue (Yatziv, Bartesaghi & Sapiro 2006). Callers outside core/
// must not use it.
//
// Keys are cut into buckets of a fixed width. Buckets come out in increasing
// order; within a bucket, entries come out in the order they were pushed
// (FIFO), not sorted. Every push and pop is O(1). An entry therefore comes
// out at most one bucket width before an entry of smaller key — the
// "untidiness" — and nothing else is approximate. The order within a bucket
// is not spatial: a fast-march update lands up to a diagonal (about 23
// buckets of h/16) ahead, so a bucket is filled by the sweeps of the buckets
// before it, interleaved (measured on a 4001^2 point source: 87.5% of
// consecutive pops more than 512 cells apart; docs/performance.md).
//
// The buckets ahead of the current one live in a ring that covers the whole
// band (a fast-march update lands within one diagonal of the node that
// caused it); a key beyond the ring waits in an overflow array, and a key
// below the current bucket joins the current bucket, so any key is accepted.
// Entries are bare node indices (4 bytes): a node's key is read from the
// caller's key array when it matters, so an entry always carries its node's
// current key. Decrease-key is left to the caller: push the node again (its
// bucket is chosen by the key at push time) and skip the entry that comes
// out second (lazy deletion).

#ifndef POCKETING_CORE_INTERNAL_BAND_QUEUE_H_
#define POCKETING_CORE_INTERNAL_BAND_QUEUE_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace pocketing {
namespace internal {

// BandQueue is the untidy bucket queue described above.
class BandQueue {
 public:
  // BandQueue makes an empty queue with buckets `bucket_width` wide (> 0,
  // finite) and a ring of `ring_buckets` (a power of two) ahead of the
  // current bucket.
  // `bucket_reserve` entries are reserved in each bucket up front: a bucket
  // that grows by doubling faults in fresh pages for every copy.
  BandQueue(double bucket_width, uint32_t ring_buckets, size_t bucket_reserve = 0)
      : inv_width_(1.0 / bucket_width), mask_(ring_buckets - 1), ring_(ring_buckets) {
    if (bucket_reserve == 0) return;
    for (std::vector<uint32_t>& b : ring_) b.reserve(bucket_reserve);
    current_entries_.reserve(bucket_reserve);
    deferred_.reserve(bucket_reserve);
  }

  // empty reports whether no entry is queued.
  bool empty() const { return size_ == 0; }

  // size returns the number of entries queued (stale ones included).
  size_t size() const { return size_; }

  // Push queues `node` in the bucket of `key`.
  void Push(double key, uint32_t node) {
    const int64_t b = BucketOf(key);
    ++size_;
    if (b <= current_) {
      current_entries_.push_back(node);
    } else if (b - current_ <= static_cast<int64_t>(mask_)) {
      ring_[b & mask_].push_back(node);
      ++ring_count_;
    } else {
      overflow_.push_back(node);
      overflow_min_ = std::min(overflow_min_, b);
    }
  }

  // Next removes the next entry whose key (keys[node]) is <= limit into
  // *node and returns true, or returns false when every entry left has a
  // key above `limit`. Entries come bucket by bucket, FIFO within a bucket;
  // entries of the bucket holding `limit` whose keys exceed it stay queued,
  // in their order, for a later call with a larger limit.
  bool Next(double limit, const double* keys, uint32_t* node) {
    const int64_t limit_bucket = BucketOf(limit);
    while (true) {
      while (position_ < current_entries_.size()) {
        const uint32_t n = current_entries_[position_++];
        if (keys[n] <= limit) {
          --size_;
          *node = n;
          return true;
        }
        deferred_.push_back(n);
      }
      if (!deferred_.empty()) {
        // `limit` falls inside the current bucket: keep what exceeds it.
        current_entries_.swap(deferred_);
        deferred_.clear();
        position_ = 0;
        return false;
      }
      if (size_ == 0) return false;
      const int64_t next = ring_count_ > 0 ? current_ + 1 : overflow_min_;
      if (next > limit_bucket) return false;
      current_ = next;
      current_entries_.clear();
      position_ = 0;
      std::vector<uint32_t>& bucket = ring_[current_ & mask_];
      if (!bucket.empty()) {
        ring_count_ -= bucket.size();
        current_entries_.swap(bucket);
      }
      if (!overflow_.empty() && overflow_min_ - current_ <= static_cast<int64_t>(mask_)) {
        Redistribute(keys);
      }
    }
  }

  // Ahead returns the entry `k` places after the one Next() returned last
  // within the current bucket, or nullptr when there is none: the march
  // prefetches the memory that entry's update will touch.
  const uint32_t* Ahead(size_t k) const {
    const size_t at = position_ - 1 + k;
    return at < current_entries_.size() ? &current_entries_[at] : nullptr;
  }

  // MinKey returns the smallest keys[node] among queued entries for which
  // valid(node) is true, or +inf when there is none. O(band).
  template <typename Valid>
  double MinKey(const double* keys, const Valid& valid) const {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double best = kInf;
    for (size_t k = position_; k < current_entries_.size(); ++k) {
      if (valid(current_entries_[k])) best = std::min(best, keys[current_entries_[k]]);
    }
    // A valid entry's key is in its bucket or, lowered since, in an earlier
    // one that holds a valid entry for it too: the first bucket with a valid
    // entry holds the minimum.
    for (int64_t b = current_ + 1; best == kInf && b - current_ <= static_cast<int64_t>(mask_);
         ++b) {
      for (uint32_t n : ring_[b & mask_]) {
        if (valid(n)) best = std::min(best, keys[n]);
      }
    }
    if (best == kInf) {
      for (uint32_t n : overflow_) {
        if (valid(n)) best = std::min(best, keys[n]);
      }
    }
    return best;
  }

  // MemoryBytes returns the bytes the queue holds.
  size_t MemoryBytes() const {
    size_t bytes = (current_entries_.capacity() + deferred_.capacity() + overflow_.capacity()) *
                       sizeof(uint32_t) +
                   ring_.capacity() * sizeof(std::vector<uint32_t>);
    for (const std::vector<uint32_t>& b : ring_) bytes += b.capacity() * sizeof(uint32_t);
    return bytes;
  }

 private:
  // Bucket indices are clamped to +-2^61 so that differences never overflow.
  static constexpr int64_t kLastBucket = int64_t{1} << 61;

  int64_t BucketOf(double key) const {
    const double x = key * inv_width_;
    if (!(x < static_cast<double>(kLastBucket))) return kLastBucket;  // huge, +inf or NaN
    if (!(x > -static_cast<double>(kLastBucket))) return -kLastBucket;
    // floor(x) by truncation and a correction below zero: std::floor is a
    // library call on baseline x86-64 (no SSE4.1 round), and this runs for
    // every push.
    const int64_t b = static_cast<int64_t>(x);
    return b - static_cast<int64_t>(static_cast<double>(b) > x);
  }

  // Redistribute moves every overflow entry that now falls within the ring
  // (or at or below the current bucket) to its place, by its current key.
  void Redistribute(const double* keys) {
    std::vector<uint32_t> keep;
    int64_t keep_min = kLastBucket + 1;
    for (uint32_t n : overflow_) {
      const int64_t b = BucketOf(keys[n]);
      if (b <= current_) {
        current_entries_.push_back(n);
      } else if (b - current_ <= static_cast<int64_t>(mask_)) {
        ring_[b & mask_].push_back(n);
        ++ring_count_;
      } else {
        keep.push_back(n);
        keep_min = std::min(keep_min, b);
      }
    }
    overflow_.swap(keep);
    overflow_min_ = keep_min;
  }

  double inv_width_;
  uint32_t mask_;
  // Every push before the first Next() lands in the overflow; the first
  // Next() jumps to the smallest key's bucket.
  int64_t current_ = -kLastBucket;
  size_t size_ = 0;
  size_t ring_count_ = 0;
  // The current bucket: entries before position_ are taken.
  std::vector<uint32_t> current_entries_;
  size_t position_ = 0;
  std::vector<uint32_t> deferred_;
  std::vector<std::vector<uint32_t>> ring_;
  std::vector<uint32_t> overflow_;
  int64_t overflow_min_ = kLastBucket + 1;
};

}  // namespace internal
}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_BAND_QUEUE_H_
