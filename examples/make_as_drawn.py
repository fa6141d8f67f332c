#!/usr/bin/python3
"""Writes examples/as_drawn.dxf with ezdxf (Debian's python3-ezdxf), the way a
CAD program writes a real part drawing, with the three things a reader must
get right to cut what was drawn:

  1. A 90 x 60 plate whose four 12 mm holes are INSERTs of one BLOCK (two of
     them rotated, one mirrored), plus a MINSERT row of three 6 mm holes.
  2. Two overlapping 40 x 30 rectangles (x 110..150 and 130..170): even-odd over
     all closed loops, as a HATCH fills them, gives two L-shaped pockets that
     meet at the two crossing points.
  3. A 60 x 40 rounded part with a stray centre line across it (an open LINE on
     layer CENTER), which is skipped with a warning naming it.

Usage: /usr/bin/python3 examples/make_as_drawn.py [OUT.dxf]
"""
import sys

import ezdxf

out = sys.argv[1] if len(sys.argv) > 1 else "examples/as_drawn.dxf"
doc = ezdxf.new("R2010", setup=False)
doc.header["$INSUNITS"] = 4  # millimetres
doc.layers.add("HOLES")
doc.layers.add("CENTER")
msp = doc.modelspace()

# 1. The plate and its block-placed holes. The block's base point is its
# centre, so each INSERT's insertion point is a hole's centre.
hole = doc.blocks.new(name="HOLE12", base_point=(0, 0))
hole.add_circle((0, 0), 6, dxfattribs={"layer": "0"})
small = doc.blocks.new(name="HOLE6", base_point=(0, 0))
small.add_circle((0, 0), 3, dxfattribs={"layer": "0"})
msp.add_lwpolyline([(0, 0), (90, 0), (90, 60), (0, 60)], close=True)
msp.add_blockref("HOLE12", (18, 18), dxfattribs={"layer": "HOLES"})
msp.add_blockref("HOLE12", (72, 18), dxfattribs={"layer": "HOLES", "rotation": 90})
msp.add_blockref("HOLE12", (72, 42), dxfattribs={"layer": "HOLES", "rotation": 45})
msp.add_blockref("HOLE12", (18, 42), dxfattribs={"layer": "HOLES", "xscale": -1})
row = msp.add_blockref("HOLE6", (33, 30), dxfattribs={"layer": "HOLES"})
row.grid(size=(1, 3), spacing=(1, 12))  # MINSERT: 1 row, 3 columns 12 apart

# 2. Two overlapping rectangles.
msp.add_lwpolyline([(110, 15), (150, 15), (150, 45), (110, 45)], close=True)
msp.add_lwpolyline([(130, 0), (170, 0), (170, 30), (130, 30)], close=True)

# 3. A rounded part (bulge polyline) with a stray centre line across it.
b = 0.41421356237309503  # tan(22.5 deg): a quarter circle
msp.add_lwpolyline(
    [(195, 10, 0, 0, 0), (245, 10, 0, 0, b), (250, 15, 0, 0, 0), (250, 45, 0, 0, b),
     (245, 50, 0, 0, 0), (195, 50, 0, 0, b), (190, 45, 0, 0, 0), (190, 15, 0, 0, b)],
    format="xyseb", close=True)
msp.add_line((185, 30), (255, 30), dxfattribs={"layer": "CENTER"})

doc.saveas(out)
