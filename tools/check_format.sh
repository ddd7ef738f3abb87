#!/usr/bin/env bash
# The C++ sources are as clang-format (Debian 12's, with the checkout's .clang-format) writes them,
# and no line is longer than 120 columns. Prints the files and lines that are not; exits 1 then.
# Usage: tools/check_format.sh [--fix]
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "check_format: clang-format is not installed (tools/setup.sh installs it)" >&2; exit 2; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files --cached --others --exclude-standard -- '*.cpp' '*.h')
else
  mapfile -t files < <(find bench framework plugins services tests tools -name '*.cpp' -o -name '*.h' | sort)
fi
if [ "${1:-}" = --fix ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
status=0
if ! clang-format --dry-run --Werror "${files[@]}" 2>/tmp/check_format.$$; then
  grep -o '^[^:]*:[0-9]*' /tmp/check_format.$$ | sort -u | head -40
  echo "check_format: the files above differ from clang-format's output (fix: tools/check_format.sh --fix)"
  status=1
fi
rm -f /tmp/check_format.$$
if awk 'length > 120 { print FILENAME ":" FNR ": " length " columns"; bad = 1 } END { exit bad }' "${files[@]}"; then :; else
  echo "check_format: lines above are longer than 120 columns"
  status=1
fi
[ $status = 0 ] && echo "check_format: ${#files[@]} files formatted, none over 120 columns"
exit $status
