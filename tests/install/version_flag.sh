#!/usr/bin/env bash
# --version of each program given: "<program> <git describe of its build>" on stdout, exit 0.
# The build's describe may end in -dirty when the tree was edited after it: the commit must
# agree. Usage: version_flag.sh SOURCE_DIR PROGRAM...
set -euo pipefail
src=$1
shift
d=$(git -C "$src" describe --tags --always --dirty)
for p in "$@"; do
  n=$(basename "$p")
  v=$(timeout 10 "$p" --version) || { echo "$n --version exited $?"; exit 1; }
  case "$v" in
    "$n ${d%-dirty}"*) echo "$v" ;;
    *) echo "$n --version: '$v', expected '$n $d'"; exit 1 ;;
  esac
done
