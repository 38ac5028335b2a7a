#!/usr/bin/env python3
"""Chain simulated drives into one long drive folder, streamed line by line.

    python3 tests/soak/chain.py --gpsdr target/release/gpsdr --hours 8 --out DIR [--seed 1]

Simulates one drive folder per scenario of the cycle (`gpsdr sim`: city, highway, demo
with its tunnel, garage), then writes DIR/can.log, DIR/gps.tnmea and DIR/truth.csv as
those drives one after another, again and again, until --hours of drive time: each
segment's log stamps moved by the segment's start (whole seconds, 1 s after the previous
segment's end) and its NMEA UTC moved with them (GGA and RMC times, RMC's date; the
checksum recomputed), so that UTC minus the log clock stays constant over the chain.
Nothing is held whole in memory. DIR also gets the car's mapping.toml and DBC (every
segment is the same car). Each segment starts where its scenario starts: at a boundary
the car stands, then stands again somewhere else (GPS re-acquires; the core gates the
jump), which the soak counts, not judges.
"""

import argparse
import datetime as dt
import os
import shutil
import subprocess
import sys

CYCLE = ["city", "highway", "demo", "garage"]


def checksum(body):
    c = 0
    for ch in body:
        c ^= ord(ch)
    return "%02X" % c


def shift_hms(hms, delta_s):
    """hhmmss.sss moved by whole seconds, modulo a day; the fraction kept."""
    if not hms:
        return hms
    whole, _, frac = hms.partition(".")
    s = int(whole[0:2]) * 3600 + int(whole[2:4]) * 60 + int(whole[4:6])
    s = (s + delta_s) % 86400
    out = "%02d%02d%02d" % (s // 3600, s // 60 % 60, s % 60)
    return out + ("." + frac if frac else "")


def shift_sentence(sentence, delta_s):
    """An NMEA sentence ($...*hh) with its UTC moved by delta_s."""
    if not sentence.startswith("$") or "*" not in sentence:
        return sentence
    body = sentence[1:sentence.rindex("*")]
    f = body.split(",")
    kind = f[0][2:]
    if kind == "GGA" and len(f) > 1:
        f[1] = shift_hms(f[1], delta_s)
    elif kind == "RMC" and len(f) > 9 and f[1] and f[9]:
        whole = f[1].split(".")[0]
        t = dt.datetime.strptime(f[9] + whole, "%d%m%y%H%M%S") + dt.timedelta(seconds=delta_s)
        f[1] = t.strftime("%H%M%S") + f[1][len(whole):]
        f[9] = t.strftime("%d%m%y")
    else:
        return sentence
    body = ",".join(f)
    return "$%s*%s" % (body, checksum(body))


def stamp_of(line):
    """(secs) of a '(secs) rest' log line, and the rest; None for others."""
    if not line.startswith("("):
        return None, line
    end = line.index(")")
    return float(line[1:end]), line[end + 1:]


def simulate(gpsdr, work, seed):
    folders = []
    for i, name in enumerate(CYCLE):
        d = os.path.join(work, "%s-%d" % (name, seed + i))
        if not os.path.exists(os.path.join(d, "can.log")):
            subprocess.run([gpsdr, "sim", "--scenario", name, "--seed", str(seed + i),
                            "--out", d], check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(d, "scenario.toml")) as f:
            to_s = next(float(l.split("=")[1]) for l in f if l.startswith("to_s"))
        folders.append((d, to_s))
    return folders


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gpsdr", required=True, help="the gpsdr binary (its `sim`)")
    ap.add_argument("--hours", type=float, required=True, help="drive time to chain")
    ap.add_argument("--out", required=True, help="the drive folder to write")
    ap.add_argument("--seed", type=int, default=1, help="seed of the first scenario")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    folders = simulate(a.gpsdr, os.path.join(a.out, "segments"), a.seed)
    first = folders[0][0]
    for f in os.listdir(first):
        if f.endswith(".dbc") or f in ("mapping.toml", "LICENSE.opendbc"):
            shutil.copy(os.path.join(first, f), a.out)
    total_s = a.hours * 3600.0
    can = open(os.path.join(a.out, "can.log"), "w")
    gps = open(os.path.join(a.out, "gps.tnmea"), "w")
    truth = open(os.path.join(a.out, "truth.csv"), "w")
    can.write("# clock=drive\n")
    gps.write("# clock=drive\n")
    offset, n, header = 0, 0, None
    while offset < total_s:
        d, to_s = folders[n % len(folders)]
        end_s = min(to_s, total_s - offset)
        for src, dst in (("can.log", can), ("gps.tnmea", gps)):
            with open(os.path.join(d, src)) as f:
                for line in f:
                    t, rest = stamp_of(line)
                    if t is None or t >= end_s:
                        continue
                    if src == "gps.tnmea":
                        rest = " " + shift_sentence(rest.strip(), offset) + "\n"
                    dst.write("(%.6f)%s" % (t + offset, rest))
        with open(os.path.join(d, "truth.csv")) as f:
            h = f.readline()
            if header is None:
                header = h
                truth.write(h)
            for line in f:
                t, _, rest = line.partition(",")
                if float(t) < end_s:
                    truth.write("%.3f,%s" % (float(t) + offset, rest))
        print("chain: segment %d %s at %d s (%.0f s)" % (n, os.path.basename(d), offset, end_s),
              file=sys.stderr)
        offset += int(end_s) + 2
        n += 1
    for f in (can, gps, truth):
        f.close()
    with open(os.path.join(a.out, "chain.txt"), "w") as f:
        f.write("segments %d\ndrive_s %d\n" % (n, offset))
    print("chain: %d segments, %.2f h of drive in %s" % (n, offset / 3600.0, a.out), file=sys.stderr)


if __name__ == "__main__":
    main()
