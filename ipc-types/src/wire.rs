//! A message's bytes, exactly as they lie in shared memory: for recordings
//! (`gpsdrd --record`) and byte-level tests.
//!
//! Sound because every [`Message`] is `#[repr(C)]`, has no implicit padding (pinned by
//! `tests/layout.rs`) and is built only of integers, floats and arrays of them (enums
//! are `u8` fields with named constants), so every byte is initialised and every bit
//! pattern is a valid value. [`PlainBytes`] is implemented here for those types only.

use crate::{GpsFixV1, GyroSampleV1, Message, PoseV1, StatusV1, WheelSampleV1};

/// A message type whose every bit pattern is valid and whose bytes are all initialised.
///
/// # Safety
/// Only for `#[repr(C)]` types without implicit padding whose fields are all integers,
/// floats, or arrays and structs of them.
pub unsafe trait PlainBytes: Message {}

// SAFETY: see the module docs; tests/layout.rs checks the padding of each.
unsafe impl PlainBytes for GpsFixV1 {}
// SAFETY: as above.
unsafe impl PlainBytes for WheelSampleV1 {}
// SAFETY: as above.
unsafe impl PlainBytes for GyroSampleV1 {}
// SAFETY: as above.
unsafe impl PlainBytes for PoseV1 {}
// SAFETY: as above.
unsafe impl PlainBytes for StatusV1 {}

/// The message's bytes (native byte order, as in shared memory).
pub fn as_bytes<T: PlainBytes>(m: &T) -> &[u8] {
    // SAFETY: `T: PlainBytes`: every byte of `*m` is initialised; the slice borrows `m`.
    unsafe { core::slice::from_raw_parts((m as *const T).cast::<u8>(), size_of::<T>()) }
}

/// A message from exactly `size_of::<T>()` bytes (any alignment); `None` for another length.
pub fn from_bytes<T: PlainBytes>(b: &[u8]) -> Option<T> {
    if b.len() != size_of::<T>() {
        return None;
    }
    // SAFETY: the length is right, `read_unaligned` needs no alignment, and every bit
    // pattern is a valid `T` (`T: PlainBytes`).
    Some(unsafe { core::ptr::read_unaligned(b.as_ptr().cast::<T>()) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_round_trip_bit_for_bit() {
        let mut g = GyroSampleV1::default();
        g.header.seq = 7;
        g.header.t_receive_ns = -3;
        g.yaw_rate_ccw_dps = -0.125;
        let b = as_bytes(&g).to_vec();
        assert_eq!(b.len(), size_of::<GyroSampleV1>());
        let back: GyroSampleV1 = from_bytes(&b).unwrap();
        assert_eq!(as_bytes(&back), &b[..]);
        assert_eq!(back.yaw_rate_ccw_dps, -0.125);
        assert!(from_bytes::<GyroSampleV1>(&b[1..]).is_none());
        let mut odd = vec![0u8];
        odd.extend_from_slice(&b);
        let unaligned: GyroSampleV1 = from_bytes(&odd[1..]).unwrap();
        assert_eq!(unaligned.header.seq, 7);
    }
}
