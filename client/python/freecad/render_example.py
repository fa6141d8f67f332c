# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
#
# render_example.py: the picture in docs/python.md (docs/freecad_path.png): a face
# of lines, an arc, a B-spline and a circular hole (the face tests/frontend's
# FreeCAD test uses), its toolpath from the embedded `pocket` as a Path object,
# FreeCAD's 3D view saved as a PNG. Run in the FreeCAD GUI, e.g. headless:
#
#   POCKETING_SITE=venv/lib/python3.11/site-packages POCKETING_POCKET=build/client/pocket \
#   POCKETING_PNG=docs/freecad_path.png QTWEBENGINE_CHROMIUM_FLAGS=--no-sandbox \
#   xvfb-run -a -s "-screen 0 1600x1000x24" freecad client/python/freecad/render_example.py
#
# (the GUI ignores PYTHONPATH, hence POCKETING_SITE; Debian: freecad-python3, xvfb).
import math
import os
import sys
import traceback

status = 1
try:
    if os.environ.get("POCKETING_SITE"):
        sys.path.insert(0, os.path.abspath(os.environ["POCKETING_SITE"]))
    import FreeCAD
    import FreeCADGui
    import Part
    from FreeCAD import Vector as V

    from pocketing.freecad import path_from_face

    z = 0.0
    e1 = Part.LineSegment(V(0, 0, z), V(80, 0, z)).toShape()
    e2 = Part.ArcOfCircle(Part.Circle(V(80, 20, z), V(0, 0, 1), 20), -math.pi / 2, 0.0).toShape()
    e3 = Part.LineSegment(V(100, 20, z), V(100, 60, z)).toShape()
    bs = Part.BSplineCurve()
    bs.interpolate([V(100, 60, z), V(70, 70, z), V(30, 55, z), V(0, 60, z)])
    e5 = Part.LineSegment(V(0, 0, z), V(0, 60, z)).toShape()
    outer = Part.Wire(Part.__sortEdges__([e1, e2, e3, bs.toShape(), e5]))
    hole = Part.Wire([Part.Circle(V(40, 30, z), V(0, 0, 1), 8).toShape()])
    face = Part.Face([outer, hole])
    face.validate()
    result = path_from_face(face, 3.0, 4.0, pocket_binary=os.environ.get("POCKETING_POCKET") or None,
                            safe_height=5.0, machining={"finishPass": True}, label="freecad example")
    doc = FreeCAD.newDocument("PocketingExample")
    part = doc.addObject("Part::Feature", "Face")
    part.Shape = face
    path = doc.addObject("Path::Feature", "Toolpath")
    path.Path = result.path
    doc.recompute()
    part.ViewObject.ShapeColor = (0.80, 0.80, 0.85)
    path.ViewObject.LineWidth = 2
    view = FreeCADGui.activeDocument().activeView()
    view.viewIsometric()
    view.fitAll()
    out = os.path.abspath(os.environ.get("POCKETING_PNG", "freecad_path.png"))
    view.saveImage(out, 1200, 800, "White")
    FreeCAD.Console.PrintMessage(f"render_example: {out}: {len(result.passes)} passes, "
                                 f"{len(result.path.Commands)} commands\n")
    status = 0
except Exception:  # noqa: BLE001 - print it, then leave the GUI
    traceback.print_exc()
finally:
    os._exit(status)
