#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""write_drawing_seeds: regenerates corpus_dxf/ and corpus_svg/, the seed
corpora of dxf_fuzzer and svg_fuzzer (see CMakeLists.txt).

Each seed is one options byte (drawing_fuzz.h: 0 the defaults, 4 strict) and
a drawing: examples/*.dxf and examples/*.svg, tests/client/data/, 
tests/drawings/fixtures/*.svg,
and the drawings of
tests/drawings/corpus_test.py (written by ezdxf; DXF cut down to their
BLOCKS and ENTITIES sections, which is what our reader reads, so that the
seeds stay a few KB). Usage (Debian's python3, python3-ezdxf):
  /usr/bin/python3 tests/fuzz/write_drawing_seeds.py
"""

import glob
import os
import shutil
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tests", "drawings"))
import corpus_test  # noqa: E402

MAX_SEED = 16384


def dxf_sections(text, keep=("HEADER", "BLOCKS", "ENTITIES")):
    lines = text.splitlines()
    out, i = [], 0
    while i + 1 < len(lines):
        if lines[i].strip() == "0" and lines[i + 1].strip() == "SECTION":
            name = lines[i + 3].strip() if i + 3 < len(lines) else ""
            j = i
            while j + 1 < len(lines) and not (lines[j].strip() == "0" and
                                              lines[j + 1].strip() == "ENDSEC"):
                j += 2
            section = lines[i:j + 2]
            if name == "HEADER":  # keep only $INSUNITS
                kept = section[:4]
                for k in range(4, len(section) - 2, 2):
                    if section[k].strip() == "9" and section[k + 1].strip() == "$INSUNITS":
                        kept += section[k:k + 4]
                section = kept + section[-2:]
            if name in keep:
                out.extend(section)
            i = j + 2
        else:
            i += 2
    out += ["  0", "EOF"]
    return "\n".join(out) + "\n"


def write(directory, name, text, options=(0,)):
    data = text if isinstance(text, bytes) else text.encode("utf-8")
    if len(data) > MAX_SEED:
        print("skipped %s (%d bytes)" % (name, len(data)))
        return
    for o in options:
        with open(os.path.join(directory, "%s-%d" % (name, o)), "wb") as f:
            f.write(bytes([o]) + data)


def main():
    dxf_dir = os.path.join(HERE, "corpus_dxf")
    svg_dir = os.path.join(HERE, "corpus_svg")
    for d in (dxf_dir, svg_dir):
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
    for path in sorted(glob.glob(os.path.join(ROOT, "examples", "*.dxf"))):
        write(dxf_dir, "example-" + os.path.basename(path), open(path).read())
    for path in sorted(glob.glob(os.path.join(ROOT, "examples", "*.svg"))):
        write(svg_dir, "example-" + os.path.basename(path), open(path).read())
    for ext, directory in (("dxf", dxf_dir), ("svg", svg_dir)):
        for path in sorted(glob.glob(os.path.join(ROOT, "tests", "client", "data", ext, "*." + ext))):
            raw = open(path, "rb").read()
            if ext == "dxf" and not raw.startswith(b"AutoCAD Binary DXF"):
                raw = dxf_sections(raw.decode("utf-8", "replace"))
            write(directory, "data-" + os.path.basename(path), raw)
    for path in sorted(glob.glob(os.path.join(ROOT, "tests", "drawings", "fixtures", "*.svg"))):
        write(svg_dir, "fixture-" + os.path.basename(path), open(path).read())
    tmp = tempfile.mkdtemp(prefix="pocketing-seeds-")
    try:
        for make in corpus_test.GENERATED:
            make(tmp)
        for path in sorted(glob.glob(os.path.join(tmp, "*"))):
            name = "corpus-" + os.path.basename(path)
            text = open(path, encoding="utf-8").read()
            if path.endswith(".dxf"):
                write(dxf_dir, name, dxf_sections(text), options=(0, 4))
            else:
                write(svg_dir, name, text, options=(0, 4))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("%d DXF seeds, %d SVG seeds" % (len(os.listdir(dxf_dir)), len(os.listdir(svg_dir))))


if __name__ == "__main__":
    main()
