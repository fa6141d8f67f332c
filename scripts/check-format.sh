#!/usr/bin/env bash
# check-format.sh: fails (exit 1) when a C++ file git tracks under core/,
# server/, client/, tests/, bench/ or include/ is not formatted as the repo's
# .clang-format says, listing each such file with clang-format's diagnostics.
# Changes nothing (clang-format --dry-run --Werror). Exit 77 (skipped) when
# clang-format or git is missing or the tree is not a git checkout.
# Usage: scripts/check-format.sh [repo root]   (CLANG_FORMAT picks the binary)
set -uo pipefail
root=${1:-"$(dirname "$0")/.."}
cd "$root" || exit 1
clang_format=${CLANG_FORMAT:-clang-format}
if ! command -v "$clang_format" >/dev/null || ! command -v git >/dev/null ||
  ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "check-format.sh: skipped: needs $clang_format, git and a git checkout" >&2
  exit 77
fi
mapfile -t files < <(git ls-files -- core server client tests bench include |
  grep -E '\.(cc|h|cpp|hpp)$')
log=$(mktemp)
trap 'rm -f "$log"' EXIT
present=()
for f in "${files[@]}"; do [ -f "$f" ] && present+=("$f"); done  # skip deleted files
# One clang-format run for every file; its diagnostics name each bad file.
if "$clang_format" --dry-run --Werror "${present[@]}" 2>"$log"; then
  echo "check-format.sh: ${#present[@]} files formatted"
  exit 0
fi
mapfile -t bad < <(sed -nE 's/^([^:]+):[0-9]+:[0-9]+: error: .*/\1/p' "$log" | sort -u)
head -n 40 "$log" >&2
echo "check-format.sh: ${#bad[@]} of ${#present[@]} files need clang-format -i:" >&2
printf '  %s\n' "${bad[@]}" >&2
exit 1
