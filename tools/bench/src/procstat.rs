//! A process's CPU time and memory, from /proc.

use std::path::Path;

/// One look at a process.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProcSample {
    /// CPU time of all its threads so far, ns (`/proc/PID/task/*/schedstat`, first field).
    pub cpu_ns: u64,
    /// Peak resident set (VmHWM), KiB.
    pub hwm_kib: u64,
    pub rss_kib: u64,
    pub rss_anon_kib: u64,
    pub rss_file_kib: u64,
    pub rss_shmem_kib: u64,
    pub voluntary_switches: u64,
}

fn field_kib(status: &str, key: &str) -> u64 {
    status
        .lines()
        .find_map(|l| l.strip_prefix(key))
        .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// `None` when the process is gone.
pub fn sample(pid: u32) -> Option<ProcSample> {
    let base = format!("/proc/{pid}");
    let status = std::fs::read_to_string(format!("{base}/status")).ok()?;
    let mut cpu_ns = 0;
    let mut voluntary = 0;
    for t in std::fs::read_dir(Path::new(&base).join("task"))
        .ok()?
        .flatten()
    {
        let p = t.path();
        if let Ok(s) = std::fs::read_to_string(p.join("schedstat")) {
            cpu_ns += s
                .split_whitespace()
                .next()
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or(0);
        }
        if let Ok(s) = std::fs::read_to_string(p.join("status")) {
            voluntary += field_kib(&s, "voluntary_ctxt_switches:");
        }
    }
    Some(ProcSample {
        cpu_ns,
        hwm_kib: field_kib(&status, "VmHWM:"),
        rss_kib: field_kib(&status, "VmRSS:"),
        rss_anon_kib: field_kib(&status, "RssAnon:"),
        rss_file_kib: field_kib(&status, "RssFile:"),
        rss_shmem_kib: field_kib(&status, "RssShmem:"),
        voluntary_switches: voluntary,
    })
}

/// The load average over one minute.
pub fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| {
            let v: Vec<&str> = s.split_whitespace().take(3).collect();
            (v.len() == 3).then(|| v.join(" "))
        })
        .unwrap_or_else(|| "?".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_has_cpu_time_and_memory() {
        let s = sample(std::process::id()).unwrap();
        assert!(s.cpu_ns > 0 && s.hwm_kib > 0 && s.rss_kib > 0, "{s:?}");
        assert!(sample(u32::MAX).is_none());
    }
}
