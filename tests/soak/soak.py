#!/usr/bin/env python3
"""The soak: gpsdr's processes for hours, with chaos, measured every 10 s.

    python3 tests/soak/soak.py                      # 24 min: an 8-hour drive at 20x (docs/RELIABILITY.md)
    python3 tests/soak/soak.py --minutes 2 --chaos-every-s 20 --bin target/debug   # the test command's

A drive of simulated city, highway, tunnel and garage segments chained to the length
asked (tests/soak/chain.py, streamed, never whole in memory) goes through gpsdr-can
--replay and gpsdr-gps --replay (one drive clock, --sync), gpsdrd (calibration saved every
10 s) and three subscribers: `gpsdr sub`, the Python reader (tools/python/gpsdr_pose.py)
and `gpsdr nmea-out` into gpsd. Beside them, never chaos targets: a recording subscriber
(the reference every pose is looked up in), observers of the gyro and fix services, and
one of the status.

Chaos, seeded: about every --chaos-every-s one of gpsdrd, gpsdr-can, gpsdr-gps and the
three subscribers is SIGKILLed (restarted --restart-s later, as systemd's
Restart=on-failure with the units' RestartSec=1s would; a restarted replay resumes at the
drive's current time) or SIGSTOPped for 1 to 5 s. A process that ends by itself is a
crash: counted and restarted.

Every --sample-every-s: each process's RSS, descriptors and CPU, the bus's iceoryx2
files, every stage's counts (WORK/samples.jsonl). At the end the checks (docs/RELIABILITY.md,
"The soak") are printed with their figures and written to WORK/report.json, the
resources drawn in WORK/resources.svg; the exit status is 1 if one fails.
"""

import argparse
import json
import os
import random
import socket
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

from checks import run_checks  # noqa: E402
from plot import write_svg  # noqa: E402
from procs import Service, mono  # noqa: E402
from streams import GyroCheck, PoseRecorder, SeqStream, Stamps, Status, Tpv, first_after  # noqa: E402

CHAOS_TARGETS = ["gpsdrd", "gpsdr-can", "gpsdr-gps", "sub", "python", "nmea-out"]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def iox_files(root, prefix):
    """The bus's files: iceoryx2's root folder and its shared memory, but for the one
    global node-management segment iceoryx2 keeps per bus by design (owned by no node;
    docs/RELIABILITY.md, item 4)."""
    n = 0
    for _, _, files in os.walk(root):
        n += len(files)
    try:
        n += sum(1 for f in os.listdir("/dev/shm")
                 if f.startswith(prefix) and not f.endswith(".global_mgmt"))
    except OSError:
        pass
    return n


def chain_drive(a, drive_dir):
    hours = (a.minutes * 60 + 10) * a.speed / 3600.0
    info = os.path.join(drive_dir, "chain.txt")
    if os.path.exists(info):
        have = dict(l.split() for l in open(info))
        if int(have["drive_s"]) >= hours * 3600:
            return
    subprocess.run([sys.executable, os.path.join(HERE, "chain.py"), "--gpsdr",
                    os.path.join(a.bin, "gpsdr"), "--hours", "%.3f" % hours, "--out", drive_dir,
                    "--seed", str(a.seed)], check=True)


class Soak:
    def __init__(self, a):
        self.a = a
        self.work = os.path.abspath(a.work)
        self.drive = os.path.join(self.work, "drive")
        self.rng = random.Random(a.seed)
        self.events = []
        self.crashes = []
        self.samples = []
        self.calibration_checks = []

    def setup(self):
        os.makedirs(self.work, exist_ok=True)
        chain_drive(self.a, self.drive)
        self.prefix = "soak%d_" % os.getpid()
        self.iox_root = os.path.join(self.work, "iox2-%d/" % os.getpid())
        os.makedirs(self.iox_root, exist_ok=True)
        self.iox_at_start = iox_files(self.iox_root, self.prefix)
        env = dict(os.environ, GPSDR_IOX2_PREFIX=self.prefix, GPSDR_IOX2_ROOT=self.iox_root,
                   RUST_LOG=os.environ.get("RUST_LOG", "info"))
        self.clock = os.path.join(self.work, "drive.clock")
        self.calibration = os.path.join(self.work, "calibration.toml")
        for f in (self.clock, self.calibration, os.path.join(self.work, "gpsd.sock")):
            if os.path.exists(f):
                os.remove(f)
        mapping = os.path.join(self.drive, "mapping.toml")
        with open(os.path.join(self.work, "gpsdrd.toml"), "w") as f:
            f.write('[vehicle]\nid = "soak"\nmapping = "%s"\n[calibration]\npath = "%s"\n'
                    'save_interval_s = 10\n' % (mapping, self.calibration))
        with open(os.path.join(self.work, "gpsdr-can.toml"), "w") as f:
            f.write('[can]\nmapping = "%s"\n' % mapping)
        logs = os.path.join(self.work, "logs")
        os.makedirs(logs, exist_ok=True)
        b = lambda n: os.path.join(self.a.bin, n)  # noqa: E731
        speed = str(self.a.speed)
        self.recorder = PoseRecorder("recorder")
        self.streams = {"sub": SeqStream("sub"), "python": SeqStream("python", csv=False)}
        self.gyro = Stamps("gyro")
        self.fixes = Stamps("fixes")
        self.status = Status()
        self.gpsd_port = free_port()
        self.tpv = Tpv(self.gpsd_port)
        pty = os.path.join(self.work, "gps-out")
        sub = lambda svc, fmt: [b("gpsdr"), "sub", svc, "--format", fmt]  # noqa: E731
        S = lambda name, argv, **k: Service(name, argv, env, logs, **k)  # noqa: E731
        self.services = {
            "recorder": S("recorder", sub("fusion/pose", "csv"), on_line=self.recorder.on_line,
                          ready_word="waiting on"),
            "gyro-observer": S("gyro-observer", sub("sensor/can/gyro", "csv"),
                               on_line=self.gyro.on_line, ready_word="waiting on"),
            "fix-observer": S("fix-observer", sub("sensor/gps/fix", "csv"),
                              on_line=self.fixes.on_line, ready_word="waiting on"),
            "status": S("status", sub("fusion/status", "json"), on_line=self.status.on_line,
                        ready_word="waiting on"),
            "sub": S("sub", sub("fusion/pose", "csv"), on_line=self.streams["sub"].on_line,
                     ready_word="waiting on"),
            "python": S("python", [self.a.python, os.path.join(ROOT, "tools/python/gpsdr_pose.py")],
                        on_line=self.streams["python"].on_line, ready_word="waiting on"),
            "gpsdrd": S("gpsdrd", [b("gpsdrd"), "--config", os.path.join(self.work, "gpsdrd.toml")],
                        ready_word="gpsdrd started"),
            # gpsd as a hotplug setup runs it: no device on its command line; each (re)start
            # of nmea-out tells it to read the new pseudo-terminal. Started as root, gpsd
            # reads hotplugged devices after dropping to user gpsd, group dialout: the
            # pseudo-terminal is made readable by that group (as another user, gpsd keeps
            # that user and reads it as it is).
            "nmea-out": S("nmea-out", [b("gpsdr"), "nmea-out", "--pty", pty, "--gpsd-control",
                                       os.path.join(self.work, "gpsd.sock")]
                          + (["--pty-group", "dialout"] if os.geteuid() == 0 else [])),
            "gpsd": S("gpsd", [self.a.gpsd, "-N", "-n", "-b", "-S", str(self.gpsd_port), "-F",
                               os.path.join(self.work, "gpsd.sock")]),
            "gpsdr-gps": S("gpsdr-gps", [b("gpsdr-gps"), "--replay",
                                         os.path.join(self.drive, "gps.tnmea"), "--speed", speed,
                                         "--sync", self.clock]),
            "gpsdr-can": S("gpsdr-can", [b("gpsdr-can"), "--config",
                                         os.path.join(self.work, "gpsdr-can.toml"), "--replay",
                                         os.path.join(self.drive, "can.log"), "--speed", speed,
                                         "--sync", self.clock]),
        }
        self.gyro_check = GyroCheck(self.gyro, self.recorder, self.daemon_up)

    def daemon_up(self, t, margin=0.3):
        """Whether gpsdrd ran (ready, not stopped) from t - margin to t + margin."""
        for life in self.services["gpsdrd"].lives:
            if life.ready is None or life.ready > t - margin:
                continue
            if life.end is not None and life.end < t + margin:
                continue
            return not any(e["target"] == "gpsdrd" and e["action"] == "stop"
                           and e["t0"] < t + margin and (e["t1"] or 1e18) > t - margin
                           for e in self.events)
        return False

    def start_all(self):
        s = self.services
        for n in ("recorder", "gyro-observer", "fix-observer", "status", "sub", "python"):
            s[n].start()
            if not s[n].wait_ready(30):
                raise SystemExit("soak: %s did not start (%s)" % (n, s[n].log.name))
        s["gpsdrd"].start()
        if not s["gpsdrd"].wait_ready(30):
            raise SystemExit("soak: gpsdrd did not start (%s)" % s["gpsdrd"].log.name)
        s["gpsd"].start()
        sock = os.path.join(self.work, "gpsd.sock")
        end = mono() + 10
        while mono() < end:  # until gpsd answers on its control socket
            try:
                with socket.socket(socket.AF_UNIX) as c:
                    c.connect(sock)
                break
            except OSError:
                time.sleep(0.05)
        s["nmea-out"].start()
        s["gpsdr-gps"].start()
        s["gpsdr-can"].start()
        self.t_start = mono()

    # --- chaos -------------------------------------------------------------------
    def chaos(self, now):
        open_events = [e for e in self.events if e["recovered"] is None and not e.get("gave_up")]
        for e in open_events:
            svc = self.services[e["target"]]
            if e["t1"] is None:
                if e["action"] == "stop" and now >= e["t0"] + e["stop_s"]:
                    svc.cont()
                    e["t1"] = mono()
                elif e["action"] == "kill" and now >= e["t0"] + self.a.restart_s:
                    svc.start()
                    e["t1"] = mono()
                continue
            r = self.recovered(e)
            if r is not None:
                e["recovered"] = r
            elif now > e["t1"] + 30:
                e["gave_up"] = True
        if open_events or now < self.next_event:
            return
        target = self.rng.choice(self.a.targets)
        action = self.rng.choice(["kill", "stop"])
        svc = self.services[target]
        if not svc.alive():
            self.next_event = now + 1.0
            return
        e = {"target": target, "action": action, "t0": mono(), "t1": None, "recovered": None,
             "drive_s": round((now - self.t_start) * self.a.speed, 1)}
        if action == "stop":
            e["stop_s"] = round(self.rng.uniform(1.0, 5.0), 2)
            svc.stop()
        else:
            svc.kill()
            if target == "gpsdrd":
                self.calibration_checks.append(self.check_calibration("after SIGKILL"))
        self.events.append(e)
        print("soak: %7.1f s  %s %s%s" % (now - self.t_start, action, target,
              " %.1f s" % e["stop_s"] if action == "stop" else ""), file=sys.stderr)
        period = self.a.chaos_every_s
        self.next_event = now + self.rng.uniform(0.5 * period, 1.5 * period)

    def recovered(self, e):
        """When the event's target was back (None: not yet), from the streams' stamps:
        gpsdrd, a pose; gpsdr-can, a pose made from a gyro sample it published after the
        restart (also noted: when it published that sample); gpsdr-gps, a fix published;
        nmea-out, a TPV from gpsd; a subscriber, a line from it."""
        t1, target = e["t1"], e["target"]
        if target == "gpsdrd":
            return first_after(self.recorder.resumes, t1)
        if target == "gpsdr-can":
            for gp, arrival in self.recorder.gyro_resumes:
                if gp > t1:
                    e["first_publish"] = gp
                    return arrival
            return None
        if target == "gpsdr-gps":
            return first_after(self.fixes.resumes, t1)
        if target == "nmea-out":
            return first_after(self.tpv.arrivals, t1)
        return first_after(self.streams[target].resumes, t1)

    def check_calibration(self, when):
        import tomllib
        try:
            with open(self.calibration, "rb") as f:
                doc = tomllib.load(f)
            ok = bool(doc)
            why = "parses, %d tables/keys" % len(doc)
        except FileNotFoundError:
            ok, why = True, "not written yet"
        except (OSError, ValueError) as e:
            ok, why = False, str(e)
        return {"when": when, "ok": ok, "why": why}

    # --- the run -----------------------------------------------------------------
    def sample(self, now):
        row = {"t_s": round(now - self.t_start, 1), "iox_files": iox_files(self.iox_root, self.prefix),
               "poses": {n: s.poses for n, s in self.streams.items()},
               "recorder_poses": self.recorder.poses, "gyro_seen": self.gyro.count,
               "fixes_seen": self.fixes.count, "gpsd_tpv": self.tpv.count, "procs": {}}
        st = self.status.lives[-1] if self.status.lives else None
        if st:
            row["daemon"] = {"poses_published": st.get("poses_published"),
                             "gyro_received": st.get("gyro", {}).get("received"),
                             "gps_received": st.get("gps", {}).get("received")}
        for n, svc in self.services.items():
            svc.sample(now)
            if svc.life and svc.life.samples and svc.life.samples[-1][0] == now:
                _, rss, fds, cpu = svc.life.samples[-1]
                row["procs"][n] = {"rss_kib": rss, "fds": fds, "cpu_s": round(cpu, 2)}
        self.samples.append(row)
        with open(os.path.join(self.work, "samples.jsonl"), "a") as f:
            f.write(json.dumps(row) + "\n")

    def run(self):
        self.setup()
        with open(os.path.join(self.work, "samples.jsonl"), "w"):
            pass
        self.start_all()
        self.next_event = self.t_start + self.a.chaos_every_s
        next_sample = self.t_start
        limit = self.t_start + self.a.minutes * 60 + 60
        print("soak: running %.1f min at %gx (a %.2f h drive), chaos about every %g s" % (
            self.a.minutes, self.a.speed, self.a.minutes * self.a.speed / 60, self.a.chaos_every_s),
            file=sys.stderr)
        while True:
            now = mono()
            can = self.services["gpsdr-can"]
            can.reap()
            if can.life.end is not None and not can.life.killed and can.life.status == 0:
                break  # the drive's end
            if now > limit:
                print("soak: the drive did not end in time", file=sys.stderr)
                break
            for n, svc in self.services.items():
                if svc.life.end is None and svc.proc.poll() is not None and not svc.life.killed:
                    svc.reap()
                    if n == "gpsdr-gps" and svc.life.status == 0:
                        continue  # its log ended (before the CAN log's end)
                    self.crashes.append({"name": n, "status": svc.life.status,
                                         "t_s": round(now - self.t_start, 1)})
                    print("soak: %s ended by itself (status %s): restarted" % (n, svc.life.status),
                          file=sys.stderr)
                    svc.start()
            self.chaos(now)
            self.gyro_check.run(now)
            if now >= next_sample:
                self.sample(now)
                next_sample += self.a.sample_every_s
            time.sleep(0.02)
        self.finish()

    def finish(self):
        s = self.services
        for e in self.events:
            if e["t1"] is None:  # a stop still in force, a restart still to come
                if e["action"] == "stop":
                    s[e["target"]].cont()
                else:
                    s[e["target"]].start()
                e["t1"] = mono()
        time.sleep(2.0)  # the last poses through every subscriber
        self.gyro_check.run(mono() + self.gyro_check.delay)
        self.t_end = mono()
        self.exits = {}
        for n in ("gpsdr-gps", "gpsdr-can", "gpsdrd", "nmea-out", "gpsd", "sub", "python",
                  "recorder", "gyro-observer", "fix-observer", "status"):
            self.exits[n] = s[n].terminate()
        self.tpv.stop = True
        self.calibration_checks.append(self.check_calibration("after the run"))
        time.sleep(0.5)
        self.iox_at_end = iox_files(self.iox_root, self.prefix)
        report = run_checks(self)
        write_svg(os.path.join(self.work, "samples.jsonl"), self.events, self.t_start,
                  os.path.join(self.work, "resources.svg"))
        with open(os.path.join(self.work, "report.json"), "w") as f:
            json.dump(report, f, indent=1)
        failed = [c for c in report["checks"] if not c["ok"]]
        for c in report["checks"]:
            print("soak: %s %s: %s" % ("ok  " if c["ok"] else "FAIL", c["name"], c["figures"]))
        print("soak: %d checks, %d failed; report %s" % (
            len(report["checks"]), len(failed), os.path.join(self.work, "report.json")))
        sys.exit(1 if failed else 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__.split("\n", 2)[2],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=24.0, help="wall time (default 24: 8 h of drive at 20x)")
    ap.add_argument("--speed", type=float, default=20.0, help="replay speed (default 20)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the chaos and of the drive (default 1)")
    ap.add_argument("--chaos-every-s", type=float, default=60.0, help="mean seconds between chaos events (default 60)")
    ap.add_argument("--targets", type=lambda v: v.split(","), default=CHAOS_TARGETS,
                    help="the chaos targets, comma-separated (default: %s)" % ",".join(CHAOS_TARGETS))
    ap.add_argument("--restart-s", type=float, default=1.0, help="a killed process restarts after this (default 1: RestartSec)")
    ap.add_argument("--sample-every-s", type=float, default=10.0, help="resource and count samples (default 10)")
    ap.add_argument("--warmup-s", type=float, default=120.0,
                    help="RSS and descriptors are judged against their value this long into a life (default 120)")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release"), help="the built binaries (default target/release)")
    ap.add_argument("--python", default=os.path.join(ROOT, "target/py-venv/bin/python"),
                    help="a Python with iceoryx2 (default target/py-venv, as tests/run makes it)")
    ap.add_argument("--gpsd", default="/usr/sbin/gpsd", help="gpsd (default /usr/sbin/gpsd)")
    ap.add_argument("--work", default=os.path.join(ROOT, "target/soak"), help="work folder (default target/soak)")
    a = ap.parse_args()
    unknown = set(a.targets) - set(CHAOS_TARGETS)
    if unknown:
        ap.error("--targets: unknown %s (known: %s)" % (",".join(sorted(unknown)), ",".join(CHAOS_TARGETS)))
    for exe in ("gpsdr", "gpsdrd", "gpsdr-can", "gpsdr-gps"):
        if not os.access(os.path.join(a.bin, exe), os.X_OK):
            raise SystemExit("soak: %s not found: build it (cargo build --release) or give --bin" %
                             os.path.join(a.bin, exe))
    for what, path in (("--python", a.python), ("--gpsd", a.gpsd)):
        if not os.access(path, os.X_OK):
            # Exit status 2: cannot run here (tests/run: a named skip).
            print("soak: %s %s not found (tests/run installs both)" % (what, path), file=sys.stderr)
            sys.exit(2)
    Soak(a).run()


if __name__ == "__main__":
    main()
