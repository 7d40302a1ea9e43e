#!/usr/bin/env bash
# --version of each program given: "<program> <version>" on stdout, exit 0, where the version is
# the one the build wrote (SUSPFTC_CODE_VERSION in HEADER, `git describe` at build time) and
# names a commit of the source tree. Not compared with the tree's describe now: a commit made
# after the build would fail the check without anything being wrong with the programs.
# Usage: version_flag.sh SOURCE_DIR HEADER PROGRAM...
set -euo pipefail
src=$1
header=$2
shift 2
want=$(sed -n 's/^#define SUSPFTC_CODE_VERSION "\(.*\)"$/\1/p' "$header")
[[ -n $want ]] || { echo "no SUSPFTC_CODE_VERSION in $header"; exit 1; }
# v0.1.0-12-gabc1234-dirty -> abc1234; abc1234-dirty -> abc1234.
commit=${want%-dirty}
commit=${commit##*-g}
git -C "$src" cat-file -e "$commit^{commit}" 2>/dev/null ||
  { echo "the build's version '$want' names no commit of $src"; exit 1; }
for p in "$@"; do
  n=$(basename "$p")
  v=$(timeout 10 "$p" --version) || { echo "$n --version exited $?"; exit 1; }
  [[ $v == "$n $want" ]] || { echo "$n --version: '$v', expected '$n $want'"; exit 1; }
  echo "$v"
done
