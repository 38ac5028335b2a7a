//! The pose subscriber: woken by a WaitSet (iceoryx2) or blocking in epoll (Unix socket),
//! it stamps every pose on arrival.
//!
//! Records, per pose: (the gyro sample's publish time, or with `--from-receive` the
//! pose's receive time, a kernel stamp; arrival time, pose seq, gyro seq).

use std::io::Write;
use std::path::Path;
use std::time::Duration;

use anyhow::{Context, Result};
use gpsdr_ipc_types::PoseV1;
use gpsdr_ipc_types::services::FUSION_POSE;
use gpsdr_ipc_types::waitset_loop::wait_and_process_until_signal;
use gpsdr_ipc_types::zerocopy::FromBytes;
use iceoryx2::prelude::*;

use crate::bytes::POSE_BYTES;
use crate::clock::mono_ns;
use crate::records::{self, Record};
use crate::{iox, uds};

fn record(p: &PoseV1, now: i64, from_receive: bool) -> Record {
    [
        if from_receive {
            p.header.t_receive_ns
        } else {
            p.gyro_t_publish_ns
        },
        now,
        p.header.seq as i64,
        p.gyro_seq as i64,
    ]
}

fn ready() -> Result<()> {
    println!("ready");
    std::io::stdout().flush()?;
    Ok(())
}

/// Until the pose publisher leaves (after at least one pose) or SIGTERM.
pub fn run_iox(
    prefix: &str,
    root: &str,
    name: &str,
    capacity: usize,
    out: &Path,
    from_receive: bool,
) -> Result<()> {
    let node = iox::node(name, prefix, root)?;
    let poses = iox::In::<PoseV1>::open(&node, &FUSION_POSE.spec)?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("WaitSet: {e:?}"))?;
    let guard = waitset
        .attach_notification(&poses.listener)
        .map_err(|e| anyhow::anyhow!("attach: {e:?}"))?;
    let mut log: Vec<Record> = Vec::with_capacity(capacity);
    let mut failure = None;
    ready()?;
    let result = wait_and_process_until_signal(&waitset, |id| {
        if !id.has_event_from(&guard) {
            return CallbackProgression::Continue;
        }
        let gone = poses.take_events();
        loop {
            match poses.receive() {
                Ok(Some(p)) => log.push(record(&p, mono_ns(), from_receive)),
                Ok(None) => break,
                Err(e) => {
                    failure = Some(e);
                    return CallbackProgression::Stop;
                }
            }
        }
        if gone && !log.is_empty() {
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    result.map_err(|e| anyhow::anyhow!("WaitSet: {e:?}"))?;
    records::write(out, &log)?;
    println!("done poses={}", log.len());
    Ok(())
}

/// Until the relay closes the connection.
pub fn run_uds(path: &Path, capacity: usize, out: &Path) -> Result<()> {
    let fd = uds::connect(path, Duration::from_secs(20))
        .with_context(|| format!("connecting to {}", path.display()))?;
    uds::send(&fd, b"S")?;
    let mut buf = [0u8; 512];
    // The relay's acknowledgement: from here on every pose reaches this subscriber.
    match uds::recv(&fd, &mut buf, true)? {
        uds::Recv::Packet(1) if buf[0] == b'A' => {}
        _ => anyhow::bail!("the relay did not acknowledge"),
    }
    let mut epoll = uds::Epoll::new()?;
    use std::os::fd::AsRawFd;
    epoll.add(fd.as_raw_fd(), 0)?;
    let mut log: Vec<Record> = Vec::with_capacity(capacity);
    ready()?;
    'outer: loop {
        let _ = epoll.wait()?.count();
        loop {
            match uds::recv(&fd, &mut buf, false)? {
                uds::Recv::Packet(n) => {
                    if n == POSE_BYTES
                        && let Some(p) = PoseV1::read_from_bytes(&buf[..n]).ok()
                    {
                        log.push(record(&p, mono_ns(), false));
                    }
                }
                uds::Recv::Empty => break,
                uds::Recv::Closed => break 'outer,
            }
        }
    }
    records::write(out, &log)?;
    println!("done poses={}", log.len());
    Ok(())
}
