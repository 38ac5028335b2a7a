//! Received CAN frames -> `gpsdr.GyroSample.v1` and `gpsdr.WheelSample.v1`.
//!
//! Per frame, as the car sends it: a frame's yaw rate is one gyro message; its wheel
//! speeds and pulse counters (one frame may hold both) are one wheel message. Mapped
//! frames are checked by `gpsdr-decode`'s [`CanMonitor`] first (alive counters,
//! checksums where known, lost frames): a stale or corrupt frame is counted and not
//! used, as a drive folder's replay drops it. The wheel message's gear is the direction
//! held by [`TravelHold`] (unknown once the direction signal is `gear_hold` old).

use gpsdr_decode::can_mapping::{CanSample, CarMapping, FrameFit, Travel};
use gpsdr_decode::can_monitor::{CanMonitor, MonitorCounts};
use gpsdr_decode::candump::{CanRecord, Iface as LogIface};
use gpsdr_decode::travel::TravelHold;
use gpsdr_ipc_types::gyro::gyro_valid;
use gpsdr_ipc_types::header::source;
use gpsdr_ipc_types::wheel::{gear, wheel_valid};
use gpsdr_ipc_types::{GyroSampleV1, HeaderV1, WheelSampleV1};
use gpsdr_units::time::{MonoTime, Span};

/// One classical CAN frame as received (the identifier without flags).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CanFrame<'a> {
    pub id: u32,
    pub extended: bool,
    pub remote: bool,
    pub error: bool,
    pub data: &'a [u8],
}

impl<'a> CanFrame<'a> {
    /// A logged record as the live socket would have read it; `None` for a CAN FD
    /// record (the live socket reads classical frames only). At most 8 data bytes.
    pub fn from_record(r: &'a CanRecord) -> Option<Self> {
        (!r.fd).then(|| CanFrame {
            id: r.id,
            extended: r.extended,
            remote: r.remote,
            error: false,
            data: &r.data()[..r.data().len().min(8)],
        })
    }
}

/// What the decoder counted of the frames it was given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCounts {
    pub error_frames: u64,
    pub remote_frames: u64,
    pub not_mapped: u64,
    pub zero_padded: u64,
    /// Mapped frames not used: a repeated alive counter (stale) or a bad checksum.
    pub dropped_frames: u64,
    pub directions: u64,
}

/// A message to publish.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Out {
    Wheel(WheelSampleV1),
    Gyro(GyroSampleV1),
}

/// Frames to messages through the mapping.
pub struct Decoder {
    mapping: CarMapping,
    monitor: CanMonitor,
    /// The name the frame checks file frames under (they key on the id only).
    iface: Option<LogIface>,
    latency: Span,
    source_instance: u16,
    travel: TravelHold,
    samples: Vec<CanSample>,
    counts: FrameCounts,
}

impl Decoder {
    /// `latency`: receive time minus time of validity; `gear_hold`: how long a direction
    /// sample stands for the car's travel ([`gpsdr_decode::travel::DEFAULT_GEAR_HOLD`]).
    pub fn new(mapping: CarMapping, latency: Span, source_instance: u16, gear_hold: Span) -> Self {
        Decoder {
            monitor: CanMonitor::new(&mapping),
            iface: LogIface::new("can"),
            mapping,
            latency,
            source_instance,
            travel: TravelHold::new(gear_hold),
            samples: Vec::new(),
            counts: FrameCounts::default(),
        }
    }

    pub fn mapping(&self) -> &CarMapping {
        &self.mapping
    }

    /// What the frame checks counted.
    pub fn monitor_counts(&self) -> MonitorCounts {
        self.monitor.counts()
    }

    /// What this decoder counted since it was made.
    pub fn counts(&self) -> FrameCounts {
        self.counts
    }

    fn header(&self, t_rx: MonoTime) -> HeaderV1 {
        HeaderV1 {
            t_valid_ns: (t_rx - self.latency).as_ns(),
            t_receive_ns: t_rx.as_ns(),
            source: source::CAN_READER,
            source_instance: self.source_instance,
            ..HeaderV1::default()
        }
    }

    /// Decodes one data frame received at `t_rx`; calls `emit` per message.
    pub fn frame(&mut self, f: &CanFrame, t_rx: MonoTime, mut emit: impl FnMut(Out)) {
        if f.error {
            self.counts.error_frames += 1;
            return;
        }
        if f.remote {
            self.counts.remote_frames += 1;
            return;
        }
        let mut samples = std::mem::take(&mut self.samples);
        samples.clear();
        let fit = self.mapping.decode(t_rx, f.id, f.data, &mut samples);
        match fit {
            FrameFit::NotMapped => self.counts.not_mapped += 1,
            FrameFit::ZeroPadded { .. } => self.counts.zero_padded += 1,
            FrameFit::Full => {}
        }
        if fit != FrameFit::NotMapped {
            let checked = self
                .iface
                .and_then(|i| CanRecord::new(t_rx, i, f.id, f.extended, f.data))
                .is_none_or(|r| self.monitor.check(&r, fit));
            if !checked {
                self.counts.dropped_frames += 1;
                samples.clear();
            }
        }
        let mut wheel: Option<WheelSampleV1> = None;
        for s in &samples {
            match *s {
                CanSample::YawRate {
                    yaw_rate_ccw_dps, ..
                } => emit(Out::Gyro(GyroSampleV1 {
                    header: self.header(t_rx),
                    valid_mask: gyro_valid::YAW_RATE,
                    yaw_rate_ccw_dps,
                    ..GyroSampleV1::default()
                })),
                CanSample::Direction { travel, .. } => {
                    self.counts.directions += 1;
                    self.travel.set(t_rx, travel);
                }
                CanSample::WheelSpeeds { speed_mps, .. } => {
                    let w = wheel.get_or_insert_with(WheelSampleV1::default);
                    if let [Some(a), Some(b), Some(c), Some(d)] = speed_mps {
                        w.wheel_speed_mps = [a, b, c, d];
                        w.valid_mask |= wheel_valid::WHEEL_SPEED;
                    }
                }
                CanSample::WheelPulses { count, .. } => {
                    let w = wheel.get_or_insert_with(WheelSampleV1::default);
                    if let [Some(a), Some(b), Some(c), Some(d)] = count {
                        // Rolling counters: the low 32 bits keep their differences.
                        w.wheel_pulses = [a as u32, b as u32, c as u32, d as u32];
                        w.valid_mask |= wheel_valid::WHEEL_PULSES;
                    }
                }
            }
        }
        self.samples = samples;
        if let Some(mut w) = wheel {
            w.header = self.header(t_rx);
            // The mapping tells reverse from "not reverse": the latter is DRIVE here.
            let g = match self.travel.at(t_rx) {
                Travel::Forward => gear::DRIVE,
                Travel::Reverse => gear::REVERSE,
                Travel::Unknown => gear::UNKNOWN,
            };
            if g != gear::UNKNOWN {
                w.gear = g;
                w.valid_mask |= wheel_valid::GEAR;
            }
            emit(Out::Wheel(w));
        }
    }
}
