//! gpsdr's bus messages as the bytes of their `#[repr(C)]` layout, for the Unix-socket
//! transport: the same bytes iceoryx2 carries in shared memory.
//!
//! The four message kinds on a socket are told apart by their size (80, 104, 120, 264
//! bytes), so a packet carries the message and nothing else: zerocopy's `as_bytes()` and
//! `read_from_bytes` (see `gpsdr_ipc_types::Message`).

use gpsdr_ipc_types::{GpsFixV1, GyroSampleV1, PoseV1, WheelSampleV1};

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

#[cfg(test)]
mod tests {
    use super::*;
    use gpsdr_ipc_types::zerocopy::{FromBytes, IntoBytes};

    #[test]
    fn a_pose_survives_its_bytes() {
        let mut p = PoseV1::default();
        p.header.seq = 7;
        p.gyro_t_publish_ns = -3;
        p.lat_deg = 37.5;
        let back = PoseV1::read_from_bytes(p.as_bytes()).unwrap();
        assert_eq!(back.header.seq, 7);
        assert_eq!(back.gyro_t_publish_ns, -3);
        assert_eq!(back.lat_deg, 37.5);
        assert!(PoseV1::read_from_bytes(&[0u8; GYRO_BYTES]).is_err());
    }
}
