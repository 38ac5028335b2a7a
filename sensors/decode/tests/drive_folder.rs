//! A drive folder made from the RAV4 minute (can.log on the boot clock, 1 Hz
//! gps.tnmea, the Toyota mapping) read back through `DriveFolder`: receive order, every
//! wheel and yaw sample of the dataset, every fix with its time of validity.

mod common;

use std::path::PathBuf;

use gpsdr_decode::can_mapping::CanSample;
use gpsdr_decode::drive_folder::{DriveConfig, DriveError, DriveFolder, DriveInput};
use gpsdr_decode::truth::{TruthRow, TruthWriter};

fn folder(name: &str) -> PathBuf {
    let d = gpsdr_test_support::scratch(&format!("decode-{name}"));
    std::fs::create_dir_all(d.join("dbc")).unwrap();
    let mapping = std::fs::read_to_string(common::data("dbc/toyota_2017_base.mapping.toml"))
        .unwrap()
        .replace("dbc = \"toyota_2017_base.dbc\"", "dbc = \"dbc/toyota.dbc\"");
    std::fs::write(d.join("mapping.toml"), mapping).unwrap();
    std::fs::copy(
        common::data("dbc/toyota_2017_base.dbc"),
        d.join("dbc/toyota.dbc"),
    )
    .unwrap();
    let can = std::fs::read_to_string(common::data("rav4/raw_can.candump.log")).unwrap();
    std::fs::write(d.join("can.log"), format!("# clock=boot\n{can}")).unwrap();
    std::fs::write(d.join("gps.tnmea"), common::rav4_tnmea_1hz()).unwrap();
    d
}

#[test]
fn rav4_folder_yields_every_sample_and_fix_in_receive_order() {
    let dir = folder("rav4");
    let mut w = TruthWriter::new(Vec::new()).unwrap();
    w.write_row(&TruthRow {
        t_s: 46408.6,
        lat_deg: 37.72,
        lon_deg: -122.47,
        speed_mps: 8.0,
        ..TruthRow::default()
    })
    .unwrap();
    std::fs::write(dir.join("truth.csv"), w.into_inner()).unwrap();
    std::fs::write(
        dir.join("scenario.toml"),
        "[scenario]\nname = \"rav4\"\nseed = 7\n[[zones]]\nkind = \"tunnel\"\nfrom_s = 46420.0\nto_s = 46430.5\n",
    )
    .unwrap();
    let f = DriveFolder::open(&dir).unwrap();
    assert!(f.gps_timestamped);
    assert_eq!(f.truth().unwrap().unwrap().len(), 1);
    let sc = f.scenario().unwrap().unwrap();
    assert_eq!(sc.seed, Some(7));
    assert_eq!(sc.zones, vec![("tunnel".to_owned(), 46420.0, 46430.5)]);
    let cfg = DriveConfig {
        can_iface: Some("can0".into()),
        ..DriveConfig::default()
    };
    let mut inputs = f.inputs(cfg).unwrap();
    let (mut wheels, mut yaws, mut fixes, mut last_t) = (0, 0, Vec::new(), None);
    for i in inputs.by_ref() {
        let i = i.unwrap();
        let t = i.t_available();
        assert!(last_t.is_none_or(|l| l <= t), "receive order");
        last_t = Some(t);
        match i {
            DriveInput::Can {
                sample: CanSample::WheelSpeeds { .. },
                ..
            } => wheels += 1,
            DriveInput::Can {
                sample: CanSample::YawRate { .. },
                ..
            } => yaws += 1,
            DriveInput::Gps(g) => fixes.push(g),
            _ => {}
        }
    }
    assert_eq!(inputs.clock(), Some("boot"));
    // The dataset's CSVs have 4,974 rows each.
    assert_eq!((wheels, yaws), (4974, 4974));
    assert_eq!(fixes.len(), 60);
    for g in &fixes[1..] {
        let tv = g.t_valid.unwrap();
        let lat = (g.fix.t_receive - tv).as_secs_f64();
        assert!((0.15..0.26).contains(&lat), "t_receive - t_valid {lat}");
        assert!(g.t_available >= g.fix.t_receive);
    }
    let c = inputs.counts();
    assert_eq!(c.nmea.rejected.total(), 0);
    assert!(c.other_iface > 0);
    assert!(
        c.can.zero_padded >= 28,
        "the 28 seven-byte 0x0AA frames at least"
    );
    assert_eq!(
        c.dropped_frames, 0,
        "Toyota's mapped messages have no counters"
    );
    println!("RAV4 folder counts: {c:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_files_and_plain_nmea_beside_a_boot_clock_are_errors() {
    let dir = folder("plain");
    std::fs::rename(dir.join("gps.tnmea"), dir.join("x")).unwrap();
    assert!(matches!(DriveFolder::open(&dir), Err(DriveError::NoGps(_))));
    let plain: String = std::fs::read_to_string(dir.join("x"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{}\n", l.split_once(") ").unwrap().1))
        .collect();
    std::fs::write(dir.join("gps.nmea"), &plain).unwrap();
    let f = DriveFolder::open(&dir).unwrap();
    assert!(!f.gps_timestamped);
    assert!(matches!(
        f.inputs(DriveConfig::default()),
        Err(DriveError::PlainNmeaNeedsRealtime { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}
