#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""Writes the DXF fixtures of tests/client/dxf_input_test.cc with ezdxf.

ezdxf plays "another program": the files are what it writes, not what our
reader expects. Run with Debian's python3 (apt-get install python3-ezdxf):
    /usr/bin/python3 tests/client/data/dxf/make_fixtures.py
The expected islands (centres, radii) are listed in dxf_input_test.cc.
"""

import os

import ezdxf

HERE = os.path.dirname(os.path.abspath(__file__))


def plate_with_blocks():
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4  # millimetres
    doc.layers.add("PLATE")
    doc.layers.add("HOLES")
    msp = doc.modelspace()
    # The plate: 160 x 100 mm.
    msp.add_lwpolyline([(0, 0), (160, 0), (160, 100), (0, 100)], close=True,
                       dxfattribs={"layer": "PLATE"})

    # HOLE: a circle of radius 3 about the block's base point (10, 10).
    hole = doc.blocks.new("HOLE", base_point=(10, 10))
    hole.add_circle((10, 10), 3)  # layer "0": takes the INSERT's layer
    hole.add_attdef("DIA", (10, 14), dxfattribs={"height": 1})

    # Q: a quarter disk of radius 5 in the first quadrant, base point (0, 0);
    # it has no mirror symmetry about the axes, so a mirror shows.
    q = doc.blocks.new("Q")
    q.add_arc((0, 0), 5, 0, 90)
    q.add_line((0, 5), (0, 0))
    q.add_line((0, 0), (5, 0))

    # Plain INSERT with an attribute.
    ref = msp.add_blockref("HOLE", (20, 20), dxfattribs={"layer": "HOLES"})
    ref.add_attrib("DIA", "6", (20, 24))
    # Uniform scale 1.5 and rotation 30 degrees: radius 4.5 at (140, 20).
    msp.add_blockref("HOLE", (140, 20), dxfattribs={
        "layer": "HOLES", "xscale": 1.5, "yscale": 1.5, "rotation": 30})
    # MINSERT: 4 columns x 2 rows, spacing 15 (columns) and 12 (rows), not
    # scaled by the block scale 0.5: radius 1.5 at (40 + 15 i, 60 + 12 j).
    grid = msp.add_blockref("HOLE", (40, 60), dxfattribs={
        "layer": "HOLES", "xscale": 0.5, "yscale": 0.5})
    grid.grid(size=(2, 4), spacing=(12, 15))
    # Rotated MINSERT: rotation 90, 3 columns spacing 10: the grid runs up
    # the y axis: radius 3 at (130, 45 + 10 i).
    rot = msp.add_blockref("HOLE", (130, 45), dxfattribs={
        "layer": "HOLES", "rotation": 90})
    rot.grid(size=(1, 3), spacing=(1, 10))
    # Mirrored quarter disk (xscale -1) rotated 90, corner at (80, 30): the
    # mirror takes it to the second quadrant, the rotation to the third, so
    # it lies in x 75..80, y 25..30 (unmirrored it would be above y 30).
    msp.add_blockref("Q", (80, 30), dxfattribs={"xscale": -1, "rotation": 90})
    # Non-uniform scale: the radius-3 circle becomes an ellipse with
    # semi-axes 6 (x) and 3 (y) centred at (30, 85).
    msp.add_blockref("HOLE", (30, 85), dxfattribs={"xscale": 2, "yscale": 1})
    return doc


def main():
    doc = plate_with_blocks()
    doc.saveas(os.path.join(HERE, "plate_blocks.dxf"))
    doc.saveas(os.path.join(HERE, "plate_blocks_binary.dxf"), fmt="bin")


if __name__ == "__main__":
    main()
