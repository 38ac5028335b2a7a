//! What the core noticed about its inputs and its own decisions: counters and flags
//! carried in every pose (health is data: a fault changes the pose, never stops it).

/// Cumulative counts of inputs the core would not use, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InputFaults {
    /// A sample whose time equals the previous one of its sensor (dropped).
    pub duplicate: u32,
    /// A sample older than the previous one of its sensor (dropped).
    pub backwards: u32,
    /// A gap in the gyro or odometer stream longer than its limit (bridged).
    pub gyro_gaps: u32,
    pub odo_gaps: u32,
    /// NaN or infinite values (dropped).
    pub non_finite: u32,
    /// Values no car produces: a wheel speed over 100 m/s (dropped).
    pub implausible: u32,
    /// Gyro samples that jumped from the previous one by more than a car can turn
    /// (`GateConfig::gyro_max_step_dps`): spikes, dropped.
    pub gyro_spikes: u32,
    /// GPS fixes whose UTC did not advance: a frozen receiver (not used).
    pub gps_frozen: u32,
    /// GPS fixes that arrived before the gyro had reached their time of validity and
    /// waited for it (used then; `navigator/early_fix.rs`).
    pub fixes_held: u32,
}

impl InputFaults {
    /// Whether a sample valid at `t` comes out of order after its sensor's `last` one
    /// (at the same time: a duplicate; earlier: backwards), counted; such a sample is
    /// dropped.
    pub fn out_of_order(&mut self, t: crate::MonoTime, last: crate::MonoTime) -> bool {
        if t > last {
            return false;
        }
        if t == last {
            self.duplicate += 1;
        } else {
            self.backwards += 1;
        }
        true
    }
}

/// Cumulative counts of the core's own decisions on GPS.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GateCounters {
    /// Position fixes rejected by the innovation gate.
    pub position_rejected: u32,
    /// Course (absolute and turn) updates rejected by the gate.
    pub course_rejected: u32,
    /// Speed updates rejected by the gate.
    pub speed_rejected: u32,
    /// Re-acquisitions: position (and heading) reset to a run of consistent
    /// rejected fixes.
    pub reacquisitions: u32,
}

/// Flags describing the pose just published.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PoseFlags {
    /// The car is reversing (from the odometer's direction).
    pub reversing: bool,
    /// Reversing was inferred from GPS velocity opposite to the heading (no direction signal).
    pub reversing_inferred: bool,
    /// The latest GPS fix was rejected by a gate.
    pub gps_rejected: bool,
    /// The GPS receiver is frozen (UTC not advancing).
    pub gps_frozen: bool,
    /// Position (and heading) were reset by the re-acquisition rule since the last pose.
    pub reacquired: bool,
    /// The gyro's sign disagrees with the GPS course rate.
    pub yaw_sign_suspect: bool,
    /// A gyro gap was bridged in the last second.
    pub gyro_gap: bool,
    /// A learnt noise value is held at its bound (docs/fusion.md, "Noise learnt
    /// online"): the sensor is outside what the core takes for a working one.
    pub noise_clamped: bool,
    /// The gyro bias estimate reached its bound (5 deg/s) and is held there: sticky, a
    /// sensor that far off needs a look.
    pub bias_clamped: bool,
}
