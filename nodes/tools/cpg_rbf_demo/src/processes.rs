//! The node executables as child processes: started with their `config/<node>.yaml` and
//! `--ros-args`, output to `<logs>/<node>.log`, stopped with SIGTERM (as the launch scripts
//! and `ros2 launch` stop nodes) and checked to exit with status 0.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// How a node ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ended {
    /// It exited by itself after SIGTERM with this status.
    Exited(Option<i32>),
    /// It did not stop within the grace period and was killed.
    Killed,
    /// It had already exited before it was asked to stop.
    ExitedEarly(Option<i32>),
}

impl Ended {
    /// Stopped on request with status 0.
    pub fn is_clean(&self) -> bool {
        *self == Ended::Exited(Some(0))
    }
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ended::Exited(Some(0)) => write!(f, "stopped cleanly (exit 0)"),
            Ended::Exited(c) => write!(f, "exited with {c:?} after SIGTERM"),
            Ended::Killed => write!(f, "did not stop within the grace period: killed"),
            Ended::ExitedEarly(c) => write!(f, "had exited before the end ({c:?})"),
        }
    }
}

#[derive(Debug)]
struct Proc {
    name: String,
    child: Child,
    log: PathBuf,
    started: Instant,
}

/// CPU time (user + system, s) of process `pid` so far, from `/proc/<pid>/stat`.
pub fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The fields after the command name (which may hold spaces), from field 3 on.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (utime, stime): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    // /proc counts in USER_HZ, which Linux fixes at 100 for user space.
    Some((utime + stime) / 100.0)
}

/// How a node ended and what it used.
#[derive(Debug, Clone, PartialEq)]
pub struct Stopped {
    /// The node.
    pub name: String,
    /// How it ended.
    pub ended: Ended,
    /// CPU seconds it used (user + system), if known.
    pub cpu_s: Option<f64>,
    /// Wall seconds it ran.
    pub wall_s: f64,
}

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.name, self.ended)?;
        if let Some(cpu) = self.cpu_s {
            write!(
                f,
                "; CPU {cpu:.1} s in {:.0} s ({:.1} % of one core)",
                self.wall_s,
                100.0 * cpu / self.wall_s.max(1e-9)
            )?;
        }
        Ok(())
    }
}

/// The node processes of one run.
#[derive(Debug)]
pub struct Nodes {
    bin_dir: PathBuf,
    repo: PathBuf,
    logs: PathBuf,
    procs: Vec<Proc>,
}

/// The last `n` lines of a file.
pub fn tail(path: &Path, n: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

impl Nodes {
    /// Node executables from `bin_dir`, run in `repo` (for `config/`), logs into `logs`.
    pub fn new(bin_dir: &Path, repo: &Path, logs: &Path) -> Nodes {
        Nodes {
            bin_dir: bin_dir.to_path_buf(),
            repo: repo.to_path_buf(),
            logs: logs.to_path_buf(),
            procs: Vec::new(),
        }
    }

    /// The executable of `name`, which must exist.
    pub fn exe(&self, name: &str) -> anyhow::Result<PathBuf> {
        let exe = self.bin_dir.join(name);
        anyhow::ensure!(
            exe.is_file(),
            "{} not found: build the nodes first (cargo build --release --bins; \
             launch_scripts/demo.sh does)",
            exe.display()
        );
        Ok(exe)
    }

    /// Starts `name --ros-args [--params-file config/<name>.yaml] <args>`.
    pub fn start(&mut self, name: &str, args: &[String]) -> anyhow::Result<()> {
        let exe = self.exe(name)?;
        let log = self.logs.join(format!("{name}.log"));
        let out =
            std::fs::File::create(&log).map_err(|e| anyhow::anyhow!("{}: {e}", log.display()))?;
        let err = out.try_clone()?;
        let mut cmd = Command::new(&exe);
        cmd.arg("--ros-args");
        let params = self.repo.join("config").join(format!("{name}.yaml"));
        if params.is_file() {
            cmd.arg("--params-file").arg(&params);
        }
        cmd.args(args)
            .current_dir(&self.repo)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err);
        if std::env::var_os("RUST_LOG").is_none() {
            cmd.env("RUST_LOG", "info");
        }
        let child = cmd
            .spawn()
            .map_err(|e| anyhow::anyhow!("starting {}: {e}", exe.display()))?;
        self.procs.push(Proc {
            name: name.to_string(),
            child,
            log,
            started: Instant::now(),
        });
        Ok(())
    }

    /// Names of the nodes started.
    pub fn names(&self) -> Vec<String> {
        self.procs.iter().map(|p| p.name.clone()).collect()
    }

    /// `Err` naming the first node that has exited, with the end of its log.
    pub fn check_running(&mut self) -> anyhow::Result<()> {
        for p in &mut self.procs {
            if let Some(status) = p.child.try_wait()? {
                anyhow::bail!(
                    "{} exited ({status}); the end of {}:\n{}",
                    p.name,
                    p.log.display(),
                    tail(&p.log, 15)
                );
            }
        }
        Ok(())
    }

    /// Stops the nodes in `order` (the others after them), each with SIGTERM and up to
    /// `grace` to exit, then SIGKILL.
    pub fn stop(&mut self, order: &[&str], grace: Duration) -> Vec<Stopped> {
        let mut procs = std::mem::take(&mut self.procs);
        procs.sort_by_key(|p| {
            order
                .iter()
                .position(|n| *n == p.name)
                .unwrap_or(usize::MAX)
        });
        procs
            .into_iter()
            .map(|mut p| {
                let cpu_s = cpu_seconds(p.child.id());
                let wall_s = p.started.elapsed().as_secs_f64();
                let ended = stop_one(&mut p.child, grace);
                Stopped {
                    name: p.name,
                    ended,
                    cpu_s,
                    wall_s,
                }
            })
            .collect()
    }
}

fn stop_one(child: &mut Child, grace: Duration) -> Ended {
    if let Ok(Some(status)) = child.try_wait() {
        return Ended::ExitedEarly(status.code());
    }
    let pid = Pid::from_raw(child.id() as i32);
    let _ = kill(pid, Signal::SIGTERM);
    let t0 = Instant::now();
    while t0.elapsed() < grace {
        if let Ok(Some(status)) = child.try_wait() {
            return Ended::Exited(code(status));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    Ended::Killed
}

fn code(status: ExitStatus) -> Option<i32> {
    status.code()
}

impl Drop for Nodes {
    fn drop(&mut self) {
        for p in &mut self.procs {
            let _ = p.child.kill();
            let _ = p.child.wait();
        }
    }
}
