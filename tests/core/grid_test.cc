// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/grid.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace pocketing {
namespace {

Grid MakeGrid(uint32_t w, uint32_t hgt) {
  Grid g;
  g.h = 0.5;
  g.width = w;
  g.height = hgt;
  return g;
}

TEST(NodeLayoutTest, RowMajorIsTheNodeIndex) {
  const Grid g = MakeGrid(7, 5);
  const NodeLayout layout = NodeLayout::RowMajor(g);
  EXPECT_EQ(layout.slot_count(), 35u);
  for (uint32_t j = 0; j < g.height; ++j) {
    for (uint32_t i = 0; i < g.width; ++i) {
      EXPECT_EQ(layout.Slot(i, j), g.Index(i, j));
      EXPECT_EQ(layout.SlotOf(g.Index(i, j)), g.Index(i, j));
    }
  }
}

TEST(NodeLayoutTest, GroupedPlacesEightRowsPerColumnLine) {
  // 5 columns, 19 rows: two full groups and a last one of 3 rows, padded
  // to 8 (24 rows of slots).
  const Grid g = MakeGrid(5, 19);
  const NodeLayout layout = NodeLayout::Grouped(g);
  EXPECT_EQ(layout.slot_count(), 5u * 24u);
  // The formula: (j / 8)·8·width + 8·i + j mod 8.
  EXPECT_EQ(layout.Slot(0, 0), 0u);
  EXPECT_EQ(layout.Slot(0, 7), 7u);
  EXPECT_EQ(layout.Slot(1, 0), 8u);
  EXPECT_EQ(layout.Slot(4, 7), 39u);
  EXPECT_EQ(layout.Slot(0, 8), 40u);
  EXPECT_EQ(layout.Slot(3, 18), 80u + 24u + 2u);
  // A bijection from the nodes into [0, slot_count), agreeing with SlotOf.
  std::vector<int> hits(layout.slot_count(), 0);
  for (uint32_t j = 0; j < g.height; ++j) {
    for (uint32_t i = 0; i < g.width; ++i) {
      const uint64_t slot = layout.Slot(i, j);
      ASSERT_LT(slot, layout.slot_count());
      ++hits[slot];
      EXPECT_EQ(layout.SlotOf(g.Index(i, j)), slot);
    }
  }
  int used = 0;
  for (int h : hits) {
    EXPECT_LE(h, 1);
    used += h;
  }
  EXPECT_EQ(used, 5 * 19);
}

TEST(NodeViewTest, ReadsByIndexAndByCoordinatesInEitherLayout) {
  const Grid g = MakeGrid(6, 11);
  const NodeLayout grouped = NodeLayout::Grouped(g);
  std::vector<double> row_major(g.node_count()), stored(grouped.slot_count(), -1.0);
  for (uint32_t j = 0; j < g.height; ++j) {
    for (uint32_t i = 0; i < g.width; ++i) {
      row_major[g.Index(i, j)] = 100.0 * j + i;
      stored[grouped.Slot(i, j)] = 100.0 * j + i;
    }
  }
  const NodeView<double> a(row_major, g), b(stored.data(), grouped);
  EXPECT_EQ(a.size(), g.node_count());
  EXPECT_EQ(b.size(), g.node_count());
  for (uint32_t j = 0; j < g.height; ++j) {
    for (uint32_t i = 0; i < g.width; ++i) {
      EXPECT_EQ(a.at(i, j), 100.0 * j + i);
      EXPECT_EQ(b.at(i, j), 100.0 * j + i);
      EXPECT_EQ(a[g.Index(i, j)], 100.0 * j + i);
      EXPECT_EQ(b[g.Index(i, j)], 100.0 * j + i);
    }
  }
  const NodeView<double> none;
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(none.size(), 0u);
}

}  // namespace
}  // namespace pocketing
