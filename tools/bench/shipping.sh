#!/usr/bin/env bash
# CPU share and peak RSS of gpsdr's own binaries at real time, from /proc:
#   gpsdr-drive-pub --sensor can --speed 1   (the stand-in for gpsdr-can)
#   gpsdr-drive-pub --sensor gps --speed 1   (the stand-in for gpsdr-gps)
#   gpsdrd                                   (live order, no calibration file)
#   gpsdr sub fusion/pose --format csv       (a subscriber process, output to /dev/null)
# on a simulated city drive (Toyota, seed 1), each on its own iceoryx2 bus, for
# DURATION_S seconds (default 60) after WARMUP_S (default 30: the drive's standstill).
# Release builds: cargo build --release -p gpsdr-daemon -p gpsdr-cli
# Usage: tools/bench/shipping.sh [DURATION_S]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${BIN:-target/release}
DURATION_S=${1:-60}
WARMUP_S=${WARMUP_S:-30}
for b in gpsdr gpsdrd gpsdr-drive-pub; do
  [[ -x $BIN/$b ]] || { echo "shipping.sh: $BIN/$b missing: cargo build --release -p gpsdr-daemon -p gpsdr-cli" >&2; exit 2; }
done
WORK=$(mktemp -d /tmp/gpsdr-shipping.XXXXXX)
PREFIX="gship$$_"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$WORK"
  rm -f /dev/shm/"$PREFIX"*
}
trap cleanup EXIT
BUS=(--iox2-prefix "$PREFIX" --iox2-root "$WORK/iox2")
"$BIN/gpsdr" sim --scenario city --car toyota --seed 1 --duration $((WARMUP_S + DURATION_S + 20)) --out "$WORK/drive" >/dev/null
printf '[vehicle]\nid = "bench"\nmapping = "%s"\n\n[calibration]\npath = ""\n' "$WORK/drive/mapping.toml" > "$WORK/gpsdrd.toml"

"$BIN/gpsdrd" -c "$WORK/gpsdrd.toml" "${BUS[@]}" 2>"$WORK/gpsdrd.err" & pids+=($!); GPSDRD=$!
"$BIN/gpsdr" sub fusion/pose --format csv "${BUS[@]}" >/dev/null 2>"$WORK/sub.err" & pids+=($!); SUB=$!
sleep 1
"$BIN/gpsdr-drive-pub" --sensor gps --speed 1 "${BUS[@]}" "$WORK/drive" >/dev/null 2>"$WORK/gps.err" & pids+=($!); GPS=$!
"$BIN/gpsdr-drive-pub" --sensor can --speed 1 "${BUS[@]}" "$WORK/drive" >/dev/null 2>"$WORK/can.err" & pids+=($!); CAN=$!

cpu_ns() { # all threads of $1, ns
  local s=0 t
  for t in /proc/"$1"/task/*/schedstat; do read -r v _ < "$t"; s=$((s + v)); done
  echo $s
}
hwm_kib() { awk '/^VmHWM:/ {print $2}' /proc/"$1"/status; }

sleep "$WARMUP_S"
declare -A a
for p in $CAN $GPS $GPSDRD $SUB; do a[$p]=$(cpu_ns $p); done
t0=$(date +%s%N); load=$(cut -d' ' -f1-3 /proc/loadavg)
sleep "$DURATION_S"
t1=$(date +%s%N)
echo "| process | CPU share of one core | CPU per 10 ms gyro period | peak RSS (VmHWM) |"
echo "|---|---|---|---|"
total=0
for p in $CAN $GPS $GPSDRD $SUB; do
  name=$(tr '\0' ' ' < /proc/$p/cmdline | awk '{n=$1; sub(".*/","",n); if (n=="gpsdr-drive-pub") n=n" "$3; if (n=="gpsdr") n=n" "$2; print n}')
  d=$(( $(cpu_ns $p) - a[$p] )); total=$((total + d))
  awk -v d=$d -v w=$((t1 - t0)) -v h="$(hwm_kib $p)" -v n="$name" \
    'BEGIN { printf "| %s | %.2f %% | %.1f us | %.1f MiB |\n", n, 100*d/w, d/(w/1e7)/1e3, h/1024 }'
done
awk -v d=$total -v w=$((t1 - t0)) 'BEGIN { printf "| all four | %.2f %% | %.1f us | |\n", 100*d/w, d/(w/1e7)/1e3 }'
echo
echo "${DURATION_S} s window after ${WARMUP_S} s; load average at its start: $load"
