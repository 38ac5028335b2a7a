//! NMEA epoch assembly: lines in, one [`ReceiverFix`] per receiver cycle out.
//!
//! A receiver sends a burst of sentences once per cycle. gpsdr keeps its own epoch
//! state (the `nmea` crate's stateful parser lets RMC overwrite GGA's fix type) and
//! ends an epoch
//! - at the cycle's last sentence, once that has been learnt: the same sentence (by
//!   address and occurrence, e.g. the second `GNGSA`, or the final part of `GLGSV`)
//!   ended [`EpochConfig::cycles_to_learn`] cycles in a row;
//! - or after [`EpochConfig::silence_timeout`] without a line ([`EpochAssembler::poll`]);
//! - or, while nothing is learnt yet, when a sentence with another time of day arrives.
//!   If that happens after learning, the learnt end was wrong and is learnt again.

use std::collections::{BTreeMap, VecDeque};

use chrono::{NaiveDate, NaiveTime};
use gpsdr_units::time::{MonoTime, Span};
use gpsdr_units::units::knots_to_mps;
use nmea::ParseResult;
use nmea::sentences::rmc::RmcStatusOfFix;
use nmea::sentences::{FaaMode, GgaData, GllData, GsaData, GstData, RmcData};

use crate::gps_fix::{FixMode, GgaQuality, ReceiverFix};
use crate::nmea_line::{self, Line, LineReject};

/// How epochs are delimited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpochConfig {
    /// An open epoch ends when no line has arrived for this long (checked by `poll`).
    pub silence_timeout: Span,
    /// Consecutive cycles that must end with the same sentence before it is trusted.
    pub cycles_to_learn: u32,
}

impl Default for EpochConfig {
    fn default() -> Self {
        // 4800 baud moves one 70-character sentence in about 0.15 s, so silence
        // shorter than that would split a cycle.
        EpochConfig {
            silence_timeout: Span::from_ms(300),
            cycles_to_learn: 2,
        }
    }
}

/// Counts of lines that did not contribute to a fix, by kind.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NmeaCounts {
    /// Lines seen (sentences, rejects, comments and blanks).
    pub lines: u64,
    /// Sentences that went into an epoch.
    pub used: u64,
    /// Valid sentences gpsdr does not use, by address (`GPGSV`, `PGRME`, ...).
    pub skipped: BTreeMap<String, u64>,
    /// Rejected lines, by reason.
    pub rejected: RejectCounts,
    /// Blank lines and `#` comments.
    pub comments: u64,
    /// Used sentences that arrived for an epoch already emitted, and were dropped.
    pub late: u64,
}

/// Rejected lines by [`LineReject`] kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RejectCounts {
    pub non_ascii: u64,
    pub too_long: u64,
    pub not_a_sentence: u64,
    pub truncated: u64,
    pub bad_checksum: u64,
    pub malformed: u64,
}

impl RejectCounts {
    fn count(&mut self, r: LineReject) {
        let c = match r {
            LineReject::NonAscii => &mut self.non_ascii,
            LineReject::TooLong => &mut self.too_long,
            LineReject::NotASentence => &mut self.not_a_sentence,
            LineReject::Truncated => &mut self.truncated,
            LineReject::BadChecksum { .. } => &mut self.bad_checksum,
            LineReject::Malformed => &mut self.malformed,
        };
        *c += 1;
    }

    pub fn total(&self) -> u64 {
        self.non_ascii
            + self.too_long
            + self.not_a_sentence
            + self.truncated
            + self.bad_checksum
            + self.malformed
    }
}

/// A sentence's place in its cycle: address (up to 6 bytes) and occurrence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CycleKey {
    address: [u8; 6],
    occurrence: u8,
}

#[derive(Default)]
struct Partial {
    t_first_rx: MonoTime,
    t_last_rx: MonoTime,
    time: Option<NaiveTime>,
    date: Option<NaiveDate>,
    gga: Option<GgaData>,
    rmc: Option<RmcData>,
    vtg_speed_mps: Option<f64>,
    vtg_course_deg: Option<f64>,
    gsa: Option<GsaData>,
    gsa_sats: u32,
    gst: Option<GstData>,
    gll: Option<GllData>,
    seen: Vec<CycleKey>,
    last_key: Option<CycleKey>,
}

/// Assembles lines into fixes. Feed it with [`push_line`](Self::push_line), call
/// [`poll`](Self::poll) when a read times out, and [`finish`](Self::finish) at the end
/// of a log; take fixes with [`next_fix`](Self::next_fix).
pub struct EpochAssembler {
    cfg: EpochConfig,
    open: Option<Partial>,
    /// Receive time of the first line since the last epoch ended.
    pending_rx: Option<MonoTime>,
    last_emitted_time: Option<NaiveTime>,
    /// The sentences (addresses) of the epoch emitted last.
    last_emitted_addresses: Vec<[u8; 6]>,
    learned_end: Option<CycleKey>,
    candidate_end: Option<CycleKey>,
    streak: u32,
    ready: VecDeque<ReceiverFix>,
    counts: NmeaCounts,
}

impl EpochAssembler {
    pub fn new(cfg: EpochConfig) -> Self {
        EpochAssembler {
            cfg,
            open: None,
            pending_rx: None,
            last_emitted_time: None,
            last_emitted_addresses: Vec::new(),
            learned_end: None,
            candidate_end: None,
            streak: 0,
            ready: VecDeque::new(),
            counts: NmeaCounts::default(),
        }
    }

    pub fn counts(&self) -> &NmeaCounts {
        &self.counts
    }

    /// Whether the cycle's last sentence has been learnt.
    pub fn end_is_learned(&self) -> bool {
        self.learned_end.is_some()
    }

    /// The next assembled fix, oldest first.
    pub fn next_fix(&mut self) -> Option<ReceiverFix> {
        self.ready.pop_front()
    }

    /// One line as received (trailing `\r\n` allowed), with its receive time.
    pub fn push_line(&mut self, raw: &[u8], t_rx: MonoTime) {
        self.counts.lines += 1;
        let trimmed = nmea_line::trim_eol(raw);
        if trimmed.iter().all(u8::is_ascii_whitespace) || trimmed.first() == Some(&b'#') {
            self.counts.comments += 1;
            return;
        }
        if self.pending_rx.is_none() {
            self.pending_rx = Some(t_rx);
        }
        let parsed = match nmea_line::parse_line(trimmed) {
            Ok(p) => p,
            Err(r) => {
                self.counts.rejected.count(r);
                return;
            }
        };
        // ASCII was checked by parse_line.
        let text = core::str::from_utf8(trimmed).unwrap_or("");
        let addr = nmea_line::address(text);
        let sentence = match parsed {
            Line::Skipped => {
                match self.counts.skipped.get_mut(addr) {
                    Some(n) => *n += 1,
                    None => {
                        self.counts.skipped.insert(addr.to_owned(), 1);
                    }
                }
                if let Some(p) = self.open.as_mut() {
                    p.t_last_rx = t_rx;
                    if gsv_is_final_or_not_gsv(text) {
                        note_key(p, addr);
                    }
                    self.end_if_learned();
                }
                return;
            }
            Line::Sentence(s) => s,
        };
        let time = sentence_time(&sentence);
        if let Some(t) = time {
            let open_time = self.open.as_ref().and_then(|p| p.time);
            match open_time {
                Some(ot) if ot != t => self.close(Close::TimeChange),
                // The time of the epoch just emitted: one of its sentences arriving
                // late, unless that epoch had this sentence already: then it is the
                // next cycle of a receiver whose time does not advance (frozen), a
                // new epoch (the core tells a frozen fix by its repeated UTC).
                None if self.open.is_none()
                    && self.last_emitted_time == Some(t)
                    && !self.last_emitted_addresses.contains(&address_bytes(addr)) =>
                {
                    self.counts.late += 1;
                    return;
                }
                _ => {}
            }
        }
        self.counts.used += 1;
        let first_rx = self.pending_rx.unwrap_or(t_rx);
        let p = self.open.get_or_insert_with(|| Partial {
            t_first_rx: first_rx,
            ..Partial::default()
        });
        p.t_last_rx = t_rx;
        if p.time.is_none() {
            p.time = time;
        }
        merge(p, *sentence, text);
        note_key(p, addr);
        self.end_if_learned();
    }

    /// Ends an open epoch that has been silent for the configured timeout.
    pub fn poll(&mut self, now: MonoTime) {
        if let Some(p) = &self.open
            && now - p.t_last_rx >= self.cfg.silence_timeout
        {
            self.close(Close::Timeout);
        }
    }

    /// Ends the open epoch, if any (end of a log).
    pub fn finish(&mut self) {
        self.close(Close::Timeout);
    }

    fn end_if_learned(&mut self) {
        let last = self.open.as_ref().and_then(|p| p.last_key);
        if last.is_some() && last == self.learned_end {
            self.close(Close::LearnedEnd);
        }
    }

    fn close(&mut self, why: Close) {
        self.pending_rx = None;
        let Some(p) = self.open.take() else { return };
        match why {
            Close::TimeChange => {
                if self.learned_end.is_some() {
                    // The learnt end did not come: learn again from this cycle.
                    self.learned_end = None;
                    self.streak = 0;
                }
                if p.last_key == self.candidate_end {
                    self.streak += 1;
                } else {
                    self.candidate_end = p.last_key;
                    self.streak = 1;
                }
                if self.streak >= self.cfg.cycles_to_learn {
                    self.learned_end = self.candidate_end;
                }
            }
            Close::LearnedEnd | Close::Timeout => {}
        }
        if p.time.is_some() {
            self.last_emitted_time = p.time;
            self.last_emitted_addresses.clear();
            self.last_emitted_addresses
                .extend(p.seen.iter().map(|k| k.address));
        }
        self.ready.push_back(build_fix(p));
    }
}

#[derive(Clone, Copy)]
enum Close {
    TimeChange,
    LearnedEnd,
    Timeout,
}

fn address_bytes(addr: &str) -> [u8; 6] {
    let mut address = [0u8; 6];
    for (d, s) in address.iter_mut().zip(addr.bytes()) {
        *d = s;
    }
    address
}

fn note_key(p: &mut Partial, addr: &str) {
    let address = address_bytes(addr);
    let occurrence = p.seen.iter().filter(|k| k.address == address).count();
    let key = CycleKey {
        address,
        occurrence: u8::try_from(occurrence).unwrap_or(u8::MAX),
    };
    p.seen.push(key);
    p.last_key = Some(key);
}

/// GSV comes in parts; only the final part can end a cycle.
fn gsv_is_final_or_not_gsv(line: &str) -> bool {
    if nmea_line::formatter(nmea_line::address(line)) != Some("GSV") {
        return true;
    }
    let mut f = line.split([',', '*']).skip(1);
    match (f.next(), f.next()) {
        (Some(total), Some(num)) => total == num,
        _ => true,
    }
}

fn sentence_time(s: &ParseResult) -> Option<NaiveTime> {
    match s {
        ParseResult::GGA(g) => g.fix_time,
        ParseResult::RMC(r) => r.fix_time,
        ParseResult::GLL(g) => g.fix_time,
        ParseResult::GST(g) => g.time,
        ParseResult::ZDA(z) => z.utc_time,
        _ => None,
    }
}

fn merge(p: &mut Partial, s: ParseResult, line: &str) {
    match s {
        ParseResult::GGA(g) => {
            p.gga.get_or_insert(g);
        }
        ParseResult::RMC(r) => {
            if p.date.is_none() {
                p.date = r.fix_date;
            }
            p.rmc.get_or_insert(r);
        }
        ParseResult::VTG(v) => {
            if p.vtg_speed_mps.is_none() {
                p.vtg_speed_mps = v
                    .speed_over_ground
                    .map(|kn| knots_to_mps(f64::from(kn)))
                    .or_else(|| nmea_line::vtg_kmh(line).map(gpsdr_units::units::kmh_to_mps));
            }
            if p.vtg_course_deg.is_none() {
                p.vtg_course_deg = v.true_course.map(f64::from);
            }
        }
        ParseResult::GSA(g) => {
            p.gsa_sats += u32::try_from(g.fix_sats_prn.len()).unwrap_or(0);
            p.gsa.get_or_insert(g);
        }
        ParseResult::GST(g) => {
            p.gst.get_or_insert(g);
        }
        ParseResult::GLL(g) => {
            p.gll.get_or_insert(g);
        }
        ParseResult::ZDA(z) => {
            if p.date.is_none()
                && let (Some(y), Some(m), Some(d)) = (z.year, z.month, z.day)
            {
                p.date = NaiveDate::from_ymd_opt(i32::from(y), u32::from(m), u32::from(d));
            }
        }
        _ => {}
    }
}

/// HDOP as sent; empty, non-positive or 99.x means "unknown".
fn valid_hdop(h: Option<f32>) -> Option<f64> {
    h.map(f64::from).filter(|h| *h > 0.0 && *h < 99.0)
}

fn build_fix(p: Partial) -> ReceiverFix {
    let quality = p
        .gga
        .as_ref()
        .and_then(|g| g.fix_type)
        .map(GgaQuality::from_nmea);
    let rmc_valid = p
        .rmc
        .as_ref()
        .is_some_and(|r| r.status_of_fix != RmcStatusOfFix::Invalid);
    let gga_pos = p
        .gga
        .as_ref()
        .filter(|_| quality.is_some_and(|q| q != GgaQuality::Invalid))
        .and_then(|g| Some((g.latitude?, g.longitude?)));
    let rmc_pos = p
        .rmc
        .as_ref()
        .filter(|_| rmc_valid)
        .and_then(|r| Some((r.lat?, r.lon?)));
    let gll_pos = p
        .gll
        .as_ref()
        .filter(|g| g.valid)
        .and_then(|g| Some((g.latitude?, g.longitude?)));
    let pos = gga_pos.or(rmc_pos).or(gll_pos);
    let alt_msl_m = gga_pos
        .and(p.gga.as_ref().and_then(|g| g.altitude))
        .map(f64::from);

    let faa_dr = |m: Option<FaaMode>| m == Some(FaaMode::Estimated);
    let dead_reckoning = quality == Some(GgaQuality::DeadReckoning)
        || p.rmc.as_ref().is_some_and(|r| faa_dr(r.faa_mode))
        || p.gll.as_ref().is_some_and(|g| faa_dr(g.faa_mode));

    // A satellite fix: GGA says so, or (without GGA) RMC or GLL is valid. Dead
    // reckoning, manual and simulated positions are kept, but with mode "no fix".
    let gll_valid = p.gll.as_ref().is_some_and(|g| g.valid);
    let satellite_fix = !dead_reckoning
        && match quality {
            Some(q) => q.is_satellite_fix(),
            None => rmc_valid || gll_valid,
        };
    let mode = if pos.is_none() || !satellite_fix {
        FixMode::NoFix
    } else if let Some(g) = &p.gsa {
        use nmea::sentences::gsa::GsaMode2;
        match g.mode2 {
            GsaMode2::NoFix => FixMode::NoFix,
            GsaMode2::Fix2D => FixMode::TwoD,
            GsaMode2::Fix3D => FixMode::ThreeD,
        }
    } else if alt_msl_m.is_some() {
        FixMode::ThreeD
    } else {
        FixMode::TwoD
    };

    let speed_mps = p
        .rmc
        .as_ref()
        .and_then(|r| r.speed_over_ground)
        .map(|kn| knots_to_mps(f64::from(kn)))
        .or(p.vtg_speed_mps);
    let course_deg = p
        .rmc
        .as_ref()
        .and_then(|r| r.true_course)
        .map(f64::from)
        .or(p.vtg_course_deg);
    let hdop = valid_hdop(p.gga.as_ref().and_then(|g| g.hdop))
        .or_else(|| valid_hdop(p.gsa.as_ref().and_then(|g| g.hdop)));
    let satellites_used = p
        .gga
        .as_ref()
        .and_then(|g| g.fix_satellites)
        .or((p.gsa.is_some()).then_some(p.gsa_sats));

    ReceiverFix {
        utc_date: p.date,
        utc_time: p.time,
        t_receive: p.t_first_rx,
        lat_deg: pos.map(|x| x.0),
        lon_deg: pos.map(|x| x.1),
        alt_msl_m,
        speed_mps,
        course_deg,
        hdop,
        quality,
        mode,
        satellites_used,
        lat_err_1sigma_m: p.gst.as_ref().and_then(|g| g.lat_sd).map(f64::from),
        lon_err_1sigma_m: p.gst.as_ref().and_then(|g| g.long_sd).map(f64::from),
        dead_reckoning,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: i64) -> MonoTime {
        MonoTime::from_ns(n * 1_000_000)
    }

    const CYCLE_1: [&str; 4] = [
        "$GPGGA,123519.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*5D",
        "$GPGSA,A,3,04,05,,09,12,,,24,,,,,2.5,1.3,2.1*39",
        "$GPRMC,123519.00,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*4F",
        "$GPVTG,084.4,T,,M,022.4,N,041.5,K*5B",
    ];

    fn cycle(sec: u32) -> Vec<String> {
        // Rewrite the time and the checksums.
        CYCLE_1
            .iter()
            .map(|l| {
                let body = &l[1..l.find('*').unwrap()];
                let body = body.replace("123519.00", &format!("1235{sec:02}.00"));
                crate::nmea_line::with_checksum(&body)
            })
            .collect()
    }

    #[test]
    fn one_fix_per_cycle_with_fields_from_the_right_sentences() {
        let mut a = EpochAssembler::new(EpochConfig::default());
        for (i, l) in cycle(19).iter().enumerate() {
            a.push_line(l.as_bytes(), ms(1000 + 10 * i as i64));
        }
        assert!(
            a.next_fix().is_none(),
            "nothing learnt yet: the epoch stays open"
        );
        a.finish();
        let f = a.next_fix().unwrap();
        assert_eq!(f.t_receive, ms(1000));
        assert_eq!(f.time_of_day_ms(), Some((12 * 3600 + 35 * 60 + 19) * 1000));
        assert_eq!(f.utc_date, NaiveDate::from_ymd_opt(1994, 3, 23));
        assert!((f.lat_deg.unwrap() - 48.1173).abs() < 1e-9);
        assert!((f.lon_deg.unwrap() - 11.516_666_666).abs() < 1e-8);
        assert!((f.speed_mps.unwrap() - 22.4 * 1852.0 / 3600.0).abs() < 1e-5);
        assert_eq!(f.course_deg, Some(84.4f32 as f64));
        assert_eq!(f.hdop, Some(0.9f32 as f64));
        assert_eq!(f.mode, FixMode::ThreeD);
        assert_eq!(f.satellites_used, Some(8));
        assert!(f.is_gps_fix());
    }

    #[test]
    fn learns_the_last_sentence_and_then_ends_epochs_without_waiting() {
        let mut a = EpochAssembler::new(EpochConfig::default());
        let mut t = 0;
        let mut emitted_after_vtg = Vec::new();
        for sec in 10..16 {
            for l in cycle(sec) {
                a.push_line(l.as_bytes(), ms(t));
                t += 50;
                if l.contains("VTG") {
                    emitted_after_vtg.push(a.next_fix().is_some());
                    while a.next_fix().is_some() {}
                } else {
                    // Before learning, the previous epoch ends at the next GGA.
                    while a.next_fix().is_some() {}
                }
            }
            t += 800;
        }
        // Cycles 10 and 11 teach VTG (seen as the end when 11 and 12 begin); from
        // cycle 12 on the fix comes out right at its VTG.
        assert_eq!(emitted_after_vtg, [false, false, true, true, true, true]);
        assert!(a.end_is_learned());
    }

    #[test]
    fn a_frozen_receiver_s_repeated_cycles_are_epochs_and_a_straggler_is_late() {
        let mut a = EpochAssembler::new(EpochConfig::default());
        let mut t = 0;
        let mut fixes = Vec::new();
        // Cycle 10, then cycle 11 four times (the receiver froze), then cycle 12.
        for sec in [10, 11, 11, 11, 11, 12] {
            for l in cycle(sec) {
                a.push_line(l.as_bytes(), ms(t));
                t += 50;
            }
            t += 800;
            a.poll(ms(t));
            while let Some(f) = a.next_fix() {
                fixes.push(f.time_of_day_ms().unwrap() / 1000 % 60);
            }
        }
        assert_eq!(fixes, [10, 11, 11, 11, 11, 12]);
        assert_eq!(a.counts().late, 0);
        // A sentence the emitted epoch did not have, with its time: late.
        let gll = crate::nmea_line::with_checksum("GPGLL,4807.038,N,01131.000,E,123512.00,A,A");
        a.push_line(gll.as_bytes(), ms(t));
        assert_eq!(a.counts().late, 1);
    }

    #[test]
    fn silence_timeout_ends_an_epoch() {
        let mut a = EpochAssembler::new(EpochConfig::default());
        for l in cycle(19) {
            a.push_line(l.as_bytes(), ms(0));
        }
        a.poll(ms(299));
        assert!(a.next_fix().is_none());
        a.poll(ms(300));
        assert!(a.next_fix().is_some());
    }

    #[test]
    fn dead_reckoning_quality_is_never_a_gps_fix_and_bad_hdop_is_none() {
        let mut a = EpochAssembler::new(EpochConfig::default());
        let gga = crate::nmea_line::with_checksum(
            "GPGGA,123519.00,4807.038,N,01131.000,E,6,08,99.9,545.4,M,46.9,M,,",
        );
        let rmc = crate::nmea_line::with_checksum(
            "GPRMC,123519.00,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W",
        );
        a.push_line(gga.as_bytes(), ms(0));
        a.push_line(rmc.as_bytes(), ms(1));
        a.finish();
        let f = a.next_fix().unwrap();
        assert_eq!(f.quality, Some(GgaQuality::DeadReckoning));
        assert!(f.lat_deg.is_some());
        assert!(!f.is_gps_fix());
        assert_eq!(f.hdop, None);
    }

    #[test]
    fn rejects_are_counted_by_kind() {
        let mut a = EpochAssembler::new(EpochConfig::default());
        for l in [
            "$GPGGA,1,2*00",
            "$GPGGA,123519",
            "# a comment",
            "",
            "$PGRME,15.0,M,22.5,M,27.0,M*1A",
            "$PGRME,15.0,M,22.5,M,27.0,M*1A",
        ] {
            a.push_line(l.as_bytes(), ms(0));
        }
        a.push_line(&[b'$', 0xff, b'*', b'0', b'0'], ms(0));
        let c = a.counts();
        assert_eq!(c.lines, 7);
        assert_eq!(c.rejected.bad_checksum, 1);
        assert_eq!(c.rejected.truncated, 1);
        assert_eq!(c.rejected.non_ascii, 1);
        assert_eq!(c.comments, 2);
        assert_eq!(c.skipped.get("PGRME"), Some(&2));
        assert_eq!(c.used, 0);
    }
}
