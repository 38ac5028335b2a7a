#!/usr/bin/env bash
# gpsdr-can with no traffic: how often it wakes and how much CPU it takes while idle,
# and how long it takes to exit on SIGTERM (docs/PERFORMANCE.md, "gpsdr-can with no
# traffic").
#
#   tools/bench/idle_wakeups.sh [GPSDR_CAN_BINARY] [INTERFACE] [SECONDS]
#
# Defaults: target/debug/gpsdr-can, vcan0, 10 s. It starts the reader on its own
# iceoryx2 root (a temporary folder under target/, so the script also works inside
# tests/vm/vcan-vm, whose /tmp is private), waits 2 s, then reads every thread's
# voluntary_ctxt_switches and utime+stime (/proc/PID/...) SECONDS apart. A missing
# interface measures the reopen back-off; an open one with no frames, the idle wait.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$repo/target/debug/gpsdr-can}
iface=${2:-vcan0}
secs=${3:-10}
mkdir -p "$repo/target/tmp"
d=$(mktemp -d "$repo/target/tmp/idle-wakeups.XXXXXX")
trap 'rm -rf "$d"' EXIT
printf '[can]\ninterface = "%s"\nmapping = "%s"\n' "$iface" \
  "$repo/tests/data/rav4/drive/mapping.toml" > "$d/can.toml"
"$bin" --config "$d/can.toml" --iox2-prefix "idle$$_" --iox2-root "$d/iox2/" > "$d/log" 2>&1 &
pid=$!
sleep 2
switches() { cat /proc/$pid/task/*/status | awk '/^voluntary_ctxt_switches/ { v += $2 } END { print v }'; }
ticks() { awk '{ print $14 + $15 }' /proc/$pid/stat; }
s0=$(switches); c0=$(ticks); t0=$(date +%s%N)
sleep "$secs"
s1=$(switches); c1=$(ticks); t1=$(date +%s%N)
k0=$(date +%s%N); kill -TERM $pid; rc=0; wait $pid || rc=$?; k1=$(date +%s%N)
printf '%s on %s: %d wake-ups (voluntary context switches, all threads) in %.2f s, %d CPU ticks; SIGTERM to exit %.1f ms, exit code %d\n' \
  "$bin" "$iface" $((s1 - s0)) "$(echo "($t1 - $t0) / 1000000000" | bc -l)" $((c1 - c0)) \
  "$(echo "($k1 - $k0) / 1000000" | bc -l)" $rc
