#!/usr/bin/env bash
# Every C++ source of the project is as clang-format (with the repository's .clang-format) would
# write it. Prints the files that are not and the first of their differences; exit 1 if any.
#
#   tests/format_test.sh CLANG_FORMAT SOURCE_DIR
set -euo pipefail
clang_format=$1
cd "$2"
mapfile -t files < <(find bench client common core proto server tests \
  -type f \( -name '*.cpp' -o -name '*.h' \) | sort)
[ ${#files[@]} -gt 0 ] || { echo "format_test: no sources found under $2" >&2; exit 1; }
# One run over every file first (a second); only when it fails, one per file to name them.
if "$clang_format" --style=file --dry-run --Werror "${files[@]}" > /dev/null 2>&1; then
  echo "format_test: ${#files[@]} files formatted"
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! "$clang_format" --style=file --dry-run --Werror "$f" > /dev/null 2>&1; then
    echo "format_test: $f is not clang-formatted (run: clang-format -i $f)"
    "$clang_format" --style=file "$f" | diff "$f" - | head -8 || true
    bad=1
  fi
done
[ $bad -eq 1 ] || echo "format_test: clang-format failed, but on no single file" >&2
exit 1
