//! One DBC signal's place in a frame: bit layout, sign, factor and offset.
//!
//! Bit numbering is the DBC's: bit `n` is bit `n % 8` (LSB = 0) of byte `n / 8`.
//! - Intel (`@1`, little endian): the start bit is the signal's least significant
//!   bit; the signal runs upwards through the bytes.
//! - Motorola (`@0`, big endian): the start bit is the signal's most significant bit;
//!   the signal runs down to bit 0 of its byte, then on from bit 7 of the next byte.

use thiserror::Error;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ByteOrder {
    Intel,
    Motorola,
}

/// A signal's layout and scaling, taken from a DBC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignalLayout {
    pub start_bit: u16,
    pub size: u8,
    pub byte_order: ByteOrder,
    pub signed: bool,
    pub factor: f64,
    pub offset: f64,
}

/// A DBC signal gpsdr cannot use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
pub enum LayoutError {
    #[error("signal size {size} is not 1 to 64 bits")]
    Size { size: u64 },
    #[error("signal does not fit in a {frame_bytes}-byte frame")]
    OutOfFrame { frame_bytes: u64 },
}

/// Encoding a value into a frame.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
pub enum EncodeError {
    #[error("value {value} is out of the signal's raw range")]
    OutOfRange { value: f64 },
    #[error("frame of {len} bytes is too short for the signal")]
    FrameTooShort { len: usize },
}

impl SignalLayout {
    pub fn from_dbc(sig: &can_dbc::Signal, frame_bytes: u64) -> Result<Self, LayoutError> {
        if sig.size == 0 || sig.size > 64 {
            return Err(LayoutError::Size { size: sig.size });
        }
        let layout = SignalLayout {
            start_bit: u16::try_from(sig.start_bit)
                .map_err(|_| LayoutError::OutOfFrame { frame_bytes })?,
            size: sig.size as u8,
            byte_order: match sig.byte_order {
                can_dbc::ByteOrder::LittleEndian => ByteOrder::Intel,
                can_dbc::ByteOrder::BigEndian => ByteOrder::Motorola,
            },
            signed: sig.value_type == can_dbc::ValueType::Signed,
            factor: sig.factor,
            offset: sig.offset,
        };
        match layout.bits().max() {
            Some(b) if u64::from(b) < frame_bytes * 8 => Ok(layout),
            _ => Err(LayoutError::OutOfFrame { frame_bytes }),
        }
    }

    /// Frame bit positions from the signal's most significant bit to its least.
    fn bits(&self) -> impl Iterator<Item = u16> + '_ {
        let size = u16::from(self.size);
        let start = self.start_bit;
        let mut pos = start;
        (0..size).map(move |i| match self.byte_order {
            ByteOrder::Intel => start + (size - 1 - i),
            ByteOrder::Motorola => {
                let p = pos;
                pos = if p % 8 == 0 { p + 15 } else { p - 1 };
                p
            }
        })
    }

    /// Whether any of the signal's bits lies in the first `len` bytes of a frame: a
    /// frame cut shorter than that carries nothing of the signal.
    pub fn touches(&self, len: usize) -> bool {
        self.bits().any(|b| usize::from(b / 8) < len)
    }

    /// The unsigned raw bits, `None` if the frame is too short.
    pub fn raw(&self, data: &[u8]) -> Option<u64> {
        let mut v = 0u64;
        for b in self.bits() {
            let byte = *data.get(usize::from(b / 8))?;
            v = (v << 1) | u64::from((byte >> (b % 8)) & 1);
        }
        Some(v)
    }

    /// The raw value, sign-extended for signed signals.
    pub fn raw_i64(&self, data: &[u8]) -> Option<i64> {
        let r = self.raw(data)?;
        Some(
            if self.signed && self.size < 64 && (r >> (self.size - 1)) & 1 == 1 {
                (r | (u64::MAX << self.size)) as i64
            } else {
                r as i64
            },
        )
    }

    /// The physical value: `raw * factor + offset`.
    pub fn value(&self, data: &[u8]) -> Option<f64> {
        Some(self.raw_i64(data)? as f64 * self.factor + self.offset)
    }

    /// Writes raw bits (the low `size` bits of `raw`).
    pub fn insert_raw(&self, raw: u64, data: &mut [u8]) -> Result<(), EncodeError> {
        let len = data.len();
        let n = u32::from(self.size);
        for (i, b) in self.bits().enumerate() {
            let bit = (raw >> (n - 1 - i as u32)) & 1;
            let byte = data
                .get_mut(usize::from(b / 8))
                .ok_or(EncodeError::FrameTooShort { len })?;
            let mask = 1u8 << (b % 8);
            if bit == 1 {
                *byte |= mask;
            } else {
                *byte &= !mask;
            }
        }
        Ok(())
    }

    /// Writes a physical value, rounded to the nearest raw step.
    pub fn encode(&self, value: f64, data: &mut [u8]) -> Result<(), EncodeError> {
        let raw = ((value - self.offset) / self.factor).round();
        let n = i32::from(self.size);
        let (lo, hi) = if self.signed {
            (-(2f64.powi(n - 1)), 2f64.powi(n - 1) - 1.0)
        } else {
            (0.0, 2f64.powi(n) - 1.0)
        };
        if !(lo..=hi).contains(&raw) {
            return Err(EncodeError::OutOfRange { value });
        }
        self.insert_raw(raw as i64 as u64, data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(start_bit: u16, size: u8, byte_order: ByteOrder, signed: bool) -> SignalLayout {
        SignalLayout {
            start_bit,
            size,
            byte_order,
            signed,
            factor: 1.0,
            offset: 0.0,
        }
    }

    #[test]
    fn motorola_bits_by_hand() {
        // Toyota WHEEL_SPEED_FR 6|15@0+: MSB is bit 6 of byte 0, then all of byte 1.
        // Bytes 0x1A 0x6F: byte0 bits 6..0 = 0011010, byte1 = 01101111 -> 0b0011010_01101111.
        let l = layout(6, 15, ByteOrder::Motorola, false);
        assert_eq!(l.raw(&[0x1A, 0x6F]), Some(0b001_1010_0110_1111));
        // KINEMATICS YAW_RATE 1|10@0+: bits 1..0 of byte 0, then byte 1.
        let y = layout(1, 10, ByteOrder::Motorola, false);
        assert_eq!(y.raw(&[0x02, 0x00]), Some(0b10_0000_0000));
        assert_eq!(y.raw(&[0x01, 0xFE]), Some(510));
    }

    #[test]
    fn intel_bits_by_hand() {
        // Hyundai WHL_SPD_FR 16|14@1+: byte 2 is the low 8 bits, byte 3's low 6 bits the high.
        let l = layout(16, 14, ByteOrder::Intel, false);
        assert_eq!(l.raw(&[0, 0, 0x34, 0xD2]), Some(0x1234));
        // ESP12 YAW_RATE 40|13@1+ spans bytes 5 and 6.
        let y = layout(40, 13, ByteOrder::Intel, false);
        assert_eq!(y.raw(&[0, 0, 0, 0, 0, 0xFF, 0x1F, 0]), Some(0x1FFF));
        assert_eq!(
            y.raw(&[0, 0, 0, 0, 0, 0xFF, 0x3F, 0]),
            Some(0x1FFF),
            "bit 53 is outside"
        );
    }

    #[test]
    fn signed_values_sign_extend() {
        let l = SignalLayout {
            factor: 0.1,
            ..layout(0, 16, ByteOrder::Intel, true)
        };
        assert_eq!(l.raw_i64(&[0xFF, 0xFF]), Some(-1));
        assert!((l.value(&[0x18, 0xFC]).unwrap() - -100.0).abs() < 1e-9);
        let m = layout(3, 12, ByteOrder::Motorola, true);
        assert_eq!(m.raw_i64(&[0x0F, 0xFF]), Some(-1));
        assert_eq!(m.raw_i64(&[0x08, 0x00]), Some(-2048));
    }

    #[test]
    fn encode_writes_only_the_signal_bits_and_rejects_out_of_range() {
        let l = SignalLayout {
            factor: 0.01,
            offset: -67.67,
            ..layout(6, 15, ByteOrder::Motorola, false)
        };
        let mut d = [0xFFu8; 8];
        l.encode(30.0, &mut d).unwrap();
        assert_eq!(d[0] & 0x80, 0x80, "bit 7 (the FAULT flag) untouched");
        assert!((l.value(&d).unwrap() - 30.0).abs() < 0.005);
        assert_eq!(
            l.encode(-100.0, &mut d),
            Err(EncodeError::OutOfRange { value: -100.0 })
        );
        assert_eq!(l.raw(&[0x00]), None, "a short frame gives None");
    }
}
