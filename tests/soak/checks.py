"""The soak's checks, from what the run recorded (docs/RELIABILITY.md, "The soak").

Each check is {name, ok, figures}; `figures` is what a reader needs to judge it.
"""

POSE_QUEUE = 64  # gpsdr/fusion/pose's subscriber buffer (ipc-types/src/services.rs)
GYRO_RATE_HZ = 100  # the simulated car's yaw-rate frame
RSS_SLACK_KIB = 1024
FD_SLACK = 2


def pct(v, p):
    if not v:
        return None
    v = sorted(v)
    return v[min(len(v) - 1, int(round(p * (len(v) - 1))))]


def check(name, ok, **figures):
    return {"name": name, "ok": bool(ok), "figures": figures}


def own_stop(soak, target, t):
    """The SIGSTOP of `target` whose window (to 1 s after SIGCONT) holds `t`, if any."""
    for e in soak.events:
        if e["target"] == target and e["action"] == "stop" and e["t0"] <= t <= (e["t1"] or 1e18) + 1.0:
            return e
    return None


def subscriber_checks(soak):
    out = []
    rate = GYRO_RATE_HZ * soak.a.speed
    for name, st in [("recorder", soak.recorder)] + list(soak.streams.items()):
        unexplained, explained = [], []
        for t, missing in st.gaps:
            e = own_stop(soak, name, t)
            (explained if e else unexplained).append((t, missing, e))
        lost_in_stops = [{"stop_s": e["stop_s"], "lost": m,
                          "beyond_queue": round(e["stop_s"] * rate) - POSE_QUEUE} for _, m, e in explained]
        out.append(check(
            "every pose reaches %s except across its own stops" % name,
            not unexplained and st.poses > 0,
            poses=st.poses,
            gaps_outside_own_stops=[{"t_s": round(t - soak.t_start, 1), "missing": m}
                                    for t, m, _ in unexplained][:10],
            lost_across_own_stops=lost_in_stops,
            queue="%d poses = %.0f ms at %.0f poses/s" % (POSE_QUEUE, 1000 * POSE_QUEUE / rate, rate),
            missed_at_a_daemon_start=[m for _, m in st.missed_at_daemon_start]))
    return out


def resource_checks(soak):
    warm = soak.a.warmup_s
    worst = {}
    bad = []
    for name, svc in soak.services.items():
        for life in svc.lives:
            later = [s for s in life.samples if s[0] - life.start >= warm]
            if len(later) < 2:
                continue
            _, rss0, fd0, _ = later[0]
            d_rss = max(abs(s[1] - rss0) for s in later)
            d_fd = max(abs(s[2] - fd0) for s in later)
            w = worst.setdefault(name, {"rss_kib": 0, "fds": 0, "lives_judged": 0})
            w["rss_kib"] = max(w["rss_kib"], d_rss)
            w["fds"] = max(w["fds"], d_fd)
            w["lives_judged"] += 1
            if d_rss > RSS_SLACK_KIB or d_fd > FD_SLACK:
                bad.append({"name": name, "rss_kib": [rss0, later[-1][1]], "fds": [fd0, later[-1][2]]})
    return check("RSS within %d KiB and descriptors within %d of their value %g s into each life"
                 % (RSS_SLACK_KIB, FD_SLACK, warm), not bad and worst, largest_change=worst,
                 outside=bad)


def recovery_checks(soak):
    out = []
    speed = soak.a.speed
    by = {}
    never, open_at_end = [], []
    resume_drive_s = []
    for e in soak.events:
        if e["recovered"] is None:
            # gpsdr-gps publishes no fix in a tunnel: an event near the end may still wait.
            late = soak.t_end - e["t1"] < 30
            (open_at_end if late else never).append(
                {"target": e["target"], "action": e["action"], "drive_s": e["drive_s"]})
            continue
        r = e["recovered"] - e["t1"]
        by.setdefault("%s %s" % (e["action"], e["target"]), []).append(r)
        if e["target"] == "gpsdr-can":
            # From its first gyro sample to the daemon's pose of it; its start-up apart.
            resume_drive_s.append({
                "action": e["action"],
                "first_sample_after_s": round(e["first_publish"] - e["t1"], 3),
                "pose_after_sample_drive_s": round((e["recovered"] - e["first_publish"]) * speed, 3)})
    figures = {k: {"n": len(v), "p50_s": round(pct(v, 0.5), 3), "max_s": round(max(v), 3)}
               for k, v in sorted(by.items())}
    out.append(check("every chaos event recovered (wall seconds from the restart or SIGCONT)",
                     not never and soak.events, events=len(soak.events), recovery=figures,
                     never=never, still_waiting_at_the_end=open_at_end))
    gaps = []
    for e in soak.events:
        if e["target"] in ("gpsdr-can", "gpsdr-gps") and e["recovered"] is not None:
            g = [s for t, s in soak.recorder.drive_gaps if e["t0"] <= t <= e["recovered"] + 0.5]
            gaps.append(round(max(g), 2) if g else 0.0)
    out.append(check(
        "after gpsdr-can's restart or stop, a pose from its first gyro sample within 1 s of drive time",
        all(d["pose_after_sample_drive_s"] <= 1.0 for d in resume_drive_s),
        gpsdr_can_events=resume_drive_s,
        pose_stream_gaps_across_sensor_events_drive_s=gaps))
    return out


def run_checks(soak):
    g = soak.gyro_check
    checks = [check("every gyro sample published while gpsdrd ran has a pose",
                    g.missing == 0 and g.checked > 0, checked=g.checked, missing=g.missing,
                    examples=g.examples, published_while_gpsdrd_down_or_stopped=g.not_running,
                    pose_lost_by_the_recorder=g.not_seen)]
    lives = [{"poses_published": s.get("poses_published"),
              "gyro_received": s.get("gyro", {}).get("received")} for s in soak.status.lives]
    short = [l for l in lives if (l["poses_published"] or 0) < (l["gyro_received"] or 0) - POSE_QUEUE]
    checks.append(check("each gpsdrd: a pose for every gyro sample it received (its last status)",
                        not short and lives, daemon_lives=lives))
    checks += subscriber_checks(soak)
    checks += recovery_checks(soak)
    checks.append(resource_checks(soak))
    checks.append(check("iceoryx2 files back to their start count after the run",
                        soak.iox_at_end == soak.iox_at_start, at_start=soak.iox_at_start,
                        at_end=soak.iox_at_end,
                        most_during=max((s["iox_files"] for s in soak.samples), default=None)))
    cal = soak.calibration_checks
    checks.append(check("the calibration file whole after every gpsdrd kill and at the end",
                        all(c["ok"] for c in cal) and cal[-1]["why"] != "not written yet",
                        checks=cal))
    checks.append(check("no process ended by itself; each exited cleanly on SIGTERM at the end",
                        not soak.crashes and all(v == 0 for v in soak.exits.values()),
                        crashes=soak.crashes, exits=soak.exits))
    wall = soak.t_end - soak.t_start
    cpu = {}
    for name, svc in soak.services.items():
        cpu[name] = round(sum(l.samples[-1][3] for l in svc.lives if l.samples) / wall, 3)
    return {"wall_s": round(wall, 1), "drive_s": round(wall * soak.a.speed),
            "events": soak.events, "cpu_share": cpu, "checks": checks}
