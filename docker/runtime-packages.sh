#!/usr/bin/env bash
# runtime-packages.sh: prints the Debian packages (as NAME=VERSION, one a
# line, sorted) that own the shared libraries the given binaries load, as ldd
# resolves them here. docker/Dockerfile's build stage runs it on pocketd and
# pocket and its runtime stage installs exactly that list, so the runtime image
# carries the libraries the binaries link and nothing else (no -dev packages,
# no compiler). Fails when a library is not found or belongs to no package.
# Usage: runtime-packages.sh BINARY...
set -euo pipefail

if [[ $# -eq 0 ]]; then
  echo "usage: runtime-packages.sh BINARY..." >&2
  exit 2
fi

# owner PATH: the package that ships PATH. With merged /usr a library may be
# recorded under /lib or under /usr/lib, so both spellings are asked.
owner() {
  local path=$1 alt
  local -a candidates=("$path" "$(realpath "$path")")
  case "$path" in
    /usr/*) alt=${path#/usr} ;;
    *) alt=/usr$path ;;
  esac
  candidates+=("$alt")
  for p in "${candidates[@]}"; do
    if out=$(dpkg-query -S "$p" 2>/dev/null); then
      # "libfoo1:amd64: /usr/lib/..." -> "libfoo1:amd64"
      echo "${out%%: *}" | head -n1
      return 0
    fi
  done
  echo "runtime-packages.sh: no package ships $path" >&2
  return 1
}

libraries=()
for binary in "$@"; do
  if ldd "$binary" | grep -q "not found"; then
    echo "runtime-packages.sh: $binary has unresolved libraries:" >&2
    ldd "$binary" | grep "not found" >&2
    exit 1
  fi
  # Lines look like "libz.so.1 => /lib/x86_64-linux-gnu/libz.so.1 (0x...)"
  # plus the loader "/lib64/ld-linux-x86-64.so.2 (0x...)".
  while read -r path; do
    libraries+=("$path")
  done < <(ldd "$binary" | awk '$2 == "=>" && $3 ~ /^\// {print $3} $1 ~ /^\// {print $1}')
done

packages=()
for lib in $(printf '%s\n' "${libraries[@]}" | sort -u); do
  packages+=("$(owner "$lib")")
done

for package in $(printf '%s\n' "${packages[@]}" | sort -u); do
  dpkg-query -W -f='${Package}=${Version}\n' "$package"
done
