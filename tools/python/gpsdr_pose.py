#!/usr/bin/env python3
"""Subscribe to gpsdr's fused pose (gpsdr/fusion/pose), or its status with the noise it learnt (gpsdr/fusion/status/v2), and print it.

An example of reading gpsdr's bus from your own program: iceoryx2's Python package
(pinned to the Rust crate's version, requirements.txt), and the pose decoded with ctypes
from its #[repr(C)] layout (ipc-types/src/pose.rs; the C view is ipc-types/include/gpsdr.h,
and `--check-header` compares this file's layout with it, offset by offset).

    python3 -m venv .venv && .venv/bin/pip install -r tools/python/requirements.txt
    .venv/bin/python tools/python/gpsdr_pose.py               # a line per pose
    .venv/bin/python tools/python/gpsdr_pose.py --format json -n 10
    .venv/bin/python tools/python/gpsdr_pose.py --service fusion/status/v2 -n 1

The bus is found as gpsdr's own tools find it: --iox2-prefix / --iox2-root, else
$GPSDR_IOX2_PREFIX / $GPSDR_IOX2_ROOT, else iceoryx2's defaults. JSON lines have the keys
and nesting of `gpsdr sub gpsdr/fusion/pose --format json`. Exit status 0 after --count
poses or on SIGINT/SIGTERM, 1 on an error or when --timeout-s passes first.
"""

import argparse
import ctypes
import json
import math
import os
import re
import signal
import sys
import time

# The service table's settings (ipc-types/src/services.rs, `gpsdr services`): an opener
# must not ask for more than the creator set up, so ask for exactly these.
MAX_PUBLISHERS = 2
MAX_SUBSCRIBERS = 8
# Event ids on the event service of the same name (services::event_id).
EVENT_NOTIFIER_CREATED, EVENT_NOTIFIER_DROPPED, EVENT_NOTIFIER_DEAD = 1, 2, 3

FUSION_MODES = {0: "initialising", 1: "gps+dr", 2: "dr-only", 3: "gps-only"}


class HeaderV1(ctypes.Structure):
    """gpsdr_header_v1: times (CLOCK_MONOTONIC ns), sequence number, source."""

    _fields_ = [
        ("t_valid_ns", ctypes.c_int64),
        ("t_receive_ns", ctypes.c_int64),
        ("t_publish_ns", ctypes.c_int64),
        ("seq", ctypes.c_uint64),
        ("source", ctypes.c_uint16),
        ("source_instance", ctypes.c_uint16),
        ("_pad0", ctypes.c_uint8 * 4),
    ]


_F64 = [
    "lat_deg", "lon_deg", "alt_m", "vel_east_mps", "vel_north_mps", "heading_deg",
    "speed_mps", "yaw_rate_ccw_dps", "distance_m", "gyro_bias_dps", "gyro_scale",
    "odo_scale", "cov_ee_m2", "cov_en_m2", "cov_nn_m2", "drms_m",
    "ellipse_major_1sigma_m", "ellipse_minor_1sigma_m", "ellipse_major_azimuth_deg",
    "heading_1sigma_deg",
]


class PoseV1(ctypes.Structure):
    """gpsdr_pose_v1, field for field in the order of ipc-types/src/pose.rs."""

    _fields_ = (
        [
            ("header", HeaderV1),
            ("valid_mask", ctypes.c_uint32),
            ("flags", ctypes.c_uint32),
            ("utc_ns", ctypes.c_int64),
        ]
        + [(name, ctypes.c_double) for name in _F64]
        + [
            ("age_gps_ns", ctypes.c_int64),
            ("age_wheel_ns", ctypes.c_int64),
            ("age_gyro_ns", ctypes.c_int64),
            ("gyro_seq", ctypes.c_uint64),
            ("gyro_t_publish_ns", ctypes.c_int64),
            ("motion_class", ctypes.c_uint8),
            ("fusion_mode", ctypes.c_uint8),
            ("init_state", ctypes.c_uint8),
            ("_pad0", ctypes.c_uint8 * 5),
        ]
    )

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name: iceoryx2 matches it, the size and the alignment."""
        return "gpsdr.Pose.v1"


class SensorCountersV1(ctypes.Structure):
    """gpsdr_sensor_counters_v1: what happened to one input since the daemon started."""

    _fields_ = [
        (name, ctypes.c_uint64)
        for name in [
            "received", "skipped_invalid", "skipped_out_of_order", "skipped_stale",
            "skipped_duplicate", "rejected", "gaps", "deadlines_missed",
        ]
    ]


class LearntNoiseV1(ctypes.Structure):
    """gpsdr_learnt_noise_v1: the noise the core learnt (docs/fusion.md, "Noise learnt online")."""

    _fields_ = [
        (name, ctypes.c_double)
        for name in [
            "gyro_rate_hz", "gyro_stop_sigma_dps", "gyro_stop_density_dps_rt_hz", "gyro_bias_dps",
            "gyro_bias_sigma_dps", "course_lag_s", "course_sigma_scale", "course_rho",
            "gps_uere_m", "gps_tau_s", "gps_antenna_forward_m", "rest_bias_var_factor",
        ]
    ] + [
        ("stop_windows", ctypes.c_uint32),
        ("course_residuals", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("_pad0", ctypes.c_uint8 * 4),
    ]


class StatusV2(ctypes.Structure):
    """gpsdr_status_v2: the fusion daemon's health and the noise learnt (ipc-types/src/status.rs)."""

    _fields_ = [
        ("header", HeaderV1),
        ("valid_mask", ctypes.c_uint32),
        ("calib_mask", ctypes.c_uint32),
        ("gps", SensorCountersV1),
        ("wheel", SensorCountersV1),
        ("gyro", SensorCountersV1),
        ("poses_published", ctypes.c_uint64),
        ("utc_offset_ns", ctypes.c_int64),
        ("utc_state", ctypes.c_uint8),
        ("fusion_mode", ctypes.c_uint8),
        ("_pad0", ctypes.c_uint8 * 6),
        ("noise", LearntNoiseV1),
    ]

    @staticmethod
    def type_name() -> str:
        return "gpsdr.Status.v2"


# iceoryx2 compares only name, size and alignment; the offsets are checked by --check-header.
assert ctypes.sizeof(PoseV1) == 264 and ctypes.alignment(PoseV1) == 8
assert ctypes.sizeof(StatusV2) == 376 and ctypes.alignment(StatusV2) == 8

# The services this reader knows, with their table settings: (type, history, buffer, deadline ms).
SERVICES = {
    "gpsdr/fusion/pose": (PoseV1, 1, 64, 200),
    "gpsdr/fusion/status/v2": (StatusV2, 1, 8, 2500),
}


def as_dict(s: ctypes.Structure) -> dict:
    """The struct's fields, nested, padding left out (as `gpsdr sub --format json`)."""
    out = {}
    for name, _ in s._fields_:
        if name.startswith("_pad"):
            continue
        v = getattr(s, name)
        out[name] = as_dict(v) if isinstance(v, ctypes.Structure) else v
    return out


def json_value(v):
    """JSON has no NaN or infinity: write null, as serde_json does."""
    if isinstance(v, dict):
        return {k: json_value(x) for k, x in v.items()}
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def check_header(path: str) -> list:
    """Differences between this file's layout and gpsdr.h's static asserts (empty: none)."""
    text = open(path, encoding="utf-8").read()
    problems = []
    structs = (
        ("gpsdr_header_v1", HeaderV1),
        ("gpsdr_pose_v1", PoseV1),
        ("gpsdr_sensor_counters_v1", SensorCountersV1),
        ("gpsdr_learnt_noise_v1", LearntNoiseV1),
        ("gpsdr_status_v2", StatusV2),
    )
    for c_name, py in structs:
        size = re.search(rf"sizeof\({c_name}\) == (\d+)", text)
        if not size or int(size.group(1)) != ctypes.sizeof(py):
            problems.append(f"{c_name}: size {ctypes.sizeof(py)} here, header says {size and size.group(1)}")
        c_fields = re.findall(rf"offsetof\({c_name}, (\w+)\) == (\d+)", text)
        py_fields = [name for name, _ in py._fields_]
        if [f for f, _ in c_fields] != py_fields:
            problems.append(f"{c_name}: fields {py_fields} here, header has {[f for f, _ in c_fields]}")
        for field, offset in c_fields:
            if hasattr(py, field) and getattr(py, field).offset != int(offset):
                problems.append(f"{c_name}.{field}: offset {getattr(py, field).offset} here, header says {offset}")
    return problems


def bus_config(iox2, prefix, root):
    cfg = iox2.config.default()
    if prefix:
        cfg.global_cfg.prefix = iox2.FileName.new(prefix)
    if root:
        cfg.global_cfg.root_path = iox2.Path.new(root if root.endswith("/") else root + "/")
    return cfg


def line_of(p: PoseV1) -> str:
    return (
        f"seq {p.header.seq:7d}  utc {p.utc_ns / 1e9:.3f}  lat {p.lat_deg:.7f}  lon {p.lon_deg:.7f}"
        f"  heading {p.heading_deg:6.2f}  speed {p.speed_mps:6.2f} m/s"
        f"  drms {p.drms_m:6.2f} m  {FUSION_MODES.get(p.fusion_mode, p.fusion_mode)}"
    )


def status_line_of(s: StatusV2) -> str:
    n = s.noise
    return (
        f"seq {s.header.seq:5d}  poses {s.poses_published}  {FUSION_MODES.get(s.fusion_mode, s.fusion_mode)}"
        f"  gyro {n.gyro_rate_hz:.1f} Hz, {n.gyro_stop_sigma_dps:.3f} deg/s at stops ({n.stop_windows} windows)"
        f"  bias {n.gyro_bias_dps:.3f} +- {n.gyro_bias_sigma_dps:.3f} deg/s"
        f"  course lag {n.course_lag_s:.2f} s  GPS {n.gps_uere_m:.1f} m at HDOP 1  flags {n.flags:#x}"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--service", default="fusion/pose", help="fusion/pose (default) or fusion/status/v2")
    ap.add_argument("--format", choices=["text", "json"], default="text")
    ap.add_argument("-n", "--count", type=int, help="exit after N poses")
    ap.add_argument("--timeout-s", type=float, help="give up (status 1) after S seconds")
    ap.add_argument("--iox2-prefix", default=os.environ.get("GPSDR_IOX2_PREFIX") or None)
    ap.add_argument("--iox2-root", default=os.environ.get("GPSDR_IOX2_ROOT") or None)
    ap.add_argument("--check-header", metavar="GPSDR_H", help="compare the layout with gpsdr.h and exit")
    args = ap.parse_args()

    if args.check_header:
        problems = check_header(args.check_header)
        for p in problems:
            print(f"gpsdr_pose: layout differs: {p}", file=sys.stderr)
        if not problems:
            print(f"gpsdr_pose: layout matches {args.check_header}", file=sys.stderr)
        return 1 if problems else 0

    service_name = args.service if args.service.startswith("gpsdr/") else "gpsdr/" + args.service
    if service_name not in SERVICES:
        print(f"gpsdr_pose: unknown service {args.service!r}; known: {', '.join(SERVICES)}", file=sys.stderr)
        return 1
    msg_type, history_size, buffer_size, deadline_ms = SERVICES[service_name]

    import iceoryx2 as iox2

    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().config(bus_config(iox2, args.iox2_prefix, args.iox2_root)).create(iox2.ServiceType.Ipc)
    name = iox2.ServiceName.new(service_name)
    service = (
        node.service_builder(name)
        .publish_subscribe(msg_type)
        .history_size(history_size)
        .subscriber_max_buffer_size(buffer_size)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .open_or_create()
    )
    subscriber = service.subscriber_builder().buffer_size(buffer_size).create()
    events = (
        node.service_builder(name)
        .event()
        .max_notifiers(MAX_PUBLISHERS)
        .max_listeners(MAX_SUBSCRIBERS)
        .notifier_created_event(iox2.EventId.new(EVENT_NOTIFIER_CREATED))
        .notifier_dropped_event(iox2.EventId.new(EVENT_NOTIFIER_DROPPED))
        .notifier_dead_event(iox2.EventId.new(EVENT_NOTIFIER_DEAD))
        .open_or_create()
    )
    listener = events.listener_builder().create()
    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    guard = waitset.attach_deadline(listener, iox2.Duration.from_millis(deadline_ms))
    # A stopped and continued process (Ctrl-Z and fg, SIGSTOP and SIGCONT) sees its wait
    # interrupted, which iceoryx2 reports as Interrupt, as for SIGINT. Python's C-level
    # handler writes each signal's number to the wake-up pipe at once (the Python handler
    # would run only after the check): a SIGCONT there, and the wait resumes
    # (docs/RELIABILITY.md, the soak). iceoryx2 installs its own handlers, SIGCONT's too,
    # at the first wait: one wait first, then ours.
    waitset.wait_and_process_with_timeout(iox2.Duration.from_millis(0))
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_r, False)
    os.set_blocking(wake_w, False)
    signal.set_wakeup_fd(wake_w)
    signal.signal(signal.SIGCONT, lambda *_: None)

    def continued() -> bool:
        try:
            return signal.SIGCONT in os.read(wake_r, 256)
        except BlockingIOError:
            return False

    print(f"gpsdr_pose: waiting on {service_name} ({msg_type.type_name()})", file=sys.stderr, flush=True)

    received = 0
    end = time.monotonic() + args.timeout_s if args.timeout_s else None
    while args.count is None or received < args.count:
        if end is not None:
            left = end - time.monotonic()
            if left <= 0:
                print(f"gpsdr_pose: timed out after {received} messages", file=sys.stderr)
                return 1
            ids, result = waitset.wait_and_process_with_timeout(iox2.Duration.from_secs_f64(min(left, 1.0)))
        else:
            ids, result = waitset.wait_and_process()
        if result == iox2.WaitSetRunResult.Interrupt and continued():
            continue
        if result in (iox2.WaitSetRunResult.Interrupt, iox2.WaitSetRunResult.TerminationRequest):
            break
        if any(i.has_event_from(guard) for i in ids):
            listener.try_wait()  # take the wake-ups, else the WaitSet fires again at once
        # Drain on every wake-up: samples can be queued whatever woke us.
        while args.count is None or received < args.count:
            sample = subscriber.receive()
            if sample is None:
                break
            msg = msg_type.from_buffer_copy(sample.payload().contents)
            del sample  # hand the slot back to the publisher
            received += 1
            if args.format == "json":
                print(json.dumps(json_value(as_dict(msg)), separators=(",", ":")), flush=True)
            elif msg_type is PoseV1:
                print(line_of(msg), flush=True)
            else:
                print(status_line_of(msg), flush=True)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:
        sys.exit(0)
