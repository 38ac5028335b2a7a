//! `gpsdr-gps` on a real pseudo-terminal fed a damaged stream at stated rates: of the
//! sentences, 10 % with a wrong checksum, 5 % cut off mid-sentence, and before 5 % a
//! burst of random non-ASCII bytes (what a wrong baud rate or a loose connector gives).
//! Every damaged line is counted in its category, none is fatal, and every epoch whose
//! two sentences came through whole gives its fix. Prints the figures.

mod common;

use std::io::Write;
use std::path::Path;
use std::time::Duration;

use common::{Env, link, pty_pair, receive};
use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_ipc_types::Bus;
use gpsdr_ipc_types::services::GPS_FIX;
use gpsdr_test_support::num;
use serialport::SerialPort;

/// A small deterministic generator (xorshift), so the damage is the same every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// True with probability `pct` %.
    fn pct(&mut self, pct: u64) -> bool {
        self.next() % 100 < pct
    }
}

/// Epoch `k` of the drive: one fix a second from 10:00:00 UTC on 2026-12-12.
fn sentences(k: u32) -> [String; 2] {
    let (h, m, s) = (10 + k / 3600, (k / 60) % 60, k % 60);
    let mins = format!("{:.4}", 7.0 + f64::from(k) * 1e-4);
    [
        with_checksum(&format!(
            "GPGGA,{h:02}{m:02}{s:02}.00,480{mins},N,01131.500,E,1,08,0.9,545.4,M,46.9,M,,"
        )),
        with_checksum(&format!(
            "GPRMC,{h:02}{m:02}{s:02}.00,A,480{mins},N,01131.500,E,022.4,084.4,121226,003.1,W"
        )),
    ]
}

#[test]
fn damaged_lines_at_stated_rates_are_counted_and_whole_epochs_all_give_fixes() {
    let env = Env::new("faultrates");
    let (mut master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let bus = Bus::open("gps-fault-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let d = env.start(&dev);
    d.wait_log("device opened");

    let epochs = 300u32;
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let (mut bad_sum, mut cut, mut noise, mut whole) = (0u64, 0u64, 0u64, 0usize);
    let mut fixes = Vec::new();
    for k in 0..epochs {
        let mut intact = true;
        let mut bytes = Vec::new();
        for s in sentences(k) {
            if rng.pct(5) {
                noise += 1;
                let burst: Vec<u8> = (0..16).map(|_| 0x80 | (rng.next() as u8)).collect();
                bytes.extend_from_slice(&burst);
                bytes.extend_from_slice(b"\r\n");
            }
            if rng.pct(10) {
                bad_sum += 1;
                intact = false;
                let mut b = s.clone();
                let last = if b.ends_with('0') { "1" } else { "0" };
                b.replace_range(b.len() - 1.., last);
                bytes.extend_from_slice(format!("{b}\r\n").as_bytes());
            } else if rng.pct(5) {
                cut += 1;
                intact = false;
                bytes.extend_from_slice(format!("{}\r\n", &s[..s.len() / 2]).as_bytes());
            } else {
                bytes.extend_from_slice(format!("{s}\r\n").as_bytes());
            }
        }
        whole += usize::from(intact);
        master.write_all(&bytes).unwrap();
        master.flush().unwrap();
        std::thread::sleep(Duration::from_millis(15));
        while let Some(f) = sub.receive().unwrap() {
            fixes.push(f);
        }
    }
    // The last epoch closes after the receiver's silence.
    std::thread::sleep(Duration::from_millis(600));
    fixes.extend(receive(&sub, 0));
    while let Some(f) = sub.receive().unwrap() {
        fixes.push(f);
    }
    let exit = d.terminate("exit: ");
    println!(
        "{epochs} epochs, {} sentences: {bad_sum} wrong checksums, {cut} cut off, {noise} noise bursts; \
         {whole} epochs whole, {} fixes published; gpsdr-gps counted: {exit}",
        2 * epochs,
        fixes.len()
    );
    assert_eq!(num(&exit, "bad_checksum"), bad_sum, "{exit}");
    assert_eq!(num(&exit, "non_ascii"), noise, "{exit}");
    assert_eq!(
        num(&exit, "rejected"),
        bad_sum + cut + noise,
        "every damaged line rejected: {exit}"
    );
    assert_eq!(num(&exit, "truncated"), cut, "{exit}");
    // Every whole sentence is used, or counted late (it came after its epoch closed).
    assert_eq!(
        num(&exit, "used") + num(&exit, "late"),
        u64::from(2 * epochs) - bad_sum - cut,
        "{exit}"
    );
    assert!(
        fixes.len() >= whole,
        "{} fixes for {whole} whole epochs",
        fixes.len()
    );
    assert!(fixes.len() <= epochs as usize);
    assert!(
        bad_sum > 30 && cut > 10 && noise > 10,
        "the damage happened"
    );
    drop(slave);
}
