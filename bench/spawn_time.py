#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""spawn_time: the wall time of a command as a process, min and median of N
runs (os.posix_spawnp, then waitpid; stdout and stderr discarded). Exit
status 1 when a run fails.

Usage: bench/spawn_time.py N COMMAND [ARG...]
"""

import os
import statistics
import sys
import time


def main():
    if len(sys.argv) < 3 or not sys.argv[1].isdigit() or not 1 <= int(sys.argv[1]) <= 10000:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    runs, cmd = int(sys.argv[1]), sys.argv[2:]
    null = os.open(os.devnull, os.O_WRONLY)
    seconds = []
    for _ in range(runs):
        t = time.perf_counter()
        pid = os.posix_spawnp(cmd[0], cmd, dict(os.environ),
                              file_actions=[(os.POSIX_SPAWN_DUP2, null, 1),
                                            (os.POSIX_SPAWN_DUP2, null, 2)])
        _, status = os.waitpid(pid, 0)
        seconds.append(time.perf_counter() - t)
        if status != 0:
            print(f"spawn_time: {cmd[0]} exited with status {status}", file=sys.stderr)
            return 1
    print(f"min {min(seconds) * 1e3:.2f} ms  median {statistics.median(seconds) * 1e3:.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
