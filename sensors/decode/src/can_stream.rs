//! A candump log as decoded CAN inputs, in log order: every record of the chosen
//! interface through the car mapping, the frame checks ([`CanMonitor`]) and the pulse
//! unwrapping ([`PulseTracker`], signed by the direction [`TravelHold`] holds).
//! [`crate::drive_folder::DriveInputs`] merges it with the GPS log; `gpsdr decode can`
//! prints it, so what it shows is what a replay is fed.

use std::collections::VecDeque;
use std::io::BufRead;

use crate::can_mapping::{CanSample, CarMapping, FrameFit};
use crate::can_monitor::{CanMonitor, MonitorCounts, PulseCounts, PulseTracker};
use crate::candump::{CandumpCounts, CandumpReadError, CandumpReader};
use crate::drive_folder::{DEFAULT_MAX_PULSES_PER_S, DriveInput};
use crate::travel::TravelHold;

/// The decoded CAN inputs of one candump log.
pub struct CanStream<'m, R> {
    mapping: &'m CarMapping,
    reader: CandumpReader<R>,
    /// Read only frames of this interface (e.g. `can0`); `None`: all.
    iface: Option<String>,
    monitor: CanMonitor,
    pulses: PulseTracker,
    /// The direction that signs the pulse deltas.
    travel: TravelHold,
    scratch: Vec<CanSample>,
    other_iface: u64,
    dropped: u64,
}

impl<'m, R: BufRead> CanStream<'m, R> {
    pub fn new(mapping: &'m CarMapping, log: R, iface: Option<String>) -> Self {
        CanStream {
            mapping,
            reader: CandumpReader::new(log),
            iface,
            monitor: CanMonitor::new(mapping),
            pulses: PulseTracker::new(
                mapping.pulse_modulus.unwrap_or(256),
                DEFAULT_MAX_PULSES_PER_S,
            ),
            travel: TravelHold::default(),
            scratch: Vec::new(),
            other_iface: 0,
            dropped: 0,
        }
    }

    /// Reads records up to the next mapped frame that passes the checks and appends its
    /// inputs to `out` (a pulse delta before the counter sample it comes from); false at
    /// the end of the log.
    pub fn read_into(&mut self, out: &mut VecDeque<DriveInput>) -> Result<bool, CandumpReadError> {
        loop {
            let Some(r) = self.reader.read_record()? else {
                return Ok(false);
            };
            if let Some(i) = &self.iface
                && r.iface.as_str() != i
            {
                self.other_iface += 1;
                continue;
            }
            let fit = self.mapping.decode(r.t, r.id, r.data(), &mut self.scratch);
            if fit == FrameFit::NotMapped {
                continue;
            }
            if !self.monitor.check(&r, fit) {
                // Stale (repeated alive counter) or a bad checksum: counted, not used.
                self.dropped += 1;
                continue;
            }
            for sample in self.scratch.drain(..) {
                match sample {
                    CanSample::Direction { t, travel } => self.travel.set(t, travel),
                    CanSample::WheelPulses { t, count } => {
                        if self.monitor.lost_before_last() > 0 {
                            self.pulses.note_gap();
                        }
                        if let Some(d) = self.pulses.update(t, count, self.travel.at(t)) {
                            out.push_back(DriveInput::Pulses(d));
                        }
                    }
                    _ => {}
                }
                out.push_back(DriveInput::Can { sample, fit });
            }
            return Ok(true);
        }
    }

    /// The log's `# clock=` header, once read.
    pub fn clock(&self) -> Option<&str> {
        self.reader.clock()
    }

    pub fn candump_counts(&self) -> CandumpCounts {
        self.reader.counts()
    }

    pub fn monitor_counts(&self) -> MonitorCounts {
        self.monitor.counts()
    }

    pub fn pulse_counts(&self) -> PulseCounts {
        self.pulses.counts()
    }

    /// Frames of another interface than the one asked for.
    pub fn other_iface(&self) -> u64 {
        self.other_iface
    }

    /// Mapped frames not used: stale alive counter or bad checksum.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}
