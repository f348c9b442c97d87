#!/usr/bin/env bash
# The whole benchmark (bench/README.md): builds the tools into ./build if needed, then runs the
# 350 corpus cases and the scaling set serially with bench/run.py. Extra arguments go to run.py,
# e.g. `bash scripts/bench.sh --update-readme` to publish the numbers in bench/README.md and README.md.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f build/CMakeCache.txt ]; then bash scripts/build.sh; fi
cmake --build build -j2 --target injective-param ip-corpus ip-peak-rss
exec python3 bench/run.py --subset all --cli build/injective-param "$@"
