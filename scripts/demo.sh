#!/usr/bin/env bash
# demo.sh: installs what the build needs, builds Release and runs the main job
# on a bundled example. Usage: scripts/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

scripts/install-deps.sh

build="$root/build/release"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPOCKETING_BUILD_TESTS=OFF
ninja -C "$build" levels_demo

out="$root/out"
mkdir -p "$out"
"$build/examples/levels_demo" exact 0.5 "$out/levels.txt"
echo "demo.sh: the toolpath's points are in $out/levels.txt"
