//! `gpsdr nmea-out --device` on a real pseudo-terminal made here (the "serial line"),
//! fed by `gpsdr pub-test` in another process on a private bus; and its argument errors.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use gpsdr_test_support::TestBus;
use serialport::{SerialPort, TTYPort};

const GPSDR: &str = env!("CARGO_BIN_EXE_gpsdr");

fn checksum_ok(line: &str) -> bool {
    let Some((body, sum)) = line.strip_prefix('$').and_then(|l| l.split_once('*')) else {
        return false;
    };
    let c = body.bytes().fold(0u8, |c, b| c ^ b);
    sum.len() == 2 && u8::from_str_radix(sum, 16) == Ok(c)
}

#[test]
fn nmea_out_writes_each_periods_first_pose_to_a_serial_device() {
    let bus = TestBus::new("nmeaout");
    let (master, slave) = TTYPort::pair().unwrap();
    let device = slave.name().unwrap();
    let mut out = bus
        .cmd(GPSDR)
        .args([
            "nmea-out", "--rate", "10", "--baud", "115200", "--device", &device,
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(out.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    assert!(line.contains("writing to"), "{line}");
    // Poses k = 0..60, 10 ms apart, at UTC 2023-11-14T22:13:20Z + k * 10 ms: the first of
    // each 100 ms is k = 0, 10, ... 50; their fusion mode is k % 4 (0: initialising, 2: DR).
    let st = bus
        .cmd(GPSDR)
        .args([
            "pub-test",
            "-n",
            "60",
            "--interval-ms",
            "10",
            "--wait-subscribers",
            "1",
        ])
        .status()
        .unwrap();
    assert!(st.success());
    let mut reader = BufReader::new(master);
    reader
        .get_mut()
        .set_timeout(Duration::from_secs(5))
        .unwrap();
    let mut lines = Vec::new();
    while lines.len() < 24 {
        let mut l = String::new();
        reader.read_line(&mut l).expect("24 sentences within 5 s");
        lines.push(l);
    }
    let _ = Command::new("kill").arg(out.id().to_string()).status();
    assert!(out.wait().unwrap().success());
    drop(bus);

    for l in &lines {
        assert!(l.ends_with("\r\n") && checksum_ok(l.trim_end()), "{l:?}");
    }
    for (epoch, four) in lines.chunks(4).enumerate() {
        let k = epoch as f64 * 10.0;
        let kinds: Vec<&str> = four.iter().map(|l| &l[3..6]).collect();
        assert_eq!(kinds, ["GGA", "RMC", "VTG", "GSA"], "{four:?}");
        let f: Vec<Vec<&str>> = four
            .iter()
            .map(|l| l.split('*').next().unwrap().split(',').collect())
            .collect();
        assert_eq!(
            f[0][1],
            format!("2213{:02}.{:03}", 20 + epoch / 10, epoch % 10 * 100)
        );
        assert_eq!(f[1][9], "141123", "RMC date");
        if epoch % 2 == 1 {
            // Dead reckoning: the pose's own position, quality 6, mode E, GSA 2.
            let lat = 48.137 + k * 1e-5;
            let lon = 11.575 - k * 2e-5;
            let got_lat = 48.0 + f[0][2][2..].parse::<f64>().unwrap() / 60.0;
            let got_lon = 11.0 + f[0][4][3..].parse::<f64>().unwrap() / 60.0;
            assert!(
                (got_lat - lat).abs() < 1e-7 && (got_lon - lon).abs() < 1e-7,
                "{four:?}"
            );
            assert_eq!((f[0][6], f[0][7]), ("6", "00"));
            assert_eq!((f[1][2], f[1][12]), ("V", "E"));
            assert_eq!(f[2][9], "E");
            assert_eq!(f[3][2], "2");
        } else {
            // Initialising: no fix, no position.
            assert_eq!((f[0][2], f[0][6]), ("", "0"), "{four:?}");
            assert_eq!((f[1][2], f[1][12]), ("V", "N"));
            assert_eq!(f[3][2], "1");
        }
    }
}

#[test]
fn nmea_out_refuses_bad_arguments_with_a_reason() {
    let run = |args: &[&str]| {
        let o = Command::new(GPSDR)
            .arg("nmea-out")
            .args(args)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?} succeeded");
        String::from_utf8(o.stderr).unwrap()
    };
    assert!(run(&[]).contains("--device"), "an output is required");
    assert!(run(&["--pty", "/tmp/x", "--rate", "20"]).contains("outside 1 to 10 Hz"));
    let e = run(&["--device", "/dev/null", "--rate", "10", "--baud", "4800"]);
    assert!(e.contains("baud"), "{e}");
    let e = run(&["--pty", "/tmp/x", "--rmc-status-in-dr", "X"]);
    assert!(e.contains("[possible values: V, A]"), "{e}");
    let file = std::env::temp_dir().join(format!("gpsdr-nmea-occupied-{}", std::process::id()));
    std::fs::write(&file, "").unwrap();
    let e = run(&["--pty", file.to_str().unwrap()]);
    std::fs::remove_file(&file).unwrap();
    assert!(e.contains("is not a symlink"), "{e}");
    let help = Command::new(GPSDR)
        .args(["nmea-out", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8(help.stdout).unwrap();
    for words in [
        "dead reckoning",
        "--rmc-status-in-dr",
        "pseudo-terminal",
        "GGA quality",
    ] {
        assert!(help.contains(words), "--help says {words:?}");
    }
}
