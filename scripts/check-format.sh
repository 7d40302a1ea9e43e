#!/usr/bin/env bash
# Fails, naming the files, when a C++ source differs from .clang-format (clang-format-14,
# Debian 12's). Run as the `clang_format` test; `clang-format-14 -i FILE` fixes a file.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cf=${CLANG_FORMAT:-clang-format-14}
command -v "$cf" >/dev/null || { echo "check-format: $cf not found (scripts/setup.sh installs it)" >&2; exit 2; }
bad=()
while IFS= read -r -d '' f; do
  "$cf" --style=file "$f" | cmp -s - "$f" || bad+=("${f#"$root"/}")
done < <(find "$root/common" "$root/server" "$root/client" "$root/tests" "$root/python" \
           \( -name '*.cpp' -o -name '*.hpp' \) -print0 | sort -z)
if ((${#bad[@]})); then
  printf 'check-format: not formatted: %s\n' "${bad[@]}" >&2
  echo "check-format: fix with: $cf -i <file>" >&2
  exit 1
fi
echo "check-format: every C++ source matches .clang-format"
