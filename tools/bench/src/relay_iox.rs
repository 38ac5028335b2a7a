//! The bare iceoryx2 relay, the floor: the sensor services in, one pose-sized message out
//! per gyro sample (carrying the gyro's seq and publish time, nothing computed), woken by
//! a WaitSet as `gpsdrd` is. iceoryx2 only; no gpsdr code runs here.

use std::io::Write;

use anyhow::{Result, anyhow};
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL, FUSION_POSE, GPS_FIX};
use gpsdr_ipc_types::waitset_loop::wait_and_process_until_signal;
use gpsdr_ipc_types::{GpsFixV1, GyroSampleV1, PoseV1, WheelSampleV1};
use iceoryx2::prelude::*;

use crate::clock::mono_ns;
use crate::iox;

/// A pose that says only which gyro sample it answers.
pub fn echo(g: &GyroSampleV1, seq: u64) -> PoseV1 {
    let mut p = PoseV1::default();
    p.header.t_valid_ns = g.header.t_valid_ns;
    p.header.t_receive_ns = g.header.t_receive_ns;
    p.header.seq = seq;
    p.gyro_seq = g.header.seq;
    p.gyro_t_publish_ns = g.header.t_publish_ns;
    p.header.t_publish_ns = mono_ns();
    p
}

/// Until the gyro publisher leaves, or SIGTERM.
pub fn run(prefix: &str, root: &str) -> Result<()> {
    let node = iox::node("bench-relay", prefix, root)?;
    let gyro = iox::In::<GyroSampleV1>::open(&node, &CAN_GYRO.spec)?;
    let wheel = iox::In::<WheelSampleV1>::open(&node, &CAN_WHEEL.spec)?;
    let gps = iox::In::<GpsFixV1>::open(&node, &GPS_FIX.spec)?;
    let poses = iox::Out::<PoseV1>::open(&node, &FUSION_POSE.spec)?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| anyhow!("WaitSet: {e:?}"))?;
    let attach = |l| {
        waitset
            .attach_notification(l)
            .map_err(|e| anyhow!("attach: {e:?}"))
    };
    let g_gyro = attach(&gyro.listener)?;
    let g_wheel = attach(&wheel.listener)?;
    let g_gps = attach(&gps.listener)?;
    let mut seq = 0u64;
    let mut failure = None;
    println!("ready");
    std::io::stdout().flush()?;
    let result = wait_and_process_until_signal(&waitset, |id| {
        let mut gone = false;
        if id.has_event_from(&g_wheel) {
            wheel.take_events();
        }
        if id.has_event_from(&g_gps) {
            gps.take_events();
        }
        if id.has_event_from(&g_gyro) {
            gone = gyro.take_events();
        }
        let step = || -> Result<()> {
            while wheel.receive()?.is_some() {}
            while gps.receive()?.is_some() {}
            Ok(())
        };
        if let Err(e) = step() {
            failure = Some(e);
            return CallbackProgression::Stop;
        }
        loop {
            match gyro.receive() {
                Ok(Some(g)) => {
                    if let Err(e) = poses.send(echo(&g, seq)) {
                        failure = Some(e);
                        return CallbackProgression::Stop;
                    }
                    seq += 1;
                }
                Ok(None) => break,
                Err(e) => {
                    failure = Some(e);
                    return CallbackProgression::Stop;
                }
            }
        }
        if gone && seq > 0 {
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    result.map_err(|e| anyhow!("WaitSet: {e:?}"))?;
    println!("done poses={seq}");
    Ok(())
}
