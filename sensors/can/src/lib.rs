//! # gpsdr-can: SocketCAN frames to `gpsdr/sensor/can/wheel` and `.../gyro`
//!
//! A thin loop over `gpsdr-decode`'s car mapping. The socket is filtered in the kernel to
//! the mapped ids, its receive buffer enlarged (a burst must fit: the default holds about
//! 277 frames), and read with [`rx::recv`], which returns each frame's kernel stamp and
//! the socket's drop counter (`SO_RXQ_OVFL`). Stamps are `CLOCK_REALTIME`, which steps;
//! [`receive_time`] moves them onto `CLOCK_MONOTONIC` by their age at read time, and a
//! stamp that is across a clock step is replaced by the read time (and counted).
//! An interface that goes away is reopened with back-off.
//!
//! - Mapped frames are checked by `gpsdr-decode`'s `CanMonitor` ([`Decoder`]): stale
//!   (repeated alive counter) and bad-checksum frames are counted and not used.
//! - Wheel and gyro samples are numbered with one [`SeqCounter`] over both services (the
//!   daemon's merger orders each process by it).
//! - `--record FILE` ([`record`]): the frames read, in candump `-l` format, kernel stamps
//!   on `CLOCK_REALTIME`.
//! - `--replay FILE --speed X` ([`replay`]): a candump log published instead of the
//!   interface, through the same decoder, with the logged stamps as receive times (as
//!   `gpsdr replay`), paced by `gpsdr-pace`.

pub mod config;
pub mod reader;
pub mod record;
pub mod replay;
pub mod rx;
pub mod wake;

use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use gpsdr_decode::can_mapping::{CarMapping, MappingConfig};
use gpsdr_decode::can_monitor::MonitorCounts;
use gpsdr_ipc_types::Bus;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_process::Notifier;
use gpsdr_units::time::{MonoTime, Span};
use socketcan::CanFilter;
use tracing::info;

pub use config::Config;
/// The conversion gpsdr-can publishes with (in gpsdr-messages, shared with the daemon's tests).
pub use gpsdr_messages::{CanFrame, Decoder, FrameCounts, Out};
pub use reader::{Publishers, Reader};
use wake::StopRequest;

/// Loads a mapping and the DBC it names (relative to the mapping file).
pub fn load_mapping(path: &Path) -> anyhow::Result<CarMapping> {
    use gpsdr_decode::trusted_file::{MAX_CONFIG_BYTES, MAX_DBC_BYTES, read_to_string};
    let text = read_to_string(path, MAX_CONFIG_BYTES)?;
    let cfg: MappingConfig =
        toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let dbc_path = path.parent().unwrap_or(Path::new(".")).join(&cfg.dbc);
    let dbc = read_to_string(&dbc_path, MAX_DBC_BYTES)
        .with_context(|| format!("the DBC named by {}", path.display()))?;
    CarMapping::load(&text, &dbc).with_context(|| format!("resolving {}", path.display()))
}

/// Where a frame's receive time came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StampSource {
    /// The kernel's stamp, moved onto the monotonic clock.
    Kernel,
    /// The stamp was further than the limit from now (a clock step between the frame's
    /// arrival and its read): the read time.
    AcrossClockStep,
    /// The socket gave no stamp: the read time.
    Missing,
}

/// The monotonic receive time of a frame stamped `stamp_rt` (CLOCK_REALTIME ns), read
/// when the clocks said `now_rt` and `now_mono`.
///
/// The stamp's age on the realtime clock is subtracted from the monotonic read time, so
/// a step of the realtime clock before the frame came is harmless; a step between the
/// frame's arrival and the read makes the age negative or huge, and the read time is used.
pub fn receive_time(
    stamp_rt: Option<i64>,
    now_rt: i64,
    now_mono: MonoTime,
    max_age: Span,
) -> (MonoTime, StampSource) {
    match stamp_rt {
        None => (now_mono, StampSource::Missing),
        Some(s) => {
            let age = now_rt.saturating_sub(s);
            if (0..=max_age.as_ns()).contains(&age) {
                (now_mono - Span::from_ns(age), StampSource::Kernel)
            } else {
                (now_mono, StampSource::AcrossClockStep)
            }
        }
    }
}

/// `CLOCK_REALTIME` now, ns.
pub fn realtime_now_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid, writable timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_REALTIME, &mut ts) };
    ts.tv_sec * 1_000_000_000 + ts.tv_nsec
}

/// `CLOCK_REALTIME` and `CLOCK_MONOTONIC` read as one instant: the pair whose two
/// monotonic reads bracket the realtime read most tightly (of four tries). A process
/// preempted between two clock reads (a loaded head unit, an emulated VM) would
/// otherwise shift a frame's receive time by the preemption.
pub fn clock_pair() -> (i64, MonoTime) {
    let mut best: Option<(i64, i64, MonoTime)> = None;
    for _ in 0..4 {
        let m1 = monotonic_now();
        let rt = realtime_now_ns();
        let m2 = monotonic_now();
        let gap = (m2 - m1).as_ns();
        let mid = m1 + Span::from_ns(gap / 2);
        if best.is_none_or(|b| gap < b.0) {
            best = Some((gap, rt, mid));
        }
        if gap < 100_000 {
            break;
        }
    }
    let (_, rt, mono) = best.expect("four tries");
    (rt, mono)
}

/// Counters since start, logged as `key=value` pairs.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub frames: u64,
    pub other_datagrams: u64,
    /// What the decoder counted (error, remote, unmapped, zero-padded, dropped frames,
    /// direction samples).
    pub decode: FrameCounts,
    pub wheel_published: u64,
    pub gyro_published: u64,
    pub stamps_kernel: u64,
    pub stamps_across_step: u64,
    pub stamps_missing: u64,
    /// Frames the kernel dropped because the socket buffer was full (SO_RXQ_OVFL).
    pub kernel_drops: u64,
    pub read_errors: u64,
    pub publish_errors: u64,
    /// Frames that could not be written to the `--record` file.
    pub record_errors: u64,
    pub opens: u64,
    pub open_failures: u64,
}

impl Counts {
    pub fn line(&self) -> String {
        format!(
            "frames={} error_frames={} remote_frames={} other_datagrams={} not_mapped={} \
             zero_padded={} dropped_frames={} wheel={} gyro={} directions={} stamps_kernel={} \
             stamps_across_step={} stamps_missing={} kernel_drops={} read_errors={} \
             publish_errors={} record_errors={} opens={} open_failures={}",
            self.frames,
            self.decode.error_frames,
            self.decode.remote_frames,
            self.other_datagrams,
            self.decode.not_mapped,
            self.decode.zero_padded,
            self.decode.dropped_frames,
            self.wheel_published,
            self.gyro_published,
            self.decode.directions,
            self.stamps_kernel,
            self.stamps_across_step,
            self.stamps_missing,
            self.kernel_drops,
            self.read_errors,
            self.publish_errors,
            self.record_errors,
            self.opens,
            self.open_failures,
        )
    }
}

/// Decodes one received frame with the shared conversion (gpsdr-messages) and keeps
/// its counts in `c`.
pub fn decode_frame(
    dec: &mut Decoder,
    f: &CanFrame,
    t_rx: MonoTime,
    c: &mut Counts,
    outs: &mut Vec<Out>,
) {
    dec.frame(f, t_rx, |m| outs.push(m));
    c.decode = dec.counts();
}

/// Kernel filters for the mapped ids: data frames of exactly those ids.
pub fn filters(ids: &[u32]) -> Vec<CanFilter> {
    const EFF: u32 = 0x8000_0000;
    const RTR: u32 = 0x4000_0000;
    ids.iter()
        .map(|&id| {
            if id > 0x7FF {
                CanFilter::new(id | EFF, 0x1FFF_FFFF | EFF | RTR)
            } else {
                CanFilter::new(id, 0x7FF | EFF | RTR)
            }
        })
        .collect()
}

/// The program: reads `cfg.interface` until `stop` is set; with `record`, also writes
/// every frame read to that file ([`record`]).
pub fn run(
    cfg: &Config,
    bus: &Bus,
    stop: &StopRequest,
    record: Option<&Path>,
) -> anyhow::Result<Counts> {
    let mut reader = Reader::new(cfg, record, Instant::now())?;
    let mut out = Publishers::open(bus)?;
    info!(interface = %cfg.interface, mapping = %cfg.mapping.display(), "gpsdr-can started");
    // systemd (Type=notify): the wheel and gyro services exist now; pings from this loop.
    let mut notifier = Notifier::from_env().context("$NOTIFY_SOCKET")?;
    notifier.ready(&format!("reading {}", cfg.interface));
    while !stop.is_requested() {
        notifier.main_loop_tick();
        let now = Instant::now();
        reader.on_tick(now);
        // The loop's own next deadline: the status line, the watchdog's next ping. Until
        // then it sleeps unless a frame or a stop request comes (wake.rs).
        let mut deadline = reader.next_status();
        if let Some(every) = notifier.ping_interval() {
            deadline = Some(deadline.map_or(now + every, |d| d.min(now + every)));
        }
        reader.on_wake(now, stop, deadline, &mut out)?;
    }
    Ok(reader.shutdown())
}

/// What the frame checks counted, as `key=value` pairs (after [`Counts::line`] in the
/// status and exit lines; the stale and bad-checksum frames are its `dropped_frames`).
pub fn monitor_line(m: &MonitorCounts) -> String {
    format!(
        "stale={} stuck={} lost_by_counter={} lost_by_time={} gaps={} checksums_checked={} \
         bad_checksums={}",
        m.stale,
        m.stuck,
        m.lost_by_counter,
        m.lost_by_time,
        m.gaps,
        m.checksums_checked,
        m.bad_checksums
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rx::RxFrame;
    use gpsdr_ipc_types::gyro::gyro_valid;
    use gpsdr_ipc_types::header::source;
    use gpsdr_ipc_types::wheel::wheel_valid;

    #[test]
    fn kernel_stamps_move_to_the_monotonic_clock_and_steps_fall_back() {
        let max = Span::from_ms(1000);
        let mono = MonoTime::from_ns(50_000_000_000);
        let rt = 1_700_000_000_000_000_000;
        // 3 ms old: 3 ms before the monotonic read time.
        assert_eq!(
            receive_time(Some(rt - 3_000_000), rt, mono, max),
            (
                MonoTime::from_ns(50_000_000_000 - 3_000_000),
                StampSource::Kernel
            )
        );
        // The realtime clock stepped +10 years before the frame came: stamps and now agree.
        let year = 365 * 86_400 * 1_000_000_000_i64;
        let rt2 = rt + 10 * year;
        assert_eq!(
            receive_time(Some(rt2 - 1_000), rt2, mono, max).1,
            StampSource::Kernel
        );
        // Stepped +10 years between arrival and read, or -1 h: the read time.
        assert_eq!(
            receive_time(Some(rt), rt2, mono, max),
            (mono, StampSource::AcrossClockStep)
        );
        assert_eq!(
            receive_time(Some(rt), rt - 3_600_000_000_000, mono, max),
            (mono, StampSource::AcrossClockStep)
        );
        assert_eq!(
            receive_time(None, rt, mono, max),
            (mono, StampSource::Missing)
        );
    }

    fn toyota() -> CarMapping {
        load_mapping(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../tests/data/dbc/toyota_2017_base.mapping.toml"),
        )
        .unwrap()
    }

    fn frame(id: u32, hex: &str) -> RxFrame {
        let bytes: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
            .collect();
        let mut data = [0u8; 8];
        data[..bytes.len()].copy_from_slice(&bytes);
        RxFrame {
            id,
            extended: false,
            remote: false,
            error: false,
            len: bytes.len() as u8,
            data,
            stamp_realtime_ns: None,
            drops: None,
        }
    }

    #[test]
    fn rav4_frames_give_the_datasets_values_with_headers() {
        // The first 0x024 and 0x0AA frames of tests/data/rav4/raw_can.candump.log and
        // their rows in the dataset's decoded CSVs.
        let mut d = Decoder::new(toyota(), Span::from_ms(2), 3, Span::from_ms(2000));
        let mut c = Counts::default();
        let mut out = Vec::new();
        let t = MonoTime::from_ns(1_000_000_000);
        for (id, hex) in [
            (0x024, "01FE01D541F980BB"),
            (0x0AA, "25B525B525A0258D"),
            (0x260, "08FFFB0000001884"),
        ] {
            decode_frame(&mut d, &frame(id, hex).as_frame(), t, &mut c, &mut out);
        }
        assert_eq!(out.len(), 2);
        let Out::Gyro(g) = out[0] else {
            panic!("{:?}", out[0])
        };
        assert_eq!(format!("{:.3}", g.yaw_rate_ccw_dps), "-0.560");
        assert_eq!(g.valid_mask, gyro_valid::YAW_RATE);
        assert_eq!(
            (g.header.t_receive_ns, g.header.t_valid_ns),
            (1_000_000_000, 998_000_000)
        );
        assert_eq!(
            (g.header.source, g.header.source_instance),
            (source::CAN_READER, 3)
        );
        let Out::Wheel(w) = out[1] else {
            panic!("{:?}", out[1])
        };
        let got: Vec<String> = w
            .wheel_speed_mps
            .iter()
            .map(|v| format!("{v:.5}"))
            .collect();
        assert_eq!(got, ["8.01667", "8.01667", "7.90556", "7.95833"]);
        assert_eq!(w.valid_mask, wheel_valid::WHEEL_SPEED, "no gear seen yet");
        assert_eq!(c.decode.not_mapped, 1);
    }
}
