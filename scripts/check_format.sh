#!/usr/bin/env bash
# The format check CI runs (issue 17): every C++ file of src/, apps/, tests/ and bench/ as
# clang-format (Debian's, .clang-format: Google style, 100 columns) would write it. Generated
# tables are left as their generator writes them. Lists the files that differ and fails.
#   scripts/check_format.sh          check
#   scripts/check_format.sh --fix    rewrite the files in place
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files 'src/*.h' 'src/*.cpp' 'apps/*.h' 'apps/*.cpp' 'tests/*.h' 'tests/*.cpp' \
                     'bench/*.h' 'bench/*.cpp' | grep -v '/generated/')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  echo "format: rewrote ${#files[@]} files" >&2
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run --Werror "$f" > /dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  printf 'format: %s differs from clang-format\n' "${bad[@]}" >&2
  echo "format: ${#bad[@]} of ${#files[@]} files; run scripts/check_format.sh --fix" >&2
  exit 1
fi
echo "format: ${#files[@]} files as clang-format writes them" >&2
