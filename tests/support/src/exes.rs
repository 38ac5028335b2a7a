//! The workspace's binaries.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// Where cargo puts this build's binaries (`target/debug`): the folder above the
/// running test binary's `deps/`.
pub fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

/// `bin` of the workspace package `package`, built (if this test process did not
/// build it yet) into [`target_dir`].
pub fn workspace_exe(package: &str, bin: &str) -> PathBuf {
    workspace_exes(&[(package, bin)]).remove(0)
}

/// Each `(package, bin)`, built in one `cargo build` (only those this test process did
/// not build yet), their paths in [`target_dir`] in the same order.
pub fn workspace_exes(bins: &[(&str, &str)]) -> Vec<PathBuf> {
    static BUILT: Mutex<Option<HashSet<String>>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    let built = built.get_or_insert_with(HashSet::new);
    let todo: Vec<_> = bins
        .iter()
        .filter(|(p, b)| !built.contains(&format!("{p}/{b}")))
        .collect();
    if !todo.is_empty() {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut c = Command::new(cargo);
        c.args(["build", "-q"]).current_dir(crate::repo());
        for (p, b) in &todo {
            c.args(["-p", p, "--bin", b]);
        }
        let st = c.status().expect("running cargo build");
        let names: Vec<_> = todo.iter().map(|(_, b)| *b).collect();
        assert!(st.success(), "building {}", names.join(", "));
        built.extend(todo.iter().map(|(p, b)| format!("{p}/{b}")));
    }
    let dir = target_dir();
    bins.iter()
        .map(|(_, b)| {
            let exe = dir.join(b);
            assert!(exe.is_file(), "{} missing", exe.display());
            exe
        })
        .collect()
}

/// The workspace binary `name`, already built: beside `exe` (a test's own binary from
/// `cargo nextest run --workspace`), else in the build's target directory. A nextest
/// archive (tests/run's VM) holds only the binaries of packages with selected tests;
/// there the second place serves, as the guest sees the host's tree at its own path.
pub fn built_exe(exe: &Path, name: &str) -> PathBuf {
    let beside = exe.parent().unwrap().join(name);
    let target = option_env!("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| crate::repo().join("target"))
        .join("debug")
        .join(name);
    [beside, target.clone()]
        .into_iter()
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "{name} is neither beside {} nor at {}: build it (cargo build -p gpsdr-can \
                 -p gpsdr-gps -p gpsdr-daemon -p gpsdr-cli)",
                exe.display(),
                target.display()
            )
        })
}
