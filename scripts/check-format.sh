#!/usr/bin/env bash
# Checks that the project's C++ sources are formatted as .clang-format says (clang-format from
# Debian's package, --dry-run -Werror): lists each file that is not and exits 1. With --fix it
# formats them in place instead.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
mapfile -t files < <(git ls-files '*.cpp' '*.h' 2>/dev/null || find apps bench core mesh tests widgets -name '*.cpp' -o -name '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! clang-format --dry-run -Werror "$f" >/dev/null 2>&1; then
    echo "check-format: $f is not formatted (run scripts/check-format.sh --fix)" >&2
    bad=1
  fi
done
if [ "$bad" -eq 0 ]; then echo "check-format: ${#files[@]} files formatted as .clang-format says"; fi
exit "$bad"
