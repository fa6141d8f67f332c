#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""frontend_harness: runs one frontend test suite against a real pocketd.

1. Skips loudly (exit 77, ctest SKIP_RETURN_CODE) when a module the suite needs
   (--require) is missing from this interpreter (Debian's /usr/bin/python3).
2. Installs client/python the way a user does, offline: a venv with
   --system-site-packages (Debian's python3-grpcio, python3-protobuf, ...) and
   `pip install --no-index client/python`; the package's build backend
   generates the pocketing.v1 stubs from proto/ (into the wheel, in a temp dir
   under the build tree; the source tree gets nothing).
3. Starts the built pocketd on 127.0.0.1:0 (--port-file), waits at most 20 s
   for the port.
4. Runs the suite (unittest) with the venv's python, at most --timeout seconds,
   with POCKETING_TEST_ADDRESS, POCKETING_TEST_SERVER_LOG,
   POCKETING_TEST_SOURCE_DIR and POCKETING_TEST_VERSION set.
5. Checks that pocketd is still running after the suite, stops it with SIGTERM
   (drain) and requires exit 0 within 30 s; kills it otherwise. Removes the temp
   dir (kept with --keep). Prints pocketd's log when anything failed.
"""

import argparse
import importlib.util
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pocketd", required=True)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--work-dir", required=True)
    ap.add_argument("--suite", required=True, help="the unittest file to run")
    ap.add_argument("--version", required=True, help="the project version (CMake PROJECT_VERSION)")
    ap.add_argument("--require", action="append", default=[], help="a module the suite needs")
    ap.add_argument("--runner", choices=["python", "freecadcmd"], default="python",
                    help="python: the venv's python; freecadcmd: headless FreeCAD with the venv's "
                         "site-packages on PYTHONPATH (the result comes back in a JSON file)")
    ap.add_argument("--pocket", default="", help="the built pocket (POCKETING_TEST_POCKET)")
    ap.add_argument("--timeout", type=float, default=240)
    ap.add_argument("--keep", action="store_true")
    a = ap.parse_args()
    for name in ("pocketd", "pocket", "source_dir", "work_dir", "suite"):
        if getattr(a, name):
            setattr(a, name, os.path.abspath(getattr(a, name)))

    missing = [m for m in a.require if importlib.util.find_spec(m) is None]
    if missing:
        print(f"SKIPPED: {sys.executable} lacks {', '.join(missing)} "
              f"(Debian: apt-get install {' '.join('python3-' + m for m in missing)}); "
              f"{os.path.basename(a.suite)} NOT RUN", flush=True)
        return SKIP

    freecadcmd = shutil.which("freecadcmd") if a.runner == "freecadcmd" else None
    if a.runner == "freecadcmd" and not freecadcmd:
        print("SKIPPED: freecadcmd not found (Debian: apt-get install freecad-python3, which "
              f"scripts/install-deps.sh installs); {os.path.basename(a.suite)} NOT RUN", flush=True)
        return SKIP

    os.makedirs(a.work_dir, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=os.path.splitext(os.path.basename(a.suite))[0] + "-", dir=a.work_dir)
    server = None
    log_path = os.path.join(tmp, "pocketd.log")
    ok = False
    try:
        venv = os.path.join(tmp, "venv")
        run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", venv], 120)
        python = os.path.join(venv, "bin", "python")
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", PIP_NO_INPUT="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
        # System pip installing into the venv (--python), offline (--no-index):
        # the dependencies must be satisfied by Debian's packages.
        run([sys.executable, "-m", "pip", "--python", python, "install", "--no-index", "--no-cache-dir",
             os.path.join(a.source_dir, "client", "python")], 300, env=env)

        port_file = os.path.join(tmp, "pocketd.port")
        with open(log_path, "wb") as log:
            server = subprocess.Popen(
                [a.pocketd, "--listen=127.0.0.1:0", f"--port-file={port_file}", "--workers=2",
                 "--queue=8", "--grace=10"], stdout=log, stderr=subprocess.STDOUT, cwd=tmp)
        give_up = time.monotonic() + 20
        port = ""
        while not port:
            if server.poll() is not None:
                raise RuntimeError(f"pocketd exited with {server.returncode} before listening")
            if time.monotonic() > give_up:
                raise RuntimeError("no port file from pocketd after 20 s")
            if os.path.exists(port_file):
                port = open(port_file).read().strip()
            time.sleep(0.01)
        address = f"127.0.0.1:{port}"
        print(f"pocketd listening on {address}", flush=True)

        suite_env = dict(env, POCKETING_TEST_ADDRESS=address, POCKETING_TEST_SERVER_LOG=log_path,
                         POCKETING_TEST_SOURCE_DIR=a.source_dir, POCKETING_TEST_VERSION=a.version,
                         POCKETING_TEST_POCKET=a.pocket, POCKETING_TEST_POCKETD=a.pocketd)
        try:
            if a.runner == "python":
                result = subprocess.run([python, a.suite, "-v"], env=suite_env, cwd=tmp, timeout=a.timeout)
                suite_ok = result.returncode == 0
                if not suite_ok:
                    print(f"FAILED: {os.path.basename(a.suite)} exited {result.returncode}", flush=True)
            else:
                suite_ok = run_freecadcmd(freecadcmd, python, a.suite, suite_env, tmp, a.timeout)
        except subprocess.TimeoutExpired:
            print(f"FAILED: {os.path.basename(a.suite)} ran past {a.timeout} s", flush=True)
            suite_ok = False

        if server.poll() is not None:
            print(f"FAILED: pocketd exited ({server.returncode}) during the suite", flush=True)
            suite_ok = False
        else:
            server.send_signal(signal.SIGTERM)
            try:
                code = server.wait(30)
            except subprocess.TimeoutExpired:
                print("FAILED: pocketd did not exit within 30 s of SIGTERM", flush=True)
                suite_ok = False
            else:
                if code != 0:
                    print(f"FAILED: pocketd exited {code} after SIGTERM", flush=True)
                    suite_ok = False
        ok = suite_ok
    finally:
        if server is not None and server.poll() is None:
            server.kill()
            server.wait(10)
        if not ok and os.path.exists(log_path):
            print("---- pocketd log (last 60 lines) ----")
            with open(log_path, errors="replace") as f:
                print("".join(f.readlines()[-60:]))
        if a.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0 if ok else 1


def run_freecadcmd(freecadcmd, python, suite, env, tmp, timeout) -> bool:
    """Runs suite in freecadcmd; its exit status does not follow the script's, so
    the suite writes its result to POCKETING_TEST_RESULT."""
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, timeout=60, check=True).stdout.strip()
    result_path = os.path.join(tmp, "freecad-result.json")
    env = dict(env, POCKETING_TEST_RESULT=result_path, HOME=tmp,  # FreeCAD writes its config in HOME
               PYTHONPATH=os.pathsep.join(p for p in (site, env.get("PYTHONPATH", "")) if p))
    r = subprocess.run([freecadcmd, suite], env=env, cwd=tmp, timeout=timeout, capture_output=True, text=True)
    if not os.path.exists(result_path):
        print(f"FAILED: freecadcmd {os.path.basename(suite)} wrote no result (exit {r.returncode})\n"
              f"{r.stdout[-4000:]}\n{r.stderr[-4000:]}", flush=True)
        return False
    import json

    report = json.load(open(result_path))
    print(report["output"], flush=True)
    if report["run"] == 0 or report["failures"] or report["errors"]:
        print(f"FAILED: {report['run']} run, {report['failures']} failures, {report['errors']} errors", flush=True)
        return False
    return True


def run(cmd, timeout, env=None):
    r = subprocess.run(cmd, env=env, timeout=timeout, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}:\n{r.stdout}\n{r.stderr}")
    return r


if __name__ == "__main__":
    sys.exit(main())
