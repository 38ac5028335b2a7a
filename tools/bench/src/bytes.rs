//! gpsdr's bus messages as the bytes of their `#[repr(C)]` layout, for the Unix-socket
//! transport: the same bytes iceoryx2 carries in shared memory.
//!
//! The four message kinds on a socket are told apart by their size (80, 104, 120, 264
//! bytes), so a packet carries the message and nothing else.

use gpsdr_ipc_types::{GpsFixV1, GyroSampleV1, Message, PoseV1, WheelSampleV1};

pub const GYRO_BYTES: usize = size_of::<GyroSampleV1>();
pub const WHEEL_BYTES: usize = size_of::<WheelSampleV1>();
pub const GPS_BYTES: usize = size_of::<GpsFixV1>();
pub const POSE_BYTES: usize = size_of::<PoseV1>();

const _: () = assert!(
    GYRO_BYTES != WHEEL_BYTES
        && GYRO_BYTES != GPS_BYTES
        && GYRO_BYTES != POSE_BYTES
        && WHEEL_BYTES != GPS_BYTES
        && WHEEL_BYTES != POSE_BYTES
        && GPS_BYTES != POSE_BYTES,
    "the socket transport tells messages apart by size"
);

/// The message's bytes.
pub fn as_bytes<T: Message>(m: &T) -> &[u8] {
    // SAFETY: gpsdr's messages are `#[repr(C)]` with explicit padding fields and no implicit
    // padding (pinned by ipc-types/tests/layout.rs), so every byte is initialised.
    unsafe { std::slice::from_raw_parts((m as *const T).cast::<u8>(), size_of::<T>()) }
}

/// The message in `b`, if `b` has exactly its size.
pub fn from_bytes<T: Message>(b: &[u8]) -> Option<T> {
    if b.len() != size_of::<T>() {
        return None;
    }
    let mut m = T::default();
    // SAFETY: the sizes are equal; every field of gpsdr's messages is an integer, a float or
    // an array of them (enums are u8 fields), so any bit pattern is a valid value.
    unsafe {
        std::ptr::copy_nonoverlapping(b.as_ptr(), (&mut m as *mut T).cast::<u8>(), b.len());
    }
    Some(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_survives_its_bytes() {
        let mut p = PoseV1::default();
        p.header.seq = 7;
        p.gyro_t_publish_ns = -3;
        p.lat_deg = 37.5;
        let back: PoseV1 = from_bytes(as_bytes(&p)).unwrap();
        assert_eq!(back.header.seq, 7);
        assert_eq!(back.gyro_t_publish_ns, -3);
        assert_eq!(back.lat_deg, 37.5);
        assert!(from_bytes::<PoseV1>(&[0u8; GYRO_BYTES]).is_none());
    }
}
