#!/usr/bin/env bash
# install-deps.sh: installs every Debian package the build, the tests, the
# benchmarks and the image test need. Idempotent, non-interactive, run as root.
# This is the only script in the repository that installs packages.
#
# Usage: scripts/install-deps.sh [--build-only]
#   (no flag)     every package below: what scripts/test.sh needs.
#   --build-only  all but TEST_ONLY_PACKAGES: what a Release build of pocketd
#                 and pocket alone needs (docker/Dockerfile's build stage, which
#                 configures with POCKETING_BUILD_TESTS=OFF and
#                 POCKETING_BUILD_BENCH=OFF). A package added to PACKAGES is
#                 installed in both modes unless it is listed there too.
set -euo pipefail

PACKAGES=(
  # Toolchain.
  build-essential cmake ninja-build pkg-config g++ clang clang-format
  libclang-rt-14-dev
  # Service stack.
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libabsl-dev libspdlog-dev libfmt-dev grpc-proto
  # pocketd --metrics-listen's HTTP server (MIT).
  libcivetweb-dev
  golang-github-gogo-googleapis-dev
  # Tests and benchmarks.
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  # Client input formats (BSD / Boost / MIT licensed; libdime: tests only).
  libdime-dev libsvgpp-dev libboost-dev libxml2-dev
  # Benchmark peers and plots (not linked into what ships).
  libpolyclipping-dev python3 python3-numpy python3-scikit-fmm python3-scipy python3-skimage
  python3-matplotlib python3-grpcio python3-yaml
  # Drawing corpus tests: ezdxf writes DXF as another program would, shapely
  # (GEOS) checks the toolpaths independently of our readers; librecad-data's
  # part library (GPL, read by the test only) holds DXF files another CAD
  # program wrote.
  python3-ezdxf python3-shapely librecad-data
  # Python client package (client/python) and its frontend tests: pip builds
  # it offline into a venv that sees Debian's python3-grpcio and python3-protobuf.
  python3-protobuf python3-pip python3-venv
  # FreeCAD integration test (headless freecadcmd; about 170 MB of packages).
  freecad-python3
  # Output checks.
  libxml2-utils librsvg2-bin
  # Container image build and test (ccache: the image build's compile cache;
  # iproute2: the image test's private loopback).
  podman buildah debootstrap ccache iproute2
  # TLS tests: the openssl command makes their certificates; the metrics
  # test parses the exposition with the Prometheus client's own parser.
  openssl python3-prometheus-client
  # Misc.
  procps time ca-certificates
)

# TEST_ONLY_PACKAGES: what only the tests, benchmarks, checks and the image
# test use; --build-only skips them.
TEST_ONLY_PACKAGES=(
  clang clang-format libclang-rt-14-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev libdime-dev
  libpolyclipping-dev python3 python3-numpy python3-scikit-fmm python3-scipy python3-skimage
  python3-matplotlib python3-grpcio python3-yaml python3-ezdxf python3-shapely librecad-data
  python3-protobuf python3-pip python3-venv freecad-python3
  libxml2-utils librsvg2-bin
  podman buildah debootstrap iproute2
  procps time openssl python3-prometheus-client
)

case "${1:-}" in
  "") ;;
  --build-only)
    kept=()
    for p in "${PACKAGES[@]}"; do
      [[ " ${TEST_ONLY_PACKAGES[*]} " == *" $p "* ]] || kept+=("$p")
    done
    PACKAGES=("${kept[@]}")
    ;;
  *)
    echo "install-deps.sh: unknown argument '$1' (usage: install-deps.sh [--build-only])" >&2
    exit 2
    ;;
esac

if [[ "$(id -u)" != 0 ]]; then
  if command -v sudo >/dev/null; then exec sudo -E "$0" "$@"; fi
  echo "install-deps.sh: must run as root" >&2
  exit 1
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps.sh: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${missing[@]}"
