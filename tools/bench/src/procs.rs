//! The child processes of a run: spawned with their output in files, waited for by a
//! line they print, stopped by SIGTERM, killed if the run fails.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

pub struct Proc {
    pub name: String,
    pub child: Child,
    pub stdout: PathBuf,
    pub stderr: PathBuf,
    pub status: Option<ExitStatus>,
}

impl Proc {
    pub fn spawn(name: &str, program: &Path, args: &[String], dir: &Path) -> Result<Proc> {
        let stdout = dir.join(format!("{name}.out"));
        let stderr = dir.join(format!("{name}.err"));
        let mut cmd = Command::new(program);
        // SAFETY: prctl is async-signal-safe; it only marks the child to get SIGKILL when
        // this process dies, so an interrupted benchmark leaves no process behind.
        unsafe {
            use std::os::unix::process::CommandExt;
            cmd.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                Ok(())
            });
        }
        let child = cmd
            .args(args)
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&stdout)?)
            .stderr(std::fs::File::create(&stderr)?)
            .spawn()
            .with_context(|| format!("starting {}", program.display()))?;
        Ok(Proc {
            name: name.to_owned(),
            child,
            stdout,
            stderr,
            status: None,
        })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    fn tail(&self) -> String {
        let err = std::fs::read_to_string(&self.stderr).unwrap_or_default();
        let lines: Vec<&str> = err.lines().collect();
        lines[lines.len().saturating_sub(8)..].join("\n")
    }

    /// Has it exited (reaped)?
    pub fn exited(&mut self) -> Result<bool> {
        if self.status.is_none() {
            self.status = self.child.try_wait()?;
        }
        Ok(self.status.is_some())
    }

    /// Waits for a line starting with `prefix` in its stdout (`in_stderr`: stderr, any
    /// position), polling every 5 ms during set-up; returns the line.
    pub fn wait_line(
        &mut self,
        prefix: &str,
        in_stderr: bool,
        timeout: Duration,
    ) -> Result<String> {
        let start = Instant::now();
        let path = if in_stderr {
            self.stderr.clone()
        } else {
            self.stdout.clone()
        };
        loop {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let found = text.lines().find(|l| {
                if in_stderr {
                    l.contains(prefix)
                } else {
                    l.starts_with(prefix)
                }
            });
            if let Some(l) = found {
                return Ok(l.to_owned());
            }
            if self.exited()? {
                bail!(
                    "{} exited before saying {prefix:?}:\n{}",
                    self.name,
                    self.tail()
                );
            }
            if start.elapsed() > timeout {
                bail!(
                    "{} did not say {prefix:?} within {timeout:?}:\n{}",
                    self.name,
                    self.tail()
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    pub fn terminate(&mut self) -> Result<()> {
        if !self.exited()? {
            // SAFETY: plain kill(2) on our own child's pid, which is not yet reaped.
            unsafe { libc::kill(self.pid() as libc::pid_t, libc::SIGTERM) };
        }
        Ok(())
    }

    /// Waits up to `timeout` for it to exit; then it must have exited with success.
    pub fn wait_ok(&mut self, timeout: Duration) -> Result<()> {
        let start = Instant::now();
        while !self.exited()? {
            if start.elapsed() > timeout {
                bail!(
                    "{} did not exit within {timeout:?}:\n{}",
                    self.name,
                    self.tail()
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        match self.status {
            Some(s) if s.success() => Ok(()),
            Some(s) => bail!("{} failed ({s}):\n{}", self.name, self.tail()),
            None => unreachable!("exited() set the status"),
        }
    }

    pub fn stdout_text(&self) -> String {
        std::fs::read_to_string(&self.stdout).unwrap_or_default()
    }

    pub fn stderr_text(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.status.is_none() && matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
