# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""PEP 517 build backend for the pocketing Python client (standard library only).

Why its own backend: `pip install client/python` must work offline on Debian's
Python, and setuptools in pip's isolated build environment would be downloaded
from PyPI. This backend needs nothing but the standard library and a protoc:

- the pocketing.v1 message stubs are generated from proto/pocketing/v1/pocketing.proto
  at build time (never committed) with the first protoc that understands proto3
  `optional` (protoc >= 3.15): $POCKETING_PROTOC, then `python -m grpc_tools.protoc`
  (a grpcio-tools from pip), then `protoc` on PATH (Debian's protobuf-compiler,
  the same version as python3-protobuf). Debian bookworm's python3-grpc-tools
  1.14.1 bundles protoc 3.5.1, which rejects `optional`; it is tried and skipped.
- the version is the server's: project(pocketing VERSION x.y.z) of the
  top-level CMakeLists.txt ($POCKETING_VERSION overrides).

It is also a command: `python3 pocketing_build.py --out DIR` writes the
generated modules (pocketing/v1/, pocketing/_version.py) into DIR, for running
the package from a source tree (tests/frontend does that through pip).
"""

from __future__ import annotations

import base64
import hashlib
import io
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import zipfile
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11: the metadata below is kept in sync by hand.
    tomllib = None

HERE = Path(__file__).resolve().parent.parent  # client/python (or an unpacked sdist)
PROTO_REL = Path("pocketing/v1/pocketing.proto")


def _project_root_candidates():
    # An sdist carries proto/ and VERSION next to pyproject.toml; a source tree
    # has them two levels up (client/python -> repository root).
    return [HERE, HERE.parent.parent]


def find_proto_dir() -> Path:
    env = os.environ.get("POCKETING_PROTO_DIR")
    candidates = [Path(env)] if env else []
    candidates += [root / "proto" for root in _project_root_candidates()]
    for c in candidates:
        if (c / PROTO_REL).is_file():
            return c
    raise RuntimeError(
        "pocketing_build: proto/pocketing/v1/pocketing.proto not found (looked in "
        + ", ".join(str(c) for c in candidates) + "); set POCKETING_PROTO_DIR")


def find_version() -> str:
    env = os.environ.get("POCKETING_VERSION")
    if env:
        return env
    for root in _project_root_candidates():
        if (root / "VERSION").is_file():
            return (root / "VERSION").read_text().strip()
        cmake = root / "CMakeLists.txt"
        if cmake.is_file():
            m = re.search(r"project\(\s*pocketing\s+VERSION\s+([0-9][0-9A-Za-z.]*)", cmake.read_text())
            if m:
                return m.group(1)
    raise RuntimeError("pocketing_build: no project(pocketing VERSION ...) found; set POCKETING_VERSION")


def _protoc_version(cmd) -> tuple:
    try:
        out = subprocess.run(cmd + ["--version"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return ()
    m = re.search(r"(\d+)\.(\d+)(?:\.(\d+))?", out.stdout + out.stderr)
    if out.returncode != 0 or not m:
        return ()
    return tuple(int(g or 0) for g in m.groups())


def find_protoc():
    """The protoc command (a list) and its version; proto3 optional needs >= 3.15."""
    tried = []
    candidates = []
    if os.environ.get("POCKETING_PROTOC"):
        candidates.append(os.environ["POCKETING_PROTOC"].split())
    candidates.append([sys.executable, "-m", "grpc_tools.protoc"])
    if shutil.which("protoc"):
        candidates.append([shutil.which("protoc")])
    for cmd in candidates:
        version = _protoc_version(cmd)
        tried.append(f"{' '.join(cmd)}: {'.'.join(map(str, version)) or 'not runnable'}")
        if version >= (3, 15):
            return cmd, version
    raise RuntimeError(
        "pocketing_build: no protoc >= 3.15 (proto3 optional) found; tried: " + "; ".join(tried)
        + ". On Debian: apt-get install protobuf-compiler")


def generate(out_dir: Path) -> list[Path]:
    """Writes pocketing/v1/{__init__,pocketing_pb2}.py(+.pyi) and pocketing/_version.py."""
    out_dir = Path(out_dir)
    proto_dir = find_proto_dir()
    protoc, version = find_protoc()
    (out_dir / "pocketing" / "v1").mkdir(parents=True, exist_ok=True)
    args = protoc + [f"-I{proto_dir}", f"--python_out={out_dir}"]
    if version >= (3, 20):
        args.append(f"--pyi_out={out_dir}")
    args.append(str(proto_dir / PROTO_REL))
    run = subprocess.run(args, capture_output=True, text=True, timeout=120)
    if run.returncode != 0:
        raise RuntimeError(f"pocketing_build: {' '.join(args)} failed:\n{run.stderr}")
    init = out_dir / "pocketing" / "v1" / "__init__.py"
    init.write_text('"""pocketing.v1 messages, generated from proto/pocketing/v1/pocketing.proto."""\n')
    proto_sha = hashlib.sha256((proto_dir / PROTO_REL).read_bytes()).hexdigest()
    (out_dir / "pocketing" / "_version.py").write_text(
        "# Generated by pocketing_build at build time.\n"
        f"__version__ = {find_version()!r}\n"
        f"PROTO_SHA256 = {proto_sha!r}\n"
        f"PROTOC_VERSION = {'.'.join(map(str, version))!r}\n")
    return sorted(p for p in out_dir.rglob("*") if p.is_file())


# --- metadata -----------------------------------------------------------------

def _pyproject() -> dict:
    if tomllib is None:
        return {"project": {"name": "pocketing", "description": "Python client for pocketd",
                            "requires-python": ">=3.9",
                            "dependencies": ["grpcio>=1.51", "protobuf>=4.21"],
                            "optional-dependencies": {}}}
    with open(HERE / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


def _metadata(version: str) -> str:
    p = _pyproject()["project"]
    lines = ["Metadata-Version: 2.1", f"Name: {p['name']}", f"Version: {version}",
             f"Summary: {p.get('description', '')}", "License: Apache-2.0",
             f"Requires-Python: {p.get('requires-python', '>=3.9')}"]
    lines += [f"Requires-Dist: {d}" for d in p.get("dependencies", [])]
    for extra, deps in p.get("optional-dependencies", {}).items():
        lines.append(f"Provides-Extra: {extra}")
        lines += [f'Requires-Dist: {d}; extra == "{extra}"' for d in deps]
    text = "\n".join(lines) + "\n"
    readme = HERE / "README.md"
    if readme.is_file():
        text += "Description-Content-Type: text/markdown\n\n" + readme.read_text()
    return text


def _dist_info(version: str) -> str:
    return f"pocketing-{version}.dist-info"


_WHEEL = "Wheel-Version: 1.0\nGenerator: pocketing_build\nRoot-Is-Purelib: true\nTag: py3-none-any\n"


# --- PEP 517 hooks --------------------------------------------------------------

def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    version = find_version()
    d = Path(metadata_directory) / _dist_info(version)
    d.mkdir(parents=True, exist_ok=True)
    (d / "METADATA").write_text(_metadata(version))
    (d / "WHEEL").write_text(_WHEEL)
    return d.name


def _package_sources():
    src = HERE / "pocketing"
    for path in sorted(src.rglob("*")):
        rel = path.relative_to(HERE).as_posix()
        # pocketing/v1 and _version.py are generated; a stale copy left by
        # `--out client/python` is not packaged.
        if rel.startswith("pocketing/v1/") or rel == "pocketing/_version.py":
            continue
        if path.is_file() and "__pycache__" not in path.parts and path.suffix in (".py", ".typed"):
            yield path, rel


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    version = find_version()
    name = f"pocketing-{version}-py3-none-any.whl"
    records = []

    def add(zf, arcname, data: bytes):
        zf.writestr(zipfile.ZipInfo(arcname, date_time=(2026, 1, 1, 0, 0, 0)), data)
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
        records.append(f"{arcname},sha256={digest},{len(data)}")

    with tempfile.TemporaryDirectory(prefix="pocketing-build-") as tmp:
        generated = generate(Path(tmp))
        path = Path(wheel_directory) / name
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            for src, arc in _package_sources():
                add(zf, arc, src.read_bytes())
            for g in generated:
                add(zf, g.relative_to(tmp).as_posix(), g.read_bytes())
            info = _dist_info(version)
            add(zf, f"{info}/METADATA", _metadata(version).encode())
            add(zf, f"{info}/WHEEL", _WHEEL.encode())
            add(zf, f"{info}/top_level.txt", b"pocketing\n")
            records.append(f"{info}/RECORD,,")
            zf.writestr(f"{info}/RECORD", "\n".join(records) + "\n")
    return name


def build_sdist(sdist_directory, config_settings=None):
    """An sdist that builds without the repository: proto/ and VERSION inside."""
    version = find_version()
    base = f"pocketing-{version}"
    name = f"{base}.tar.gz"
    proto_dir = find_proto_dir()
    with tarfile.open(Path(sdist_directory) / name, "w:gz", format=tarfile.PAX_FORMAT) as tf:
        def add_bytes(arc, data: bytes):
            ti = tarfile.TarInfo(f"{base}/{arc}")
            ti.size = len(data)
            ti.mtime = 1767225600
            tf.addfile(ti, io.BytesIO(data))
        extras = sorted(p.relative_to(HERE).as_posix() for p in (HERE / "freecad").glob("*") if p.is_file())
        for f in ["pyproject.toml", "README.md", ".gitignore", "build_backend/pocketing_build.py"] + extras:
            if (HERE / f).is_file():
                add_bytes(f, (HERE / f).read_bytes())
        for src, arc in _package_sources():
            add_bytes(arc, src.read_bytes())
        add_bytes(f"proto/{PROTO_REL.as_posix()}", (proto_dir / PROTO_REL).read_bytes())
        add_bytes("VERSION", (version + "\n").encode())
        add_bytes("PKG-INFO", _metadata(version).encode())
    return name


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="directory to write pocketing/v1 and _version.py into")
    a = parser.parse_args()
    for p in generate(Path(a.out)):
        print(p)
