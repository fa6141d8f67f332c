#!/usr/bin/env bash
# test.sh: installs what the build needs, builds everything and runs every
# test. Exits non-zero on any failure. Usage: scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
jobs=$(nproc)

scripts/install-deps.sh

build="$root/build/test"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
ninja -C "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600
# ---- Stage: the container image. docker/test-image.sh builds docker/Dockerfile
# with podman on a debootstrap minbase root (cached between runs), then runs
# the image's pocketd by chroot and calls it with the pocket built above. It
# skips, announcing it loudly, only where podman or debootstrap cannot be used.
echo "test.sh: image stage: docker/test-image.sh"
docker/test-image.sh --pocket "$build/client/pocket"
# ---- End of the container image stage.

echo "test.sh: all tests passed"
