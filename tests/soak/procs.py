"""The soak's processes: each service restartable, its output read line by line.

A `Service` is one program the soak keeps running (gpsdrd, a sensor replay, a
subscriber). Each start is a `Life` (pid, start and end on CLOCK_MONOTONIC, exit status,
whether the soak killed it). Standard output goes to the service's line handler (in a
thread, stamped on arrival); standard error to its log file, and the handler's
`on_stderr` sees it too (gpsdrd's "gpsdrd started").
"""

import os
import signal
import subprocess
import threading
import time


def mono():
    return time.monotonic()


class Life:
    def __init__(self, pid, start):
        self.pid = pid
        self.start = start
        self.ready = None  # when the service said it was up (if it says so)
        self.end = None
        self.status = None
        self.killed = False  # ended by the soak's SIGKILL
        self.samples = []  # (t, rss_kib, fds, cpu_s)


class Service:
    def __init__(self, name, argv, env, log_dir, on_line=None, on_stderr=None, ready_word=None):
        self.name = name
        self.argv = argv
        self.env = env
        self.on_line = on_line
        self.on_stderr = on_stderr
        self.ready_word = ready_word
        self.log = open(os.path.join(log_dir, name + ".log"), "a")
        self.proc = None
        self.lives = []
        self.stopped_at = None  # SIGSTOP in force since
        self.lock = threading.Lock()

    @property
    def life(self):
        return self.lives[-1] if self.lives else None

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def start(self):
        self.log.write("=== start %.3f %s\n" % (mono(), " ".join(self.argv)))
        self.log.flush()
        self.proc = subprocess.Popen(
            self.argv, env=self.env, stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE if self.on_line else subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True, bufsize=1)
        life = Life(self.proc.pid, mono())
        self.lives.append(life)
        if self.on_line:
            threading.Thread(target=self._read_out, args=(self.proc, life), daemon=True).start()
        threading.Thread(target=self._read_err, args=(self.proc, life), daemon=True).start()
        return life

    def _read_out(self, proc, life):
        for line in proc.stdout:
            self.on_line(mono(), line, life)

    def _read_err(self, proc, life):
        for line in proc.stderr:
            with self.lock:
                self.log.write(line)
            if self.ready_word and life.ready is None and self.ready_word in line:
                life.ready = mono()
            if self.on_stderr:
                self.on_stderr(mono(), line, life)

    def wait_ready(self, timeout):
        end = mono() + timeout
        while mono() < end:
            if self.life.ready is not None:
                return True
            if not self.alive():
                return False
            time.sleep(0.01)
        return False

    def reap(self):
        """Records the end of a life that ended by itself."""
        if self.proc is not None and self.proc.poll() is not None and self.life.end is None:
            self.life.end = mono()
            self.life.status = self.proc.returncode

    def kill(self):
        if self.stopped_at is not None:
            self.cont()
        self.life.killed = True
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()
        self.life.end = mono()
        self.life.status = self.proc.returncode

    def stop(self):
        self.proc.send_signal(signal.SIGSTOP)
        self.stopped_at = mono()

    def cont(self):
        self.proc.send_signal(signal.SIGCONT)
        self.stopped_at = None

    def terminate(self, timeout=15.0):
        """SIGTERM and wait; SIGKILL after `timeout` (counted as not clean)."""
        if not self.alive():
            self.reap()
            return self.life.status if self.life else None
        if self.stopped_at is not None:
            self.cont()
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.life.end = mono()
        self.life.status = self.proc.returncode
        return self.life.status

    def sample(self, t):
        """RSS (KiB), open descriptors and CPU seconds of the running life."""
        if not self.alive():
            return
        pid = self.proc.pid
        try:
            with open("/proc/%d/status" % pid) as f:
                rss = next(int(l.split()[1]) for l in f if l.startswith("VmRSS:"))
            fds = len(os.listdir("/proc/%d/fd" % pid))
            with open("/proc/%d/stat" % pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            cpu = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, StopIteration, ValueError, IndexError):
            return  # it ended between the check and the read
        self.life.samples.append((t, rss, fds, cpu))
