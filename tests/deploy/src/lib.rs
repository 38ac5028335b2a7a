//! Tests only: see `tests/systemd_units.rs`. The files under test are in `systemd/`.
