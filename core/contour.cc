// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/contour.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace pocketing {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr double kMinEdgeFraction = 1e-6;

// PaddedField reads the field as if the grid had one more ring of nodes all
// around, every one of them far below the level. Loops of a field that is
// above the level on the grid border are then still closed.
class PaddedField {
 public:
  PaddedField(const Grid& grid, NodeView<double> values, double level)
      : grid_(grid), values_(values), level_(level) {}

  // Value returns the value at padded node (I, J) = grid node (I - 1, J - 1),
  // with non-finite values and the virtual ring mapped to finite stand-ins
  // far from the level (NaN: below).
  double Value(int64_t I, int64_t J) const {
    const int64_t i = I - 1, j = J - 1;
    if (i < 0 || j < 0 || i >= grid_.width || j >= grid_.height) return -kFar;
    const double v = values_.at(static_cast<uint32_t>(i), static_cast<uint32_t>(j));
    if (std::isnan(v)) return -kFar;
    return std::clamp(v - level_, -kFar, kFar);
  }

  // Node returns the grid index of padded node (I, J), or kNone on the ring.
  uint32_t Node(int64_t I, int64_t J) const {
    const int64_t i = I - 1, j = J - 1;
    if (i < 0 || j < 0 || i >= grid_.width || j >= grid_.height) return kNone;
    return static_cast<uint32_t>(j * grid_.width + i);
  }

  Vec2 Position(int64_t I, int64_t J) const {
    return {grid_.origin.x + grid_.h * static_cast<double>(I - 1),
            grid_.origin.y + grid_.h * static_cast<double>(J - 1)};
  }

 private:
  // Values are shifted by the level; kFar stands for "infinitely far" and
  // keeps the arithmetic finite.
  static constexpr double kFar = 1e300;
  const Grid& grid_;
  NodeView<double> values_;
  double level_;
};

// VertexStore appends the vertices of a trace and their successor links.
struct VertexStore {
  std::pmr::vector<ContourVertex>& vertices;
  std::pmr::vector<uint32_t>& next;

  // Add creates the vertex on the edge between padded nodes p and q, whose
  // shifted values vp, vq straddle 0.
  uint32_t Add(const PaddedField& field, int64_t pi, int64_t pj, double vp, int64_t qi, int64_t qj,
               double vq) {
    // Orient from the below node a to the above node b.
    int64_t ai = pi, aj = pj, bi = qi, bj = qj;
    double va = vp, vb = vq;
    if (va >= 0.0) {
      std::swap(ai, bi);
      std::swap(aj, bj);
      std::swap(va, vb);
    }
    double s = -va / (vb - va);  // in (0, 1]; finite since |va|, |vb| <= kFar
    if (!(s >= kMinEdgeFraction)) s = kMinEdgeFraction;
    if (s > 1.0 - kMinEdgeFraction) s = 1.0 - kMinEdgeFraction;
    const Vec2 a = field.Position(ai, aj);
    const Vec2 b = field.Position(bi, bj);
    ContourVertex v;
    v.point = Lerp(a, b, s);
    const uint32_t na = field.Node(ai, aj);
    const uint32_t nb = field.Node(bi, bj);
    // On the virtual ring, refer to the real node of the edge for both.
    v.below = na != kNone ? na : nb;
    v.above = nb != kNone ? nb : na;
    vertices.push_back(v);
    next.push_back(kNone);
    return static_cast<uint32_t>(vertices.size() - 1);
  }
};

}  // namespace

double SignedArea(std::span<const Vec2> points) {
  double twice = 0.0;
  const size_t n = points.size();
  for (size_t k = 0; k < n; ++k) {
    const Vec2 a = points[k];
    const Vec2 b = points[(k + 1) % n];
    twice += Cross(a, b);
  }
  return 0.5 * twice;
}

bool ContainsPoint(std::span<const Vec2> polygon, Vec2 p) {
  bool inside = false;
  const size_t n = polygon.size();
  for (size_t k = 0, prev = n - 1; k < n; prev = k++) {
    const Vec2 a = polygon[prev];
    const Vec2 b = polygon[k];
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

namespace {

// Tracer runs marching squares over padded cells handed to it in row-major
// order (J, then I), each at most once; cells whose corners are all on one
// side of the level may be handed or skipped alike. Handing it every
// crossing cell gives the same vertices, links and loops whatever the other
// cells were, so the dense scan and the sparse one agree exactly.
class Tracer {
 public:
  Tracer(const Grid& grid, const PaddedField& field, ContourStats* stats, ContourScratch& memory)
      : grid_(grid),
        field_(field),
        stats_(stats),
        cells_x_(int64_t{grid.width} + 1),
        store_{memory.vertices, memory.next},
        bottom_(memory.bottom),
        top_(memory.top),
        vertical_(memory.vertical),
        touched_bottom_(memory.touched_bottom),
        touched_top_(memory.touched_top),
        touched_vertical_(memory.touched_vertical),
        seen_(memory.seen) {
    store_.vertices.clear();
    store_.next.clear();
    bottom_.assign(cells_x_ + 1, kNone);
    top_.assign(cells_x_ + 1, kNone);
    vertical_.assign(cells_x_ + 2, kNone);
    touched_bottom_.clear();
    touched_top_.clear();
    touched_vertical_.clear();
  }

  // Cell processes padded cell (I, J) with corner values (shifted by the
  // level) v[0] at (I, J), v[1] at (I+1, J), v[2] at (I+1, J+1), v[3] at
  // (I, J+1).
  void Cell(int64_t I, int64_t J, const double v[4]) {
    const bool up[4] = {v[0] >= 0.0, v[1] >= 0.0, v[2] >= 0.0, v[3] >= 0.0};
    const int mask = up[0] | (up[1] << 1) | (up[2] << 2) | (up[3] << 3);
    if (mask == 0 || mask == 15) return;
    MoveToRow(J);

    // Corners counter-clockwise: c0 (I, J), c1 (I+1, J), c2 (I+1, J+1),
    // c3 (I, J+1); edge k runs from corner k to corner k + 1.
    const int64_t ci[4] = {I, I + 1, I + 1, I};
    const int64_t cj[4] = {J, J, J + 1, J + 1};
    uint32_t* slot[4] = {&bottom_[I], &vertical_[I + 1], &top_[I], &vertical_[I]};
    std::pmr::vector<uint32_t>* touched[4] = {&touched_bottom_, &touched_vertical_, &touched_top_,
                                              &touched_vertical_};
    const int64_t slot_index[4] = {I, I + 1, I, I};
    uint32_t edge_vertex[4] = {kNone, kNone, kNone, kNone};
    for (int k = 0; k < 4; ++k) {
      const int l = (k + 1) % 4;
      if (up[k] == up[l]) continue;
      if (*slot[k] == kNone) {
        *slot[k] = store_.Add(field_, ci[k], cj[k], v[k], ci[l], cj[l], v[l]);
        touched[k]->push_back(static_cast<uint32_t>(slot_index[k]));
      }
      edge_vertex[k] = *slot[k];
    }

    // Edge k is a "start" when it runs from an above corner to a below one
    // (the loop leaves the cell's above part there, with it on the left).
    auto link = [&](int from_edge, int to_edge) {
      store_.next[edge_vertex[from_edge]] = edge_vertex[to_edge];
    };
    const bool saddle = mask == 5 || mask == 10;
    if (!saddle) {
      int start = -1, end = -1;
      for (int k = 0; k < 4; ++k) {
        const int l = (k + 1) % 4;
        if (up[k] && !up[l]) start = k;
        if (!up[k] && up[l]) end = k;
      }
      link(start, end);
      return;
    }
    if (stats_ && stats_->saddle_cells++ == 0) {
      stats_->first_saddle = field_.Position(I, J) + Vec2{0.5 * grid_.h, 0.5 * grid_.h};
    }
    // Asymptotic decider on the shifted values (clamped so the products
    // stay finite; only the sign of the result matters).
    double c[4];
    for (int k = 0; k < 4; ++k) c[k] = std::clamp(v[k], -1e100, 1e100);
    const double denom = c[0] + c[2] - c[1] - c[3];
    const double saddle_value =
        denom != 0.0 ? (c[0] * c[2] - c[1] * c[3]) / denom : 0.25 * (c[0] + c[1] + c[2] + c[3]);
    const bool above_joined = saddle_value >= 0.0;
    for (int k = 0; k < 4; ++k) {
      const int l = (k + 1) % 4;
      if (!(up[k] && !up[l])) continue;
      link(k, above_joined ? (k + 1) % 4 : (k + 3) % 4);
    }
  }

  // Loops follows next[] around every cycle. Every vertex of a crossing cell
  // handed in has exactly one successor and one predecessor (its edge's two
  // cells), so every chain closes when every crossing cell was handed in;
  // *complete is false when some chain did not.
  std::vector<ContourLoop> Loops(bool* complete) {
    if (complete) *complete = true;
    std::vector<ContourLoop> loops;
    std::pmr::vector<uint8_t>& seen = seen_;
    seen.assign(store_.vertices.size(), 0);
    for (uint32_t first = 0; first < store_.vertices.size(); ++first) {
      if (seen[first]) continue;
      ContourLoop loop;
      // The same walk as below, first only counting, so that the loop is
      // allocated once at its size.
      size_t length = 0;
      for (uint32_t at = first; at != kNone && !seen[at]; at = store_.next[at]) {
        ++length;
        if (store_.next[at] == first) break;
      }
      loop.vertices.reserve(length);
      uint32_t at = first;
      while (at != kNone && !seen[at]) {
        seen[at] = 1;
        loop.vertices.push_back(store_.vertices[at]);
        at = store_.next[at];
      }
      if (at != first || loop.vertices.size() < 3) {
        if (complete) *complete = false;
        continue;
      }
      double twice_area = 0.0;
      const Vec2 o = loop.vertices[0].point;  // shoelace about a vertex: no cancellation
      for (size_t k = 1; k + 1 < loop.vertices.size(); ++k) {
        twice_area += Cross(loop.vertices[k].point - o, loop.vertices[k + 1].point - o);
      }
      loop.signed_area = 0.5 * twice_area;
      loops.push_back(std::move(loop));
    }
    return loops;
  }

 private:
  // MoveToRow makes J the current cell row: the vertex slots of row J's
  // bottom edges are the previous row's top edges when J follows it, and
  // empty otherwise; its vertical edges start empty.
  void MoveToRow(int64_t J) {
    if (J == row_) return;
    Clear(bottom_, touched_bottom_);
    Clear(vertical_, touched_vertical_);
    if (J == row_ + 1) {
      std::swap(bottom_, top_);
      std::swap(touched_bottom_, touched_top_);
    } else {
      Clear(top_, touched_top_);
    }
    row_ = J;
  }

  static void Clear(std::pmr::vector<uint32_t>& slots, std::pmr::vector<uint32_t>& touched) {
    for (uint32_t i : touched) slots[i] = kNone;
    touched.clear();
  }

  const Grid& grid_;
  const PaddedField& field_;
  ContourStats* stats_;
  int64_t cells_x_;
  VertexStore store_;
  // Vertex ids of the horizontal edges at the bottom (row J) and top (row
  // J + 1) of the current cell row, and of its vertical edges; touched_*
  // list the slots set since they were last cleared.
  std::pmr::vector<uint32_t>& bottom_;
  std::pmr::vector<uint32_t>& top_;
  std::pmr::vector<uint32_t>& vertical_;
  std::pmr::vector<uint32_t>& touched_bottom_;
  std::pmr::vector<uint32_t>& touched_top_;
  std::pmr::vector<uint32_t>& touched_vertical_;
  std::pmr::vector<uint8_t>& seen_;  // Loops' per-vertex marks
  int64_t row_ = -2;
};

}  // namespace

std::vector<ContourLoop> TraceContours(const Grid& grid, NodeView<double> values, double level,
                                       ContourStats* stats) {
  const PaddedField field(grid, values, level);
  // Padded nodes: I in [0, width + 1], J in [0, height + 1]; padded cells
  // (I, J) for I in [0, width], J in [0, height].
  const int64_t cells_x = int64_t{grid.width} + 1;
  const int64_t cells_y = int64_t{grid.height} + 1;
  ContourScratch memory;
  Tracer tracer(grid, field, stats, memory);
  std::vector<double> row0(cells_x + 1), row1(cells_x + 1);
  for (int64_t I = 0; I <= cells_x; ++I) row1[I] = field.Value(I, 0);
  for (int64_t J = 0; J < cells_y; ++J) {
    std::swap(row0, row1);
    for (int64_t I = 0; I <= cells_x; ++I) row1[I] = field.Value(I, J + 1);
    for (int64_t I = 0; I < cells_x; ++I) {
      const double v[4] = {row0[I], row0[I + 1], row1[I + 1], row1[I]};
      tracer.Cell(I, J, v);
    }
  }
  return tracer.Loops(nullptr);
}

std::vector<ContourLoop> TraceContoursNear(const Grid& grid, NodeView<double> values, double level,
                                           std::span<const uint32_t> nodes, ContourStats* stats,
                                           bool* complete, ContourScratch* scratch) {
  const PaddedField field(grid, values, level);
  const uint64_t cells_x = uint64_t{grid.width} + 1;
  const uint64_t cell_count = cells_x * (uint64_t{grid.height} + 1);
  // One bit per padded cell: the cells with a corner among `nodes`, visited
  // below in row-major order. Grid node (i, j) is padded node (i+1, j+1), a
  // corner of padded cells (i..i+1, j..j+1).
  ContourScratch own;
  ContourScratch& memory = scratch != nullptr ? *scratch : own;
  std::pmr::vector<uint64_t>& marked = memory.cell_marks;
  if (marked.size() != (cell_count + 63) / 64) marked.assign((cell_count + 63) / 64, 0);
  uint64_t first_word = marked.size(), last_word = 0;
  for (uint32_t n : nodes) {
    const uint64_t i = n % grid.width, j = n / grid.width;
    for (uint64_t J = j; J <= j + 1; ++J) {
      for (uint64_t I = i; I <= i + 1; ++I) {
        const uint64_t c = J * cells_x + I;
        marked[c / 64] |= uint64_t{1} << (c % 64);
        first_word = std::min(first_word, c / 64);
        last_word = std::max(last_word, c / 64);
      }
    }
  }
  Tracer tracer(grid, field, stats, memory);
  for (uint64_t w = first_word; w <= last_word && w < marked.size(); ++w) {
    for (uint64_t bits = marked[w]; bits != 0; bits &= bits - 1) {
      const uint64_t c = w * 64 + static_cast<uint64_t>(std::countr_zero(bits));
      const int64_t I = static_cast<int64_t>(c % cells_x), J = static_cast<int64_t>(c / cells_x);
      const double v[4] = {field.Value(I, J), field.Value(I + 1, J), field.Value(I + 1, J + 1),
                           field.Value(I, J + 1)};
      tracer.Cell(I, J, v);
    }
  }
  if (scratch != nullptr) {
    // Every marked word is one of the nodes' cells' words: clear those.
    for (uint32_t n : nodes) {
      const uint64_t i = n % grid.width, j = n / grid.width;
      marked[(j * cells_x + i) / 64] = 0;
      marked[(j * cells_x + i + 1) / 64] = 0;
      marked[((j + 1) * cells_x + i) / 64] = 0;
      marked[((j + 1) * cells_x + i + 1) / 64] = 0;
    }
  }
  return tracer.Loops(complete);
}

}  // namespace pocketing
