#!/usr/bin/env bash
# Formatting check (CI, scripts/test.sh): every tracked C++ source must be as clang-format leaves it
# under the repository's .clang-format (Google style, 100 columns). Prints each file and line that
# differs and exits 1; exit 0 when the tree is clean. Fix with: bash scripts/check-format.sh --fix
# clang-format 14 (Debian 12's `clang-format` package, installed by scripts/install-deps.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
CLANG_FORMAT=${CLANG_FORMAT:-clang-format}
command -v "$CLANG_FORMAT" >/dev/null || { echo "check-format: $CLANG_FORMAT not found (bash scripts/install-deps.sh)" >&2; exit 2; }
mapfile -t FILES < <(git ls-files -- '*.cpp' '*.hpp' '*.h' '*.cc')
if [[ "${1:-}" == "--fix" ]]; then
  "$CLANG_FORMAT" -i --style=file "${FILES[@]}"
  echo "check-format: formatted ${#FILES[@]} files"
  exit 0
fi
# --dry-run -Werror prints one "file:line:col: error: code should be clang-formatted" per hunk.
if ! "$CLANG_FORMAT" --dry-run -Werror --style=file "${FILES[@]}" 2>/tmp/check-format.$$; then
  grep -E '^[^ ].*: error:' /tmp/check-format.$$ | sed 's/: error: code should be clang-formatted.*/: not clang-formatted/' >&2
  n=$(grep -cE '^[^ ].*: error:' /tmp/check-format.$$ || true)
  rm -f /tmp/check-format.$$
  echo "check-format: $n places differ from .clang-format; run: bash scripts/check-format.sh --fix" >&2
  exit 1
fi
rm -f /tmp/check-format.$$
echo "check-format: ${#FILES[@]} files clean"
