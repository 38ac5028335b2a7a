//! A drive folder as the bus messages the sensor processes' replays publish.
//!
//! `gpsdr-can --replay` and `gpsdr-gps --replay` publish a drive's logs through
//! [`Decoder`] and [`timed_fix_message`]; this does the same in-process (no bus, no
//! pacing), for the daemon's equivalence tests and the benchmarks' publisher: every
//! classical frame of `can.log` through the decoder at its logged stamp, every fix of the
//! GPS log at the times `gpsdr replay` gives it, merged in receive order (a fix goes
//! first only when it was available strictly before the next frame).

use std::collections::VecDeque;
use std::fs::File;
use std::io::BufReader;

use gpsdr_decode::candump::CandumpReader;
use gpsdr_decode::drive_folder::{CAN_LOG, DriveConfig, DriveError, DriveFolder, open_log};
use gpsdr_decode::gps_log::GpsLogFixes;
use gpsdr_decode::travel::DEFAULT_GEAR_HOLD;
use gpsdr_ipc_types::GpsFixV1;
use gpsdr_units::time::Span;

use crate::can::{CanFrame, Decoder, Out};
use crate::gps::timed_fix_message;

/// One message, as a sensor process would publish it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DriveMessage {
    Can(Out),
    Gps(GpsFixV1),
}

impl DriveMessage {
    /// The receive time, the merge key.
    pub fn t_receive_ns(&self) -> i64 {
        match self {
            DriveMessage::Can(Out::Gyro(g)) => g.header.t_receive_ns,
            DriveMessage::Can(Out::Wheel(w)) => w.header.t_receive_ns,
            DriveMessage::Gps(f) => f.header.t_receive_ns,
        }
    }
}

/// What the conversion did not publish.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DriveMessageCounts {
    /// CAN FD records (the live socket reads classical frames only).
    pub fd_records: u64,
    /// Frames of other interfaces than `DriveConfig::can_iface`.
    pub other_iface: u64,
    /// Fixes before the UTC-to-clock mapping was known.
    pub gps_without_time: u64,
}

/// The messages of a drive folder, in receive order.
pub struct DriveMessages {
    can: CandumpReader<BufReader<File>>,
    gps: GpsLogFixes<BufReader<File>>,
    decoder: Decoder,
    can_iface: Option<String>,
    next_can: VecDeque<Out>,
    can_done: bool,
    next_gps: Option<GpsFixV1>,
    gps_done: bool,
    pub counts: DriveMessageCounts,
}

impl DriveMessages {
    /// The folder's logs with the replays' defaults: no latency on the CAN stamps (the
    /// log's stamps are the receive times), the default gear hold.
    pub fn open(folder: &DriveFolder, cfg: DriveConfig) -> Result<Self, DriveError> {
        Ok(DriveMessages {
            can: CandumpReader::new(open_log(&folder.dir.join(CAN_LOG))?),
            gps: GpsLogFixes::new(open_log(&folder.gps_path)?, cfg.epoch, cfg.validity),
            decoder: Decoder::new(folder.mapping.clone(), Span::ZERO, 0, DEFAULT_GEAR_HOLD),
            can_iface: cfg.can_iface,
            next_can: VecDeque::new(),
            can_done: false,
            next_gps: None,
            gps_done: false,
            counts: DriveMessageCounts::default(),
        })
    }

    /// The decoder (its frame counts and frame checks).
    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    fn fill(&mut self) -> Result<(), DriveError> {
        while self.next_can.is_empty() && !self.can_done {
            let Some(r) = self.can.read_record()? else {
                self.can_done = true;
                break;
            };
            if self
                .can_iface
                .as_ref()
                .is_some_and(|i| r.iface.as_str() != i)
            {
                self.counts.other_iface += 1;
                continue;
            }
            let Some(f) = CanFrame::from_record(&r) else {
                self.counts.fd_records += 1;
                continue;
            };
            let out = &mut self.next_can;
            self.decoder.frame(&f, r.t, |m| out.push_back(m));
        }
        while self.next_gps.is_none() && !self.gps_done {
            match self.gps.next_fix()? {
                None => self.gps_done = true,
                Some(t) => match timed_fix_message(&t, 0) {
                    Some(m) => self.next_gps = Some(m),
                    None => self.counts.gps_without_time += 1,
                },
            }
        }
        Ok(())
    }
}

impl Iterator for DriveMessages {
    type Item = Result<DriveMessage, DriveError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Err(e) = self.fill() {
            return Some(Err(e));
        }
        let can_t = self
            .next_can
            .front()
            .map(|&m| DriveMessage::Can(m).t_receive_ns());
        let gps_t = self.next_gps.map(|f| f.header.t_receive_ns);
        match (can_t, gps_t) {
            (Some(c), Some(g)) if g < c => self.next_gps.take().map(|f| Ok(DriveMessage::Gps(f))),
            (Some(_), _) => self.next_can.pop_front().map(|m| Ok(DriveMessage::Can(m))),
            (None, Some(_)) => self.next_gps.take().map(|f| Ok(DriveMessage::Gps(f))),
            (None, None) => None,
        }
    }
}
