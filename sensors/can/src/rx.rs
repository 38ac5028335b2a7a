//! Reading raw CAN frames with their kernel receive stamp and the socket's drop counter.
//!
//! socketcan's `read_frame_with_timestamp` gives the stamp but not `SO_RXQ_OVFL`, the
//! kernel's count of frames dropped because the receive buffer was full; this reads both
//! with one `recvmsg`. It works on any datagram fd (a `UnixDatagram` in unit tests),
//! where a missing option just means "not available".

use std::io;
use std::os::fd::RawFd;
use std::time::Duration;

// The generic Linux values (x86, x86_64, arm, aarch64, riscv); not every libc exports them.
const SO_RCVBUFFORCE: libc::c_int = 33;
const SO_TIMESTAMPNS: libc::c_int = 35;
const SCM_TIMESTAMPNS: libc::c_int = SO_TIMESTAMPNS;
const SO_RXQ_OVFL: libc::c_int = 40;

const CAN_EFF_FLAG: u32 = 0x8000_0000;
const CAN_RTR_FLAG: u32 = 0x4000_0000;
const CAN_ERR_FLAG: u32 = 0x2000_0000;
const CAN_EFF_MASK: u32 = 0x1FFF_FFFF;
/// `sizeof(struct can_frame)`.
pub const CAN_MTU: usize = 16;

/// One frame as read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RxFrame {
    /// The identifier, without flags.
    pub id: u32,
    pub extended: bool,
    pub remote: bool,
    pub error: bool,
    pub len: u8,
    pub data: [u8; 8],
    /// Kernel receive time, `CLOCK_REALTIME` nanoseconds, when the socket gives one.
    pub stamp_realtime_ns: Option<i64>,
    /// The socket's cumulative drop counter (`SO_RXQ_OVFL`), when enabled.
    pub drops: Option<u32>,
}

impl RxFrame {
    pub fn data(&self) -> &[u8] {
        &self.data[..usize::from(self.len.min(8))]
    }

    /// The frame as the decoder takes it.
    pub fn as_frame(&self) -> gpsdr_messages::CanFrame<'_> {
        gpsdr_messages::CanFrame {
            id: self.id,
            extended: self.extended,
            remote: self.remote,
            error: self.error,
            data: self.data(),
        }
    }
}

/// What a read gave.
#[derive(Debug, PartialEq, Eq)]
pub enum Rx {
    Frame(RxFrame),
    /// A datagram that is not a classical CAN frame (e.g. CAN FD), of this size.
    Other(usize),
    /// Nothing queued.
    Empty,
}

/// Which socket options took effect.
#[derive(Clone, Copy, Debug, Default)]
pub struct SocketSetup {
    pub timestamps: bool,
    pub drop_counter: bool,
    /// The kernel's receive buffer size after the request (it doubles what is asked).
    pub rcvbuf_bytes: Option<u32>,
}

fn setsockopt_int(fd: RawFd, level: libc::c_int, name: libc::c_int, value: libc::c_int) -> bool {
    // SAFETY: `value` lives across the call and its size is passed; fd validity is the
    // caller's (a bad fd just gives EBADF).
    unsafe {
        libc::setsockopt(
            fd,
            level,
            name,
            (&value as *const libc::c_int).cast(),
            size_of::<libc::c_int>() as libc::socklen_t,
        ) == 0
    }
}

fn getsockopt_int(fd: RawFd, level: libc::c_int, name: libc::c_int) -> Option<libc::c_int> {
    let mut value: libc::c_int = 0;
    let mut len = size_of::<libc::c_int>() as libc::socklen_t;
    // SAFETY: value and len are valid for writes of the sizes given.
    let rc = unsafe {
        libc::getsockopt(
            fd,
            level,
            name,
            (&mut value as *mut libc::c_int).cast(),
            &mut len,
        )
    };
    (rc == 0).then_some(value)
}

/// Turns on receive stamps and the drop counter, and asks for `rcvbuf` bytes of buffer
/// (SO_RCVBUFFORCE, which needs CAP_NET_ADMIN, else SO_RCVBUF, capped by rmem_max).
pub fn setup(fd: RawFd, rcvbuf: u32) -> SocketSetup {
    let want = libc::c_int::try_from(rcvbuf).unwrap_or(libc::c_int::MAX);
    if !setsockopt_int(fd, libc::SOL_SOCKET, SO_RCVBUFFORCE, want) {
        setsockopt_int(fd, libc::SOL_SOCKET, libc::SO_RCVBUF, want);
    }
    SocketSetup {
        timestamps: setsockopt_int(fd, libc::SOL_SOCKET, SO_TIMESTAMPNS, 1),
        drop_counter: setsockopt_int(fd, libc::SOL_SOCKET, SO_RXQ_OVFL, 1),
        rcvbuf_bytes: getsockopt_int(fd, libc::SOL_SOCKET, libc::SO_RCVBUF)
            .and_then(|v| u32::try_from(v).ok()),
    }
}

/// Waits until `fd` is readable or `timeout` passes; `Ok(false)` on timeout or signal.
pub fn wait_readable(fd: RawFd, timeout: Duration) -> io::Result<bool> {
    let mut p = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let ms = libc::c_int::try_from(timeout.as_millis()).unwrap_or(libc::c_int::MAX);
    // SAFETY: one valid pollfd.
    let rc = unsafe { libc::poll(&mut p, 1, ms) };
    if rc < 0 {
        let e = io::Error::last_os_error();
        return if e.kind() == io::ErrorKind::Interrupted {
            Ok(false)
        } else {
            Err(e)
        };
    }
    if rc > 0 && p.revents & (libc::POLLERR | libc::POLLHUP | libc::POLLNVAL) != 0 {
        // Let the read report what it is (ENETDOWN, ...); a POLLERR may come with data.
        return Ok(true);
    }
    Ok(rc > 0)
}

/// Reads one queued datagram without blocking.
pub fn recv(fd: RawFd) -> io::Result<Rx> {
    let mut frame = [0u8; 72];
    // u64 for cmsghdr alignment; room for a timespec and a u32 with their headers.
    let mut control = [0u64; 16];
    let mut iov = libc::iovec {
        iov_base: frame.as_mut_ptr().cast(),
        iov_len: frame.len(),
    };
    // SAFETY: msghdr is plain data; zeroed is a valid empty header.
    let mut msg: libc::msghdr = unsafe { std::mem::zeroed() };
    msg.msg_iov = &mut iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.as_mut_ptr().cast();
    msg.msg_controllen = size_of_val(&control) as _;
    // SAFETY: msg points at buffers that outlive the call, with their true lengths.
    let n = unsafe { libc::recvmsg(fd, &mut msg, libc::MSG_DONTWAIT) };
    if n < 0 {
        let e = io::Error::last_os_error();
        return match e.kind() {
            io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted => Ok(Rx::Empty),
            _ => Err(e),
        };
    }
    let n = n as usize;
    let mut stamp = None;
    let mut drops = None;
    // SAFETY: the CMSG_* walk stays within msg_controllen, as the kernel filled it.
    unsafe {
        let mut c = libc::CMSG_FIRSTHDR(&msg);
        while !c.is_null() {
            let h = &*c;
            let data = libc::CMSG_DATA(c);
            if h.cmsg_level == libc::SOL_SOCKET && h.cmsg_type == SCM_TIMESTAMPNS {
                let ts: libc::timespec = std::ptr::read_unaligned(data.cast());
                stamp = Some(ts.tv_sec * 1_000_000_000 + ts.tv_nsec);
            } else if h.cmsg_level == libc::SOL_SOCKET && h.cmsg_type == SO_RXQ_OVFL {
                drops = Some(std::ptr::read_unaligned(data.cast::<u32>()));
            }
            c = libc::CMSG_NXTHDR(&msg, c);
        }
    }
    if n != CAN_MTU {
        return Ok(Rx::Other(n));
    }
    let word = u32::from_ne_bytes([frame[0], frame[1], frame[2], frame[3]]);
    let extended = word & CAN_EFF_FLAG != 0;
    let mut data = [0u8; 8];
    data.copy_from_slice(&frame[8..16]);
    Ok(Rx::Frame(RxFrame {
        id: if extended {
            word & CAN_EFF_MASK
        } else {
            word & 0x7FF
        },
        extended,
        remote: word & CAN_RTR_FLAG != 0,
        error: word & CAN_ERR_FLAG != 0,
        len: frame[4].min(8),
        data,
        stamp_realtime_ns: stamp,
        drops,
    }))
}

/// A classical CAN frame as the kernel lays it out (for tests writing to a datagram socket).
pub fn encode_frame(id: u32, extended: bool, data: &[u8]) -> [u8; CAN_MTU] {
    let mut f = [0u8; CAN_MTU];
    let word = if extended { id | CAN_EFF_FLAG } else { id };
    f[..4].copy_from_slice(&word.to_ne_bytes());
    let len = data.len().min(8);
    f[4] = len as u8;
    f[8..8 + len].copy_from_slice(&data[..len]);
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::fd::AsRawFd;
    use std::os::unix::net::UnixDatagram;

    #[test]
    fn frames_stamps_and_odd_datagrams_from_a_datagram_socket() {
        let (a, b) = UnixDatagram::pair().unwrap();
        let s = setup(b.as_raw_fd(), 65536);
        assert!(s.timestamps, "SO_TIMESTAMPNS works on unix sockets");
        assert_eq!(recv(b.as_raw_fd()).unwrap(), Rx::Empty);
        assert!(!wait_readable(b.as_raw_fd(), Duration::from_millis(10)).unwrap());
        a.send(&encode_frame(0x0AA, false, &[1, 2, 3])).unwrap();
        a.send(&encode_frame(0x18FEF100, true, &[9; 8])).unwrap();
        a.send(&[0u8; 72]).unwrap();
        assert!(wait_readable(b.as_raw_fd(), Duration::from_millis(100)).unwrap());
        let Rx::Frame(f) = recv(b.as_raw_fd()).unwrap() else {
            panic!("not a frame")
        };
        assert_eq!(
            (f.id, f.extended, f.remote, f.data()),
            (0xAA, false, false, &[1, 2, 3][..])
        );
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as i64;
        let age = now - f.stamp_realtime_ns.expect("a stamp");
        assert!((0..5_000_000_000).contains(&age), "age {age}");
        let Rx::Frame(f) = recv(b.as_raw_fd()).unwrap() else {
            panic!("not a frame")
        };
        assert_eq!((f.id, f.extended, f.len), (0x18FEF100, true, 8));
        assert_eq!(recv(b.as_raw_fd()).unwrap(), Rx::Other(72));
        assert_eq!(recv(b.as_raw_fd()).unwrap(), Rx::Empty);
    }
}
