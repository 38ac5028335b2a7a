//! # gpsdr-ipc-types: the bus contract
//!
//! The message types that travel between gpsdr's processes on iceoryx2, the one table
//! of services ([`services`]), and the helpers that open every port from it ([`bus`]).
//!
//! ## Conventions (stated once)
//!
//! - **Time**: every `*_ns` instant is `CLOCK_MONOTONIC` nanoseconds (`gpsdr_units::MonoTime`),
//!   except `utc_ns`, which is Unix time in nanoseconds. Ages and spans are `*_ns` too.
//! - **Header**: every message begins with [`HeaderV1`]: time of validity, receive time,
//!   publish time, sequence number, source.
//! - **Units are in field names**: `_deg`, `_m`, `_mps`, `_mps2`, `_dps`, `_m2`, `_ns`.
//!   `_1sigma` marks a standard deviation.
//! - **Frames and signs**: positions WGS-84 degrees (north, east positive); velocities ENU;
//!   `heading_deg` and `course_deg` clockwise from true north in [0, 360);
//!   `yaw_rate_ccw_dps` counter-clockwise positive seen from above (ISO 8855), so a
//!   clockwise turn has a negative yaw rate; `speed_mps` is signed, negative reversing.
//! - **Validity**: each message has a `valid_mask`; a field is meaningful only with its bit
//!   set. Nothing uses NaN for "unset". [`Default`] is all zeros: nothing valid.
//! - **Enums are `u8` fields** with named constants (e.g. [`pose::motion_class`]): an
//!   out-of-range byte in shared memory must never be undefined behaviour.
//! - **Layouts**: `#[repr(C)]`, explicit `_pad…` fields (always zero), no implicit padding
//!   (zerocopy's `IntoBytes` derive refuses padding at compile time), sizes multiples of 8. Size, alignment and every offset are pinned by `tests/layout.rs`;
//!   iceoryx2 itself compares only the type name, size and alignment. Once a release
//!   publishes a layout, a change to it means a new type name (`gpsdr.Pose.v2`).
//! - **C**: `include/gpsdr.h` is generated from these types ([`c_header::render`]) by
//!   `cargo run -p gpsdr-cli -- c-header > ipc-types/include/gpsdr.h`; a test checks it is
//!   current and compiles it with gcc.

pub mod bus;
pub mod c_header;
pub mod clock;
pub mod gps_fix;
pub mod gyro;
pub mod header;
pub mod layout;
pub mod message;
pub mod pose;
pub mod services;
pub mod shm_guard;
pub mod status;
pub mod waitset_loop;
pub mod wheel;

/// The iceoryx2 this crate is built against, for WaitSets and the like in its users.
pub use iceoryx2;
/// The zerocopy the messages derive from: `IntoBytes::as_bytes` and
/// `FromBytes::read_from_bytes` give and read a message's bytes (see [`Message`]).
pub use zerocopy;

pub use bus::{Bus, BusConfig, TopicPublisher, TopicSubscriber};
pub use gps_fix::GpsFixV1;
pub use gyro::GyroSampleV1;
pub use header::HeaderV1;
pub use message::Message;
pub use pose::PoseV1;
pub use services::{ServiceId, ServiceSpec, Topic};
pub use status::{LearntNoiseV1, SensorCountersV1, StatusV1, StatusV2};
pub use wheel::WheelSampleV1;
