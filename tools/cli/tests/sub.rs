//! `gpsdr sub` against a real publisher in another process (`gpsdr pub-test`), on a
//! private iceoryx2 prefix and root per test. The expected poses are computed here,
//! independently of the publisher's code.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

use gpsdr_test_support::{TestBus, signal};

const GPSDR: &str = env!("CARGO_BIN_EXE_gpsdr");

/// `gpsdr ARGS` on `bus`.
fn gpsdr(bus: &TestBus, args: &[&str]) -> Command {
    let mut c = bus.cmd(GPSDR);
    c.args(args);
    c
}

/// Starts `gpsdr sub ARGS` and returns once its ports are open (its stderr says so).
fn start_sub(bus: &TestBus, args: &[&str]) -> Child {
    let mut child = gpsdr(bus, &[&["sub"], args].concat())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawning gpsdr sub");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    assert!(
        line.starts_with("gpsdr sub: waiting on gpsdr/fusion/pose"),
        "unexpected stderr: {line:?}"
    );
    child
}

fn publish(bus: &TestBus, count: u64) {
    let out = gpsdr(
        bus,
        &[
            "pub-test",
            "--count",
            &count.to_string(),
            "--interval-ms",
            "5",
        ],
    )
    .output()
    .unwrap();
    assert!(
        out.status.success(),
        "pub-test failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn finish(child: Child) -> Output {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "gpsdr sub failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Ctrl-Z and `fg` (SIGSTOP, SIGCONT) do not end it: the wait's EINTR is not SIGINT.
#[test]
fn sub_stopped_and_continued_goes_on_printing() {
    let bus = TestBus::new("sigcont");
    let sub = start_sub(&bus, &["fusion/pose", "--format", "json", "-n", "5"]);
    signal(sub.id(), "STOP");
    std::thread::sleep(Duration::from_millis(200));
    signal(sub.id(), "CONT");
    std::thread::sleep(Duration::from_millis(200));
    publish(&bus, 5);
    let out = finish(sub);
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 5);
}

#[test]
fn sub_prints_every_published_pose_as_json_field_by_field() {
    let bus = TestBus::new("json");
    let sub = start_sub(
        &bus,
        &[
            "gpsdr/fusion/pose",
            "--format",
            "json",
            "--count",
            "12",
            "--timeout-s",
            "20",
        ],
    );
    publish(&bus, 12);
    let out = finish(sub);
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect();
    assert_eq!(lines.len(), 12);
    let mut last_publish_ns = 0;
    for (k, j) in lines.iter().enumerate() {
        let k = k as u64;
        let kf = k as f64;
        let u = |path: &str| {
            j.pointer(path)
                .and_then(|v| v.as_u64())
                .unwrap_or_else(|| panic!("{path} in {j}"))
        };
        let i = |path: &str| {
            j.pointer(path)
                .and_then(|v| v.as_i64())
                .unwrap_or_else(|| panic!("{path} in {j}"))
        };
        let f = |path: &str| {
            j.pointer(path)
                .and_then(|v| v.as_f64())
                .unwrap_or_else(|| panic!("{path} in {j}"))
        };
        let t_valid_ns = 1_000_000_000 + k as i64 * 10_000_000;
        assert_eq!(u("/header/seq"), k);
        assert_eq!(i("/header/t_valid_ns"), t_valid_ns);
        assert_eq!(i("/header/t_receive_ns"), t_valid_ns + 5_000_000);
        let t_publish_ns = i("/header/t_publish_ns");
        assert!(t_publish_ns > last_publish_ns, "publish times increase");
        last_publish_ns = t_publish_ns;
        assert_eq!(u("/header/source"), 6);
        assert_eq!(u("/header/source_instance"), 7);
        assert_eq!(u("/valid_mask"), (1 << 17) - 1);
        assert_eq!(u("/flags"), if k % 2 == 1 { 1 | 64 } else { 0 });
        assert_eq!(
            i("/utc_ns"),
            1_700_000_000_000_000_000 + k as i64 * 10_000_000
        );
        assert_eq!(f("/lat_deg"), 48.137 + kf * 1e-5);
        assert_eq!(f("/lon_deg"), 11.575 - kf * 2e-5);
        assert_eq!(f("/alt_m"), 519.5);
        assert_eq!(f("/vel_east_mps"), 1.25 * kf);
        assert_eq!(f("/vel_north_mps"), -0.5 * kf);
        assert_eq!(f("/heading_deg"), ((k * 37) % 360) as f64 + 0.5);
        assert_eq!(f("/speed_mps"), -2.5 + kf);
        assert_eq!(f("/yaw_rate_ccw_dps"), -3.75);
        assert_eq!(f("/distance_m"), 0.1 * kf);
        assert_eq!(f("/gyro_bias_dps"), 0.01);
        assert_eq!(f("/gyro_scale"), 1.002);
        assert_eq!(f("/odo_scale"), 0.998);
        assert_eq!(f("/cov_ee_m2"), 4.0 + kf);
        assert_eq!(f("/cov_en_m2"), -0.25);
        assert_eq!(f("/cov_nn_m2"), 9.0);
        assert_eq!(f("/drms_m"), (13.0 + kf).sqrt());
        assert_eq!(f("/ellipse_major_1sigma_m"), 3.0);
        assert_eq!(f("/ellipse_minor_1sigma_m"), 2.0);
        assert_eq!(f("/ellipse_major_azimuth_deg"), 175.0);
        assert_eq!(f("/heading_1sigma_deg"), 0.75);
        assert_eq!(i("/age_gps_ns"), 250_000_000);
        assert_eq!(i("/age_wheel_ns"), 20_000_000);
        assert_eq!(i("/age_gyro_ns"), 0);
        assert_eq!(u("/gyro_seq"), 1000 + k);
        assert_eq!(i("/gyro_t_publish_ns"), t_valid_ns + 6_000_000);
        assert_eq!(u("/motion_class"), k % 6);
        assert_eq!(u("/fusion_mode"), k % 4);
        assert_eq!(u("/init_state"), 3);
        // Every field checked, and padding never printed.
        assert_eq!(j.as_object().unwrap().len(), 32, "top-level fields: {j}");
        assert_eq!(j["header"].as_object().unwrap().len(), 6);
    }
}

#[test]
fn sub_prints_csv_with_one_header_row() {
    let bus = TestBus::new("csv");
    let sub = start_sub(
        &bus,
        &["fusion/pose", "-f", "csv", "-n", "3", "--timeout-s", "20"],
    );
    publish(&bus, 3);
    let text = String::from_utf8(finish(sub).stdout).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "{text}");
    let col = |name: &str| {
        rows[0]
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    assert_eq!(rows[0][0], "header.t_valid_ns");
    for (k, row) in rows[1..].iter().enumerate() {
        assert_eq!(row.len(), rows[0].len());
        assert_eq!(row[col("header.seq")], k.to_string());
        assert_eq!(
            row[col("lat_deg")].parse::<f64>().unwrap(),
            48.137 + k as f64 * 1e-5
        );
        assert_eq!(row[col("motion_class")], k.to_string());
    }
}

#[test]
fn sub_table_names_enums_and_flags() {
    let bus = TestBus::new("table");
    let sub = start_sub(&bus, &["fusion/pose", "-n", "2", "--timeout-s", "20"]);
    publish(&bus, 2);
    let text = String::from_utf8(finish(sub).stdout).unwrap();
    assert!(text.starts_with("--- gpsdr/fusion/pose seq 0\n"), "{text}");
    assert!(text.contains("--- gpsdr/fusion/pose seq 1\n"), "{text}");
    let line = |start: &str, nth: usize| {
        text.lines()
            .filter(|l| l.starts_with(start))
            .nth(nth)
            .unwrap_or_else(|| panic!("no {start}"))
            .to_owned()
    };
    assert!(
        line("motion_class ", 1).ends_with("1  (STRAIGHT)"),
        "{text}"
    );
    assert!(
        line("flags ", 1).ends_with("65  (REVERSING|ALTITUDE_HELD)"),
        "{text}"
    );
    assert!(line("header.source ", 0).ends_with("6  (TEST)"), "{text}");
}

#[test]
fn sub_times_out_without_a_publisher() {
    let bus = TestBus::new("timeout");
    let out = gpsdr(
        &bus,
        &["sub", "fusion/pose", "-n", "1", "--timeout-s", "0.3"],
    )
    .output()
    .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("timed out on gpsdr/fusion/pose after 0 of 1 messages"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn sub_rejects_an_unknown_service_and_lists_the_table() {
    let bus = TestBus::new("unknown");
    let out = gpsdr(&bus, &["sub", "fusion/nope"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown service \"fusion/nope\""), "{err}");
    assert!(err.contains("gpsdr/sensor/can/gyro"), "{err}");
}

#[test]
fn sub_help_shows_the_service_table() {
    let out = Command::new(GPSDR)
        .args(["sub", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    for name in [
        "gpsdr/sensor/gps/fix",
        "gpsdr/sensor/can/wheel",
        "gpsdr/fusion/status",
        "--format",
        "--count",
    ] {
        assert!(help.contains(name), "{name} missing from:\n{help}");
    }
}

#[test]
fn sub_exits_cleanly_on_sigterm() {
    let bus = TestBus::new("sigterm");
    let child = start_sub(&bus, &["fusion/pose"]);
    std::thread::sleep(Duration::from_millis(100));
    signal(child.id(), "TERM");
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "status {:?}", out.status);
}
