#!/usr/bin/env bash
# The README's main command: set up, build (Release), then reproduce the paper end to end
# through the real service (suspd on loopback DDS, susp record / inject / ftc), in realtime
# pacing, and write the figures, tables and report into out/paper (or --out DIR).
#   scripts/demo.sh [--fast] [--secure] [--out DIR]   (--secure: DDS Security on, README "Security")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
exec "$root/scripts/paper_demo.sh" "$@"
