#!/usr/bin/env bash
# The benchmarks' smoke run (about 30 s): every latency layout of gpsdr-bench (bare
# iceoryx2 relay, gpsdrd, both over Unix sockets, the stall meter, gpsdrd with 3
# subscribers) for 3 s each, debug build. No pass mark on the figures: it fails only
# when a layout does not run or no pose arrives, so the benchmarks keep working.
# The figures themselves come from release builds (docs/PERFORMANCE.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build -q -p gpsdr-bench -p gpsdr-daemon --bin gpsdr-bench --bin gpsdrd
exec target/debug/gpsdr-bench latency --smoke "$@"
