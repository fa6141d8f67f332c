// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/initialization.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <exception>
#include <limits>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "core/geometry.h"

namespace pocketing {

namespace {

// Below this many nodes the distances are computed on the calling thread
// alone: a thread costs more to start than a few thousand queries.
constexpr size_t kNodesPerThread = 16384;

// SeedExactBand: one thread per this many distances measured, at most
// four threads.
constexpr double kDistancesPerThread = 131072.0;

// SeedExactBand measures at most this many distances per node of the band
// (estimated), plus kFreeWork: beyond, marching is cheaper (a march costs
// about 50 ns per node, a closed-form distance 5 to 15 ns).
constexpr double kMaxWorkPerBandNode = 4.0;
constexpr double kFreeWork = 65536.0;

// Pieces' row blocks: the pieces that can reach a row are listed per block
// of this many rows.
constexpr int64_t kRowsPerBlock = 8;

// BandPiece is a part of a feature with its box: a whole line, or an arc of
// at most pi/4 sweep (so that its box hugs it).
struct BandPiece {
  uint32_t feature = 0;
  bool line = false;
  Box box;
};

// RowReach sets [*x0, *x1] to the x range of the points of row y that can be
// within `reach` of the piece, and returns false when there are none. A point
// within `reach` of piece point p has |x - p.x| <= sqrt(reach^2 - (y - p.y)^2)
// and |y - p.y| <= reach; p.y is at least the row's distance to the box's y
// range away, and for a line p lies on the part clipped to [y - reach,
// y + reach].
bool RowReach(const BandPiece& piece, const Feature& f, double y, double reach, double* x0,
              double* x1) {
  const double dy =
      y < piece.box.min.y ? piece.box.min.y - y : (y > piece.box.max.y ? y - piece.box.max.y : 0.0);
  if (!(dy <= reach)) return false;
  const double across = std::sqrt(reach * reach - dy * dy);
  double lo = piece.box.min.x, hi = piece.box.max.x;
  if (piece.line && f.b.y != f.a.y) {
    double t0 = (y - reach - f.a.y) / (f.b.y - f.a.y);
    double t1 = (y + reach - f.a.y) / (f.b.y - f.a.y);
    if (t0 > t1) std::swap(t0, t1);
    t0 = std::clamp(t0, 0.0, 1.0);
    t1 = std::clamp(t1, t0, 1.0);
    const double xa = f.a.x + t0 * (f.b.x - f.a.x);
    const double xb = f.a.x + t1 * (f.b.x - f.a.x);
    lo = std::min(xa, xb);
    hi = std::max(xa, xb);
  }
  *x0 = lo - across;
  *x1 = hi + across;
  return true;
}

}  // namespace

ExactBand SeedExactBand(const Boundary& boundary, double width, double keep_from,
                        FastMarcher& marcher) {
  ExactBand band;
  const Grid& grid = marcher.grid();
  const std::span<const Feature> features = boundary.features();
  const double h = grid.h;
  if (marcher.scheme() != Scheme::kExact || !(width >= 2.0 * h) || !std::isfinite(width) ||
      features.empty() || grid.width < 1 || grid.height < 1) {
    return band;
  }
  // The wall of negative seeds: every outside node next to a region node
  // (within one diagonal, sqrt(2)·h, of the boundary) and a little more.
  const double wall = 1.5 * h;
  // Pieces are measured a little beyond `width`, so that a node within
  // `width` of the boundary is surely measured against its nearest feature
  // whatever the rounding of the reach computations.
  const double reach = width + 0.5 * h;
  std::vector<BandPiece> pieces;
  double strip_nodes = 0.0;
  for (uint32_t id = 0; id < features.size(); ++id) {
    const Feature& f = features[id];
    if (f.kind == FeatureKind::kBezier) return band;
    if (f.kind == FeatureKind::kLine) {
      BandPiece piece{id, true, {}};
      piece.box.Extend(f.a);
      piece.box.Extend(f.b);
      pieces.push_back(piece);
      strip_nodes += Distance(f.a, f.b) * 2.0 * width / (h * h);
      continue;
    }
    constexpr double kQuarterPi = 0.78539816339744830962;
    const int n =
        std::clamp(static_cast<int>(std::ceil(std::abs(f.sweep_angle) / kQuarterPi)), 1, 8);
    for (int k = 0; k < n; ++k) {
      Feature part = f;
      part.start_angle = f.start_angle + f.sweep_angle * k / n;
      part.sweep_angle = f.sweep_angle / n;
      pieces.push_back({id, false, BoundingBox(part)});
    }
    strip_nodes += f.radius * std::abs(f.sweep_angle) * 2.0 * width / (h * h);
  }

  // The rows each piece reaches, the work per row (distances measured, an
  // upper bound) and the pieces listed per block of rows.
  const int64_t rows = grid.height;
  const int64_t blocks = (rows + kRowsPerBlock - 1) / kRowsPerBlock;
  auto row_of = [&](double y) { return (y - grid.origin.y) / h; };
  std::vector<double> work_step(rows + 1, 0.0);
  std::vector<std::vector<uint32_t>> block_pieces(blocks);
  double work = 0.0;
  for (uint32_t p = 0; p < pieces.size(); ++p) {
    const Box& box = pieces[p].box;
    const double lo = std::max(0.0, std::ceil(row_of(box.min.y - reach)));
    const double hi =
        std::min(static_cast<double>(rows - 1), std::floor(row_of(box.max.y + reach)));
    if (!(lo <= hi)) continue;
    const double per_row = (box.width() + 2.0 * reach) / h + 1.0;
    work += per_row * (hi - lo + 1.0);
    const int64_t j0 = static_cast<int64_t>(lo), j1 = static_cast<int64_t>(hi);
    work_step[j0] += per_row;
    work_step[j1 + 1] -= per_row;
    for (int64_t b = j0 / kRowsPerBlock; b <= j1 / kRowsPerBlock; ++b) block_pieces[b].push_back(p);
  }

  // The nodes within `width` of the boundary are about the two-sided strips
  // of the pieces, length x 2·width each; pieces much shorter than `width`
  // reach many times that (each node would be measured against about
  // 2·width / length of them), and then the march is the cheaper way.
  if (work > kMaxWorkPerBandNode * strip_nodes + kFreeWork) return band;

  // Threads take contiguous row ranges of about equal work, and their results
  // are joined in row order: every list is then in increasing node index,
  // whatever the number of threads.
  const size_t threads = static_cast<size_t>(std::clamp<double>(
      std::min<double>({static_cast<double>(std::max(1u, std::thread::hardware_concurrency())), 4.0,
                        std::floor(work / kDistancesPerThread)}),
      1.0, 4.0));
  std::vector<int64_t> split(threads + 1, rows);
  split[0] = 0;
  {
    double running = 0.0, row_work = 0.0;
    size_t next = 1;
    for (int64_t j = 0; j < rows && next < threads; ++j) {
      row_work += work_step[j];
      running += row_work;
      while (next < threads && running >= work * static_cast<double>(next) / threads) {
        split[next++] = j + 1;
      }
    }
  }

  struct Part {
    std::vector<uint32_t> expand, negative, near;
    uint64_t nodes = 0;
    double largest = 0.0;
    std::exception_ptr error;
  };
  std::vector<Part> parts(threads);
  const FastMarcher::BandWriter writer = marcher.band_writer();
  const double expand_from = width - 1.5 * h;
  // The lists are reserved from the strips' estimate (with room to spare:
  // reserved pages that are never touched cost nothing), the first part's
  // for all parts, which are then appended to it: each list's pages are
  // faulted in once, not once per doubling and once more per copy (a page
  // fault costs tens of microseconds on a virtual machine).
  auto estimate = [&](double thickness) {
    return static_cast<size_t>(1.5 * strip_nodes * thickness / (2.0 * width)) + 4096;
  };
  for (size_t t = 0; t < threads; ++t) {
    const size_t share = t == 0 ? 1 : threads;
    parts[t].near.reserve(estimate(width - std::max(0.0, keep_from)) / share);
    parts[t].expand.reserve(estimate(width - expand_from) / share);
    parts[t].negative.reserve(estimate(wall) / share);
  }
  auto fill = [&](size_t t) {
    Part& part = parts[t];
    try {
      struct Interval {
        int64_t i0, i1;
        uint32_t feature;
      };
      std::vector<Interval> intervals;
      std::vector<std::pair<int64_t, int64_t>> spans;  // [i0, i1], inclusive
      // The row's closest point (its distance the best so far) and its
      // feature per node.
      std::vector<CurvePoint> best(grid.width);
      std::vector<uint32_t> best_feature(grid.width);
      const double max_i = static_cast<double>(grid.width) - 1.0;
      for (int64_t j = split[t]; j < split[t + 1]; ++j) {
        const double y = grid.origin.y + h * static_cast<double>(j);
        intervals.clear();
        for (uint32_t p : block_pieces[j / kRowsPerBlock]) {
          double x0, x1;
          const BandPiece& piece = pieces[p];
          if (!RowReach(piece, features[piece.feature], y, reach, &x0, &x1)) continue;
          const double i0 = std::max(0.0, std::ceil((x0 - grid.origin.x) / h));
          const double i1 = std::min(max_i, std::floor((x1 - grid.origin.x) / h));
          if (!(i0 <= i1)) continue;
          intervals.push_back({static_cast<int64_t>(i0), static_cast<int64_t>(i1), piece.feature});
        }
        if (intervals.empty()) continue;
        std::sort(intervals.begin(), intervals.end(), [](const Interval& a, const Interval& b) {
          return a.i0 != b.i0 ? a.i0 < b.i0 : (a.i1 != b.i1 ? a.i1 < b.i1 : a.feature < b.feature);
        });
        // The row's nodes in some interval: merged spans, in increasing i.
        spans.clear();
        for (const Interval& in : intervals) {
          if (!spans.empty() && in.i0 <= spans.back().second + 1) {
            spans.back().second = std::max(spans.back().second, in.i1);
          } else {
            spans.push_back({in.i0, in.i1});
          }
        }
        for (const auto& [i0, i1] : spans) {
          for (int64_t i = i0; i <= i1; ++i) {
            best[i].distance = std::numeric_limits<double>::infinity();
          }
        }
        for (const Interval& in : intervals) {
          const Feature& f = features[in.feature];
          if (f.kind == FeatureKind::kLine) {
            // ClosestPointOnLine's arithmetic, the same values, inline.
            const Vec2 ab = f.b - f.a;
            const double len2 = SquaredNorm(ab);
            const double dy = y - f.a.y;
            for (int64_t i = in.i0; i <= in.i1; ++i) {
              const double qx = grid.origin.x + h * static_cast<double>(i);
              double t = len2 > 0.0 ? ((qx - f.a.x) * ab.x + dy * ab.y) / len2 : 0.0;
              t = t > 0.0 ? (t < 1.0 ? t : 1.0) : 0.0;
              const Vec2 p = t == 1.0 ? f.b : f.a + ab * t;
              const double d = std::sqrt(SquaredNorm(Vec2{qx, y} - p));
              if (d < best[i].distance) {
                best[i] = {t, p, d};
                best_feature[i] = in.feature;
              }
            }
            continue;
          }
          for (int64_t i = in.i0; i <= in.i1; ++i) {
            const Vec2 q{grid.origin.x + h * static_cast<double>(i), y};
            const CurvePoint cp = ClosestPointNear(f, q, 0.0);
            if (cp.distance < best[i].distance) {
              best[i] = cp;
              best_feature[i] = in.feature;
            }
          }
        }
        const uint32_t row_base = static_cast<uint32_t>(j) * grid.width;
        for (const auto& [i0, i1] : spans) {
          for (int64_t i = i0; i <= i1; ++i) {
            const CurvePoint& cp = best[i];
            if (!(cp.distance <= width)) continue;
            const uint32_t node = row_base + static_cast<uint32_t>(i);
            const Vec2 q{grid.origin.x + h * static_cast<double>(i), y};
            const uint32_t id = best_feature[i];
            const double d = cp.distance;
            const int side =
                d > 0.0 ? boundary.Side(q, {id, cp.parameter, cp.point, cp.distance}) : 0;
            if (side > 0) {
              writer.Put(static_cast<uint32_t>(i), static_cast<uint32_t>(j), d, id, cp.parameter);
              ++part.nodes;
              part.largest = std::max(part.largest, d);
              if (d >= keep_from) part.near.push_back(node);
              if (d >= expand_from) part.expand.push_back(node);
            } else if (d <= wall) {
              writer.Put(static_cast<uint32_t>(i), static_cast<uint32_t>(j), side < 0 ? -d : 0.0,
                         id, cp.parameter);
              ++part.nodes;
              if (side < 0) part.negative.push_back(node);
            }
          }
        }
      }
    } catch (...) {
      part.error = std::current_exception();
    }
  };
  std::vector<std::thread> helpers;
  try {
    for (size_t t = 1; t < threads; ++t) helpers.emplace_back(fill, t);
  } catch (const std::system_error&) {
    // Fewer threads to be had (only their construction throws): the calling
    // thread fills the parts no thread took.
  }
  fill(0);
  for (size_t t = helpers.size() + 1; t < threads; ++t) fill(t);
  for (std::thread& helper : helpers) helper.join();

  for (const Part& part : parts) {
    if (part.error) std::rethrow_exception(part.error);
  }
  std::vector<uint32_t> expand = std::move(parts[0].expand);
  std::vector<uint32_t> negative = std::move(parts[0].negative);
  band.near = std::move(parts[0].near);
  band.nodes = parts[0].nodes;
  band.largest = parts[0].largest;
  for (size_t t = 1; t < threads; ++t) {
    const Part& part = parts[t];
    expand.insert(expand.end(), part.expand.begin(), part.expand.end());
    negative.insert(negative.end(), part.negative.begin(), part.negative.end());
    band.near.insert(band.near.end(), part.near.begin(), part.near.end());
    band.nodes += part.nodes;
    band.largest = std::max(band.largest, part.largest);
  }
  marcher.AddBandSeeds(std::move(expand), std::move(negative), band.largest);
  band.seeded = true;
  return band;
}

std::vector<InitialNode> InitializeNearBoundary(const Boundary& boundary, const Grid& grid,
                                                double sample_ratio) {
  const double res = std::clamp(sample_ratio, 1e-6, 1.0);
  const double ds = res * grid.h;
  const int64_t w = grid.width;
  const int64_t hgt = grid.height;

  // Mark the 3x3 block around the node nearest each sample, one bit per
  // node; reading the bits in order gives the nodes in increasing index,
  // each once.
  std::vector<uint64_t> marked((static_cast<uint64_t>(w) * hgt + 63) / 64, 0);
  uint64_t first_word = marked.size(), last_word = 0;
  for (const Feature& feature : boundary.features()) {
    for (double t : SampleParameters(feature, ds)) {
      const Vec2 p = PointAt(feature, t);
      const int64_t ci = static_cast<int64_t>(std::llround((p.x - grid.origin.x) / grid.h));
      const int64_t cj = static_cast<int64_t>(std::llround((p.y - grid.origin.y) / grid.h));
      for (int64_t dj = -1; dj <= 1; ++dj) {
        for (int64_t di = -1; di <= 1; ++di) {
          const int64_t i = ci + di;
          const int64_t j = cj + dj;
          if (i < 0 || j < 0 || i >= w || j >= hgt) continue;
          const uint64_t n = static_cast<uint64_t>(j * w + i);
          marked[n / 64] |= uint64_t{1} << (n % 64);
          first_word = std::min(first_word, n / 64);
          last_word = std::max(last_word, n / 64);
        }
      }
    }
  }
  // Counted first so that the list is allocated once: growing it by
  // doubling would fault fresh pages for every copy (a page fault can cost
  // tens of microseconds on a virtual machine).
  size_t count = 0;
  for (uint64_t k = first_word; k <= last_word && k < marked.size(); ++k) {
    count += static_cast<size_t>(std::popcount(marked[k]));
  }
  std::vector<InitialNode> nodes;
  nodes.reserve(count);
  for (uint64_t k = first_word; k <= last_word && k < marked.size(); ++k) {
    for (uint64_t bits = marked[k]; bits != 0; bits &= bits - 1) {
      nodes.push_back({static_cast<uint32_t>(k * 64 + std::countr_zero(bits)), 0.0, 0, 0.0});
    }
  }
  marked = {};

  // Each node's distance is independent of the others': large bands are
  // split between threads (the result does not depend on how).
  auto measure = [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      InitialNode& n = nodes[k];
      const Vec2 q = grid.PositionOf(n.node);
      const BoundaryPoint at = boundary.Nearest(q);
      n.value = at.distance > 0.0 ? boundary.Side(q, at) * at.distance : 0.0;
      n.feature = at.feature;
      n.t = at.t;
    }
  };
  const size_t threads = std::min<size_t>({std::max(1u, std::thread::hardware_concurrency()), 4,
                                           std::max<size_t>(1, nodes.size() / kNodesPerThread)});
  if (threads <= 1) {
    measure(0, nodes.size());
    return nodes;
  }
  std::vector<std::thread> helpers;
  const size_t chunk = (nodes.size() + threads - 1) / threads;
  for (size_t t = 1; t < threads; ++t) {
    helpers.emplace_back(measure, std::min(nodes.size(), t * chunk),
                         std::min(nodes.size(), (t + 1) * chunk));
  }
  measure(0, std::min(nodes.size(), chunk));
  for (std::thread& t : helpers) t.join();
  return nodes;
}

}  // namespace pocketing
