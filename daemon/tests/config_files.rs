//! `gpsdrd` refuses a configuration it should not trust, with a clear error, and starts
//! cold from a calibration file it should not trust (docs/SECURITY.md, "Loaders").

mod common;

use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::Command;

#[test]
fn world_writable_or_oversized_config_is_refused_by_name() {
    let dir = std::env::temp_dir().join(format!("gpsdrd-cfgfiles-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("gpsdrd.toml");
    std::fs::write(&cfg, "[vehicle]\nid = \"x\"\n").unwrap();
    std::fs::set_permissions(&cfg, std::fs::Permissions::from_mode(0o666)).unwrap();
    let run = || {
        Command::new(env!("CARGO_BIN_EXE_gpsdrd"))
            .arg("--config")
            .arg(&cfg)
            .arg("--print-config")
            .output()
            .unwrap()
    };
    let o = run();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("writable by every user (mode 0666)"), "{err}");
    // The sensor processes' configs too.
    for (pkg, bin) in [("gpsdr-gps", "gpsdr-gps"), ("gpsdr-can", "gpsdr-can")] {
        let o = Command::new(gpsdr_test_support::workspace_exe(pkg, bin))
            .arg("--config")
            .arg(&cfg)
            .arg("--print-config")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{bin} read a world-writable config");
        assert!(err.contains("writable by every user"), "{bin}: {err}");
    }
    std::fs::set_permissions(&cfg, std::fs::Permissions::from_mode(0o644)).unwrap();
    assert!(run().status.success(), "the same file, 0644, is read");
    std::fs::write(&cfg, "#".repeat(300 * 1024)).unwrap();
    let o = run();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("at most 262144 are accepted"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_world_writable_calibration_is_ignored_with_the_reason() {
    let dir = std::env::temp_dir().join(format!("gpsdrd-calfiles-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cal = dir.join("calibration.toml");
    std::fs::write(&cal, "vehicle_id = \"x\"\n").unwrap();
    std::fs::set_permissions(&cal, std::fs::Permissions::from_mode(0o646)).unwrap();
    let e = gpsdr_daemon::calibration::load(&cal, "x", "h").unwrap_err();
    assert!(
        matches!(
            e,
            gpsdr_daemon::calibration::CalibrationLoadError::Refused(_)
        ),
        "{e}"
    );
    assert!(e.to_string().contains("chmod o-w"), "{e}");
    assert!(Path::new(&cal).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_world_writable_mapping_is_refused() {
    let dir = std::env::temp_dir().join(format!("gpsdrd-mapfiles-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = common::rav4();
    let text = std::fs::read_to_string(src.join("mapping.toml")).unwrap();
    let cfg: toml::Value = toml::from_str(&text).unwrap();
    let dbc = cfg["dbc"].as_str().unwrap();
    std::fs::copy(src.join(dbc), dir.join(Path::new(dbc).file_name().unwrap())).unwrap();
    let mapping = dir.join("mapping.toml");
    std::fs::write(
        &mapping,
        text.replace(dbc, Path::new(dbc).file_name().unwrap().to_str().unwrap()),
    )
    .unwrap();
    assert!(gpsdr_decode::drive_folder::load_mapping(&mapping).is_ok());
    std::fs::set_permissions(&mapping, std::fs::Permissions::from_mode(0o666)).unwrap();
    let e = gpsdr_decode::drive_folder::load_mapping(&mapping).unwrap_err();
    assert!(e.to_string().contains("writable by every user"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
