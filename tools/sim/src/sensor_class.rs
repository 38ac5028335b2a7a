//! Sensor classes (issue 24): which gyro and GPS a drive is simulated with, named as
//! gyro-and-GPS pairs. The drive folder stays CAN + NMEA: a class's gyro is put on the
//! car's own yaw-rate frame (the Hyundai's ESP12) at the gyro's rate, on the frame's
//! DBC grid; its GPS writes the same NMEA. The odometer is always the car's.
//!
//! | class | gyro | GPS | effects (lever arm, wheel mismatch, CAN jitter) |
//! |---|---|---|---|
//! | `hyundai` | the car's ESC yaw rate, `[can_yaw_*]`, at the frame's rate | SiRF/u-blox-like `[gps]` | `[effects_hyundai]` (automotive's installation; off before issue 24's re-baseline) |
//! | `phone` | consumer MEMS `[gyro_phone]` at 10 Hz, idle and driving vibration | phone `[gps_phone]`: 4 to 16 m, course lag | `[effects_phone]` |
//! | `phone100` | the same phone gyro at 100 Hz | phone | `[effects_phone]` |
//! | `automotive` | automotive ESC-grade `[gyro_automotive]` at 100 Hz | `[gps]` | `[effects_automotive]` |
//! | `paper` | the paper's analogue SV-8000CB `[gyro_paper]` through the ADC of `[gyro_voltage]`, 100 Hz | `[gps]` | `[effects_paper]` |

use std::fmt;

use crate::table::{ClassGyroParams, EffectParams, GpsParams, GyroVoltageParams, SensorTable};

/// A gyro-and-GPS pair.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SensorClass {
    /// The car's own sensors, in the car's installation (lever arm, rear wheel mismatch,
    /// CAN jitter: `[effects_hyundai]`, since issue 24's re-baseline).
    #[default]
    Hyundai,
    /// A phone's gyro at 10 Hz and a phone's GPS.
    Phone,
    /// The phone's gyro at 100 Hz and a phone's GPS.
    Phone100,
    /// An automotive (ESC-grade) yaw-rate sensor and the u-blox-like GPS.
    Automotive,
    /// The paper's analogue gyro (EPSON TOYOCOM SV-8000CB) behind an ADC, and the
    /// u-blox-like GPS (issue 25).
    Paper,
}

/// A name [`SensorClass::from_name`] does not know.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct UnknownSensorClass(pub String);

impl fmt::Display for UnknownSensorClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = SensorClass::ALL.iter().map(|c| c.name()).collect();
        write!(
            f,
            "unknown sensor class {:?}; known: {}",
            self.0,
            names.join(", ")
        )
    }
}

/// Where a class's gyro comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GyroSource<'a> {
    /// The car's own yaw-rate signal (`[can_yaw_hyundai]` or `[can_yaw_toyota]`).
    Car,
    /// A class gyro at `rate_hz`.
    Class {
        params: &'a ClassGyroParams,
        rate_hz: f64,
        /// The random streams' name.
        stream: &'static str,
        /// An analogue gyro's voltage model and ADC: the rate is read as a voltage,
        /// quantised by the ADC and converted back with the nominal figures. `None`:
        /// the gyro's rate goes on the frame directly.
        adc: Option<&'a GyroVoltageParams>,
    },
}

impl SensorClass {
    /// Every class, in the order the help lists them.
    pub const ALL: [SensorClass; 5] = [
        SensorClass::Hyundai,
        SensorClass::Phone,
        SensorClass::Phone100,
        SensorClass::Automotive,
        SensorClass::Paper,
    ];

    /// The one spelling (`--sensors`, scenario.toml).
    pub fn name(self) -> &'static str {
        match self {
            SensorClass::Hyundai => "hyundai",
            SensorClass::Phone => "phone",
            SensorClass::Phone100 => "phone100",
            SensorClass::Automotive => "automotive",
            SensorClass::Paper => "paper",
        }
    }

    pub fn from_name(name: &str) -> Result<Self, UnknownSensorClass> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| UnknownSensorClass(name.into()))
    }

    /// One line for `--help`.
    pub fn description(self) -> &'static str {
        match self {
            SensorClass::Hyundai => {
                "the car's own ESC yaw rate (ESP12, 100 Hz) and a SiRF/u-blox-like GPS; the automotive installation: antenna 0.5 m ahead, rear-wheel mismatch, CAN jitter (the default)"
            }
            SensorClass::Phone => {
                "a phone's MEMS gyro at 10 Hz on ESP12 (bias up to 1 deg/s, idle vibration) and a phone GPS (4 to 16 m, 1 s course lag); lever arm, rear-wheel mismatch, CAN jitter"
            }
            SensorClass::Phone100 => "as phone, the gyro at 100 Hz",
            SensorClass::Automotive => {
                "an automotive ESC-grade yaw-rate sensor at 100 Hz on ESP12 and the u-blox-like GPS; lever arm, rear-wheel mismatch, CAN jitter"
            }
            SensorClass::Paper => {
                "the paper's analogue SV-8000CB gyro through a 12-bit ADC (0.0488 deg/s a code) at 100 Hz on ESP12, and the u-blox-like GPS; lever arm, rear-wheel mismatch"
            }
        }
    }

    /// The class's gyro.
    pub fn gyro(self, table: &SensorTable) -> GyroSource<'_> {
        match self {
            SensorClass::Hyundai => GyroSource::Car,
            SensorClass::Phone => GyroSource::Class {
                params: &table.gyro_phone,
                rate_hz: table.gyro_phone.rate_hz,
                stream: "phone_gyro",
                adc: None,
            },
            SensorClass::Phone100 => GyroSource::Class {
                params: &table.gyro_phone,
                rate_hz: table.phone100_rate_hz,
                stream: "phone_gyro",
                adc: None,
            },
            SensorClass::Automotive => GyroSource::Class {
                params: &table.gyro_automotive,
                rate_hz: table.gyro_automotive.rate_hz,
                stream: "automotive_gyro",
                adc: None,
            },
            SensorClass::Paper => GyroSource::Class {
                params: &table.gyro_paper,
                rate_hz: table.gyro_paper.rate_hz,
                stream: "paper_gyro",
                adc: Some(&table.gyro_voltage),
            },
        }
    }

    /// Whether the class has a phone's GPS.
    pub fn phone_gps(self) -> bool {
        matches!(self, SensorClass::Phone | SensorClass::Phone100)
    }

    /// The class's GPS parameters; a phone's position sigma is `phone_sigma_m` (the
    /// per-seed draw).
    pub fn gps(self, table: &SensorTable, phone_sigma_m: f64) -> GpsParams {
        let mut p = table.gps.clone();
        if self.phone_gps() {
            p.position_sigma_m = phone_sigma_m;
            p.position_tau_s = table.gps_phone.position_tau_s;
            p.velocity_lag_tau_s = table.gps_phone.velocity_lag_tau_s;
        }
        p
    }

    /// The class's installation effects.
    pub fn effects(self, table: &SensorTable) -> &EffectParams {
        match self {
            SensorClass::Hyundai => &table.effects_hyundai,
            SensorClass::Phone | SensorClass::Phone100 => &table.effects_phone,
            SensorClass::Automotive => &table.effects_automotive,
            SensorClass::Paper => &table.effects_paper,
        }
    }
}

/// The `--sensors` help: every class with its line.
pub fn help() -> String {
    let mut s = String::from(
        "The gyro-and-GPS pair to simulate (sections of tools/sim/sensors.toml; the \
         class's gyro is sent on the car's yaw-rate frame at the gyro's rate, the odometer \
         is the car's):\n",
    );
    for c in SensorClass::ALL {
        s.push_str(&format!("\n  {:<11} {}", c.name(), c.description()));
    }
    s
}

/// Parse a `--sensors` value (for clap's `value_parser`).
pub fn parse(name: &str) -> Result<SensorClass, UnknownSensorClass> {
    SensorClass::from_name(name)
}

impl fmt::Display for SensorClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_an_unknown_name_lists_the_classes() {
        for c in SensorClass::ALL {
            assert_eq!(SensorClass::from_name(c.name()), Ok(c));
        }
        let e = SensorClass::from_name("tablet").unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown sensor class \"tablet\"; known: hyundai, phone, phone100, automotive, paper"
        );
        assert_eq!(SensorClass::default(), SensorClass::Hyundai);
    }
}
