"""What the soak reads: the subscribers' output, parsed as it arrives.

- `SeqStream`: one subscriber's poses (gpsdr sub CSV, the Python reader's text lines):
  the daemon's sequence numbers, their gaps, and where a new daemon (publisher) began.
- `PoseRecorder`: the reference subscriber (never a chaos target): the same, plus each
  pose's time of validity (to find the pose of every gyro sample), its gyro sample's
  publish time, and the pose stream's gaps in drive time.
- `GyroCheck`: every gyro sample an observer saw published while gpsdrd ran must have
  a pose (checked a few seconds later, against the recorder's).
- `Stamps`: an observer's publish times (gyro, fixes), for recovery times.
- `Status`: the daemon's status (JSON), last per daemon life.
- `Tpv`: gpsd's TPV reports over its socket.
"""

import bisect
import collections
import json
import re
import socket
import threading
import time

PY_SEQ = re.compile(r"^seq\s+(\d+)")
# A stream silent for longer than this and then heard again "resumed" (a restart, a stop).
# Chosen, not fitted: 200 times the gyro's and poses' interval at 20x (0.5 ms), and below
# the shortest chaos gap (a 1 s restart, a 1 s stop). Fixes come every 50 ms at 20x but
# 200 ms at 5x, so there every fix is a "resume": the first after an event is still the
# first fix after it, which is what recovery asks.
RESUME_GAP_S = 0.1


def first_after(stamps, t):
    """The first of the sorted `stamps` after `t`, or None."""
    i = bisect.bisect_right(stamps, t)
    return stamps[i] if i < len(stamps) else None


class Csv:
    """Rows of a `gpsdr sub --format csv` stream as dicts of the columns asked for."""

    def __init__(self, columns):
        self.columns = columns
        self.index = None

    def row(self, line):
        f = line.rstrip("\n").split(",")
        if not f[0].lstrip("-").isdigit():  # the header row (every data row starts with a number)
            if all(c in f for c in self.columns):
                self.index = {c: f.index(c) for c in self.columns}
            return None
        if self.index is None:
            return None
        try:
            return {c: int(f[i]) for c, i in self.index.items()}
        except (ValueError, IndexError):
            return None


class SeqStream:
    """A subscriber's pose sequence numbers: gaps within one daemon's run, and the poses
    it missed at a daemon's start."""

    def __init__(self, name, csv=True):
        self.name = name
        self.csv = Csv(["header.seq"]) if csv else None
        self.last = None
        self.life = None
        self.poses = 0
        self.gaps = []  # (arrival, missing)
        self.missed_at_daemon_start = []  # (arrival, missing)
        self.resumes = []  # arrivals after a pause of over RESUME_GAP_S (recovery times)
        self.last_arrival = None

    def seq_of(self, line):
        if self.csv is not None:
            r = self.csv.row(line)
            return None if r is None else r["header.seq"]
        m = PY_SEQ.match(line)
        return int(m.group(1)) if m else None

    def on_line(self, t, line, life):
        seq = self.seq_of(line)
        if seq is not None:
            self.on_seq(t, seq, life)

    def on_seq(self, t, seq, life):
        self.poses += 1
        if self.last_arrival is None or t - self.last_arrival > RESUME_GAP_S:
            self.resumes.append(t)
        self.last_arrival = t
        if life is not self.life:
            # This subscriber started (again): it joins the stream wherever it is.
            self.life, self.last = life, seq
            return
        if seq <= self.last:
            # A new daemon: its sequence starts again at 0.
            if seq > 0:
                self.missed_at_daemon_start.append((t, seq))
        elif seq > self.last + 1:
            self.gaps.append((t, seq - self.last - 1))
        self.last = seq


class PoseRecorder(SeqStream):
    def __init__(self, name):
        super().__init__(name)
        self.csv = Csv(["header.seq", "header.t_valid_ns", "gyro_t_publish_ns"])
        self.by_t_valid = set()  # t_valid_ns of the recent poses
        self.order = collections.deque()  # (arrival, t_valid_ns), oldest first, for pruning
        self.drive_gaps = []  # (arrival, gap_s) where consecutive poses are > 0.3 s apart
        self.lost_spans = []  # (t_valid_ns, t_valid_ns) between which it lost poses
        self.last_t_valid = None
        self.last_gyro_publish_s = 0.0
        # (gyro publish time, arrival) of the first pose after the gyro stream paused
        self.gyro_resumes = []
        self.lock = threading.Lock()

    def on_line(self, t, line, life):
        r = self.csv.row(line)
        if r is None:
            return
        gaps = len(self.gaps)
        self.on_seq(t, r["header.seq"], life)
        tv = r["header.t_valid_ns"]
        if len(self.gaps) > gaps and self.last_t_valid is not None:
            # Poses this recorder lost: their gyro samples cannot be looked up.
            with self.lock:
                self.lost_spans.append((self.last_t_valid, tv))
        with self.lock:
            self.by_t_valid.add(tv)
            self.order.append((t, tv))
        if self.last_t_valid is not None and tv - self.last_t_valid > 300_000_000:
            self.drive_gaps.append((t, (tv - self.last_t_valid) * 1e-9))
        self.last_t_valid = tv
        gp = r["gyro_t_publish_ns"] * 1e-9
        if gp - self.last_gyro_publish_s > RESUME_GAP_S:
            self.gyro_resumes.append((gp, t))
        self.last_gyro_publish_s = max(self.last_gyro_publish_s, gp)

    def has(self, t_valid_ns):
        with self.lock:
            return t_valid_ns in self.by_t_valid

    def lost(self, t_valid_ns):
        """Whether the pose of `t_valid_ns` fell in a gap of this recorder's own."""
        with self.lock:
            return any(a < t_valid_ns < b for a, b in self.lost_spans[-50:])

    def prune(self, older_than):
        with self.lock:
            while self.order and self.order[0][0] < older_than:
                self.by_t_valid.discard(self.order.popleft()[1])


class Stamps:
    """An observer of a sensor service: its messages' publish and validity times."""

    def __init__(self, name):
        self.name = name
        self.csv = Csv(["header.t_valid_ns", "header.t_publish_ns"])
        self.count = 0
        self.recent = collections.deque()  # (publish_s, t_valid_ns)
        self.last_publish_s = 0.0
        self.resumes = []  # publish times after a pause of over RESUME_GAP_S
        self.lock = threading.Lock()

    def on_line(self, t, line, life):
        r = self.csv.row(line)
        if r is None:
            return
        self.count += 1
        p = r["header.t_publish_ns"] * 1e-9
        if p - self.last_publish_s > RESUME_GAP_S:
            self.resumes.append(p)
        self.last_publish_s = max(self.last_publish_s, p)
        with self.lock:
            self.recent.append((p, r["header.t_valid_ns"]))


class GyroCheck:
    """Each gyro sample published while the daemon ran, a pose: checked `delay` s later."""

    def __init__(self, gyro, recorder, daemon_up, delay=3.0):
        self.gyro, self.recorder, self.daemon_up, self.delay = gyro, recorder, daemon_up, delay
        self.checked = 0
        self.missing = 0
        self.examples = []
        self.not_running = 0  # published while gpsdrd was down or stopped (not judged)
        self.not_seen = 0  # their pose lost by the recorder itself (judged there)

    def run(self, now):
        while True:
            with self.gyro.lock:
                if not self.gyro.recent or self.gyro.recent[0][0] > now - self.delay:
                    break
                p, tv = self.gyro.recent.popleft()
            if not self.daemon_up(p):
                self.not_running += 1
                continue
            if self.recorder.lost(tv):
                self.not_seen += 1
                continue
            self.checked += 1
            if not self.recorder.has(tv):
                self.missing += 1
                if len(self.examples) < 5:
                    self.examples.append({"publish_s": round(p, 3), "t_valid_s": tv * 1e-9})
        self.recorder.prune(now - 60.0)


class Status:
    """The daemon's status messages: the last of each daemon's run."""

    def __init__(self):
        self.lives = []  # the last status of each daemon (its sequence starts again at 0)
        self.count = 0

    def on_line(self, t, line, life):
        try:
            s = json.loads(line)
            seq = s["header"]["seq"]
        except (ValueError, KeyError, TypeError):
            return
        self.count += 1
        if not self.lives or seq < self.lives[-1]["header"]["seq"]:
            self.lives.append(s)
        else:
            self.lives[-1] = s


class Tpv:
    """gpsd's TPV reports (class TPV with a mode of 2 or 3), read from its port."""

    def __init__(self, port):
        self.port = port
        self.count = 0
        self.arrivals = []
        self.stop = False
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self):
        while not self.stop:
            try:
                s = socket.create_connection(("127.0.0.1", self.port), timeout=1.0)
            except OSError:
                time.sleep(0.1)
                continue
            s.sendall(b'?WATCH={"enable":true,"json":true}\n')
            f = s.makefile("r")
            try:
                for line in f:
                    if self.stop:
                        break
                    if '"class":"TPV"' in line:
                        try:
                            if json.loads(line).get("mode", 0) >= 2:
                                self.count += 1
                                self.arrivals.append(time.monotonic())
                        except ValueError:
                            pass
            except OSError:
                pass
            s.close()
