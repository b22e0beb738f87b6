//! A single-node Slurm cluster on localhost, for the cluster tests (`crates/cli/tests/slurm.rs`)
//! and for trying `generalist study slurm` on one machine.
//!
//! Everything lives in one directory (`cargo xtask` uses `target/slurm-cluster/`):
//! `slurm.conf` (from the template `slurm.conf.in`), the controller's state, slurmd's spool,
//! the logs, the pid files, and — when no munged answers already — our munged's key, log and
//! pid file. Start order: munged (on munge's standard socket, which configless slurmd needs to
//! fetch its configuration), slurmctld, slurmd (configless); no accounting, so follow jobs with
//! `squeue` and `scontrol show job`, not `sacct`. Stopping stops exactly the daemons started
//! here, by their pid files (a pid file naming another process is ignored), after cancelling
//! the cluster's jobs.
//!
//! The client commands find the cluster through `SLURM_CONF` ([`Cluster::conf`]). The
//! daemons run as root, and Debian's `slurmctld slurmd slurm-client munge` must be installed
//! (`cargo xtask slurm up` installs them).
use std::fmt;
use std::fs;
use std::io;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::time::{Duration, Instant};

/// The munge socket configless slurmd authenticates its configuration request through.
pub const MUNGE_SOCKET: &str = "/run/munge/munge.socket.2";

/// The configuration template: `@DIR@`, `@CTLD_PORT@`, `@SLURMD_PORT@` and `@NODE@` are
/// filled in by [`config`].
const TEMPLATE: &str = include_str!("slurm.conf.in");

/// What went wrong starting, stopping or asking about the cluster.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The daemons need root.
    #[error("the test cluster's daemons run as root: run this as root")]
    NotRoot,
    /// `slurm.conf` cannot name the directory.
    #[error(
        "{} holds white space or is not UTF-8: slurm.conf cannot name it; use a directory \
         without spaces (for `cargo xtask`: a CARGO_TARGET_DIR without spaces)",
        dir.display()
    )]
    BadDir {
        /// The cluster's directory.
        dir: PathBuf,
    },
    /// A file or directory of the cluster could not be made, written or removed.
    #[error("cannot {what} {}", path.display())]
    Io {
        /// What was tried (`create`, `clear`, `write`).
        what: &'static str,
        /// Where.
        path: PathBuf,
        /// Why.
        #[source]
        source: io::Error,
    },
    /// A program could not be started at all.
    #[error(
        "cannot start {command} (Debian: `apt-get install slurmctld slurmd slurm-client munge`, \
         or `cargo xtask slurm up` as root, which installs them)"
    )]
    Spawn {
        /// The command line.
        command: String,
        /// Why.
        #[source]
        source: io::Error,
    },
    /// A program ran and failed.
    #[error("{command} failed ({status}): {stderr}")]
    Failed {
        /// The command line.
        command: String,
        /// Its exit status.
        status: ExitStatus,
        /// What it wrote on stderr.
        stderr: String,
    },
    /// Something did not happen in time.
    #[error("waited {secs} s for {what}")]
    Timeout {
        /// What was waited for.
        what: String,
        /// How long.
        secs: u64,
    },
    /// `slurmd -C` did not describe the node.
    #[error("slurmd -C printed no CPUs= line: {line:?}")]
    NodeLine {
        /// Its first line.
        line: String,
    },
    /// No free TCP port for a daemon.
    #[error("cannot find a free port")]
    Port(#[source] io::Error),
    /// A daemon ignored TERM and KILL.
    #[error("{name} (pid {pid}) does not stop")]
    NotStopping {
        /// The daemon.
        name: &'static str,
        /// Its pid.
        pid: u32,
    },
    /// Several daemons did not stop.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "))]
    Stop(Vec<Error>),
    /// Starting failed; the daemons started were stopped again.
    #[error("the test cluster did not come up{logs}")]
    NotUp {
        /// The last lines of each daemon's log.
        logs: String,
        /// What failed.
        #[source]
        cause: Box<Error>,
    },
}

/// A daemon of the cluster: its process name and pid file.
struct Daemon {
    name: &'static str,
    pid_file: PathBuf,
}

/// The daemons of the cluster in `dir` in the order they stop: slurmd, slurmctld, our munged.
fn daemons(dir: &Path) -> [Daemon; 3] {
    [
        Daemon {
            name: "slurmd",
            pid_file: dir.join("slurmd.pid"),
        },
        Daemon {
            name: "slurmctld",
            pid_file: dir.join("slurmctld.pid"),
        },
        Daemon {
            name: "munged",
            pid_file: dir.join("munge").join("munged.pid"),
        },
    ]
}

/// The configuration file of the cluster in `dir`, what `SLURM_CONF` must name.
pub fn conf(dir: &Path) -> PathBuf {
    dir.join("slurm.conf")
}

/// A running cluster. Dropping it stops it (ignoring errors); [`Cluster::stop`] stops it and
/// says how that went, [`Cluster::keep_running`] leaves it running for [`stop`] to end later.
#[derive(Debug)]
pub struct Cluster {
    dir: PathBuf,
    startup: Startup,
    armed: bool,
}

/// How [`Cluster::start`] went.
#[derive(Debug, Clone)]
pub struct Startup {
    /// The cluster in that directory was up and its node idle: nothing was started.
    pub already_up: bool,
    /// The daemons that ran without the rest of the cluster, stopped before the start.
    pub restarted: Vec<&'static str>,
    /// Whether a munged was started here (else one answered on [`MUNGE_SOCKET`] already).
    pub own_munge: bool,
    /// From the call until the node was idle.
    pub took: Duration,
    conf: PathBuf,
}

impl fmt::Display for Startup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.already_up {
            return write!(f, "the cluster is up already");
        }
        if !self.restarted.is_empty() {
            let parts = self.restarted.join(", ");
            writeln!(f, "a part of the cluster ran ({parts}): restarted it")?;
        }
        if !self.own_munge {
            writeln!(f, "munged answered on {MUNGE_SOCKET} already: used it")?;
        }
        let secs = self.took.as_secs_f64();
        writeln!(f, "single-node Slurm up in {secs:.1} s; use it with")?;
        write!(f, "export SLURM_CONF={}", self.conf.display())
    }
}

impl Cluster {
    /// Start a single-node cluster in `dir` (created when missing) and wait until its node is
    /// idle. A cluster already up there is used as it is; a part of one is stopped first.
    ///
    /// # Errors
    /// A directory `slurm.conf` cannot name, not root, or a daemon that does not start (then
    /// [`Error::NotUp`] with the logs' last lines, and whatever was started is stopped).
    pub fn start(dir: impl Into<PathBuf>) -> Result<Cluster, Error> {
        let t0 = Instant::now();
        let dir = dir.into();
        if dir.to_str().is_none_or(|s| s.contains(char::is_whitespace)) {
            return Err(Error::BadDir { dir });
        }
        if !is_root() {
            return Err(Error::NotRoot);
        }
        let running: Vec<&'static str> = daemons(&dir)
            .iter()
            .filter(|d| pid_of(d).is_some())
            .map(|d| d.name)
            .collect();
        let mut startup = Startup {
            already_up: false,
            restarted: Vec::new(),
            own_munge: pid_of(&daemons(&dir)[2]).is_some(),
            took: Duration::ZERO,
            conf: conf(&dir),
        };
        let ours = |n: &str| running.contains(&n);
        if ours("slurmd") && ours("slurmctld") && node_state(&dir).as_deref() == Some("idle") {
            startup.already_up = true;
        } else {
            if !running.is_empty() {
                stop(&dir)?;
                startup.restarted = running;
            }
            match launch(&dir) {
                Ok(own_munge) => startup.own_munge = own_munge,
                Err(e) => {
                    let logs = log_tails(&dir);
                    let _ = stop(&dir);
                    return Err(Error::NotUp {
                        logs,
                        cause: Box::new(e),
                    });
                }
            }
        }
        startup.took = t0.elapsed();
        Ok(Cluster {
            dir,
            startup,
            armed: true,
        })
    }

    /// The configuration the client commands need (`SLURM_CONF`).
    pub fn conf(&self) -> PathBuf {
        conf(&self.dir)
    }

    /// How the start went.
    pub fn startup(&self) -> &Startup {
        &self.startup
    }

    /// Cancel the cluster's jobs and stop its daemons.
    ///
    /// # Errors
    /// A daemon that does not stop.
    pub fn stop(mut self) -> Result<Stopped, Error> {
        self.armed = false;
        stop(&self.dir)
    }

    /// Leave the cluster running when this handle goes (for [`stop`] to end it later).
    pub fn keep_running(mut self) {
        self.armed = false;
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.armed {
            let _ = stop(&self.dir);
        }
    }
}

/// Start munged (unless one answers), slurmctld and slurmd in `dir`; whether munged is ours.
fn launch(dir: &Path) -> Result<bool, Error> {
    // A clean start: no jobs, node state or logs from an earlier cluster.
    for sub in ["state", "spool"] {
        let p = dir.join(sub);
        if p.exists() {
            fs::remove_dir_all(&p).map_err(io_err("clear", &p))?;
        }
        fs::create_dir_all(&p).map_err(io_err("create", &p))?;
    }
    for log in ["slurmctld.log", "slurmd.log"] {
        let _ = fs::remove_file(dir.join(log));
    }
    let own_munge = start_munge(dir)?;
    let (ctld_port, slurmd_port) = free_ports()?;
    let text = config(dir, ctld_port, slurmd_port, &node_line()?);
    fs::write(conf(dir), text).map_err(io_err("write", &conf(dir)))?;
    spawn_daemon(
        Command::new("slurmctld")
            .arg("-c")
            .arg("-f")
            .arg(conf(dir))
            .env_remove("SLURM_CONF"),
    )?;
    wait_for("slurmctld to answer", Duration::from_secs(30), || {
        client(dir, "scontrol")
            .arg("ping")
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("is UP"))
    })?;
    spawn_daemon(
        Command::new("slurmd")
            .args(["-N", "localhost", "--conf-server"])
            .arg(format!("localhost:{ctld_port}"))
            .env_remove("SLURM_CONF"),
    )?;
    wait_for("the node to be idle", Duration::from_secs(60), || {
        node_state(dir).as_deref() == Some("idle")
    })?;
    Ok(own_munge)
}

/// Use the munged that answers on munge's socket (`false`), or start ours (`true`).
fn start_munge(dir: &Path) -> Result<bool, Error> {
    if munge_answers() {
        return Ok(false);
    }
    let dir = dir.join("munge");
    fs::create_dir_all(&dir).map_err(io_err("create", &dir))?;
    let key = dir.join("munge.key");
    if !key.is_file() {
        spawn_daemon(
            Command::new("mungekey")
                .arg("--create")
                .arg(format!("--keyfile={}", key.display())),
        )?;
    }
    if let Some(run_dir) = Path::new(MUNGE_SOCKET).parent() {
        fs::create_dir_all(run_dir).map_err(io_err("create", run_dir))?;
    }
    spawn_daemon(
        Command::new("munged")
            .arg(format!("--socket={MUNGE_SOCKET}"))
            .arg(format!("--key-file={}", key.display()))
            .arg(format!("--log-file={}", dir.join("munged.log").display()))
            .arg(format!("--pid-file={}", dir.join("munged.pid").display()))
            .arg(format!("--seed-file={}", dir.join("munged.seed").display())),
    )?;
    wait_for("munged to answer", Duration::from_secs(10), munge_answers)?;
    Ok(true)
}

/// `slurm.conf` of the cluster in `dir`: the template with the ports and the node line.
fn config(dir: &Path, ctld_port: u16, slurmd_port: u16, node: &str) -> String {
    TEMPLATE
        .replace("@DIR@", &dir.display().to_string())
        .replace("@CTLD_PORT@", &ctld_port.to_string())
        .replace("@SLURMD_PORT@", &slurmd_port.to_string())
        .replace("@NODE@", node)
}

/// What [`stop`] did.
#[derive(Debug, Clone, Default)]
pub struct Stopped {
    /// The daemons stopped, with their pids, in the order they stopped.
    pub daemons: Vec<(&'static str, u32)>,
    /// The jobs cancelled.
    pub cancelled: Vec<String>,
    /// Of those, the ones still ending when the daemons were stopped.
    pub still_ending: Vec<String>,
}

impl fmt::Display for Stopped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.daemons.is_empty() {
            return write!(f, "no daemon of the test cluster runs");
        }
        let mut lines = Vec::new();
        if !self.cancelled.is_empty() {
            lines.push(format!("cancelled jobs {}", self.cancelled.join(" ")));
        }
        if !self.still_ending.is_empty() {
            let jobs = self.still_ending.join(" ");
            lines.push(format!("warning: jobs {jobs} were still ending"));
        }
        for (name, pid) in &self.daemons {
            lines.push(format!("stopped {name} (pid {pid})"));
        }
        write!(f, "{}", lines.join("\n"))
    }
}

/// Cancel the jobs of the cluster in `dir` and stop the daemons started there (by their pid
/// files; a pid file naming no such daemon is removed, its process left alone).
///
/// # Errors
/// A daemon that ignores TERM and KILL.
pub fn stop(dir: &Path) -> Result<Stopped, Error> {
    let daemons = daemons(dir);
    let mut done = Stopped::default();
    if pid_of(&daemons[1]).is_some() {
        (done.cancelled, done.still_ending) = cancel_jobs(dir, pid_of(&daemons[0]).is_some());
    }
    let mut failed = Vec::new();
    for d in &daemons {
        match pid_of(d) {
            Some(pid) => match end(d, pid) {
                Ok(()) => done.daemons.push((d.name, pid)),
                Err(e) => failed.push(e),
            },
            None => {
                let _ = fs::remove_file(&d.pid_file);
            }
        }
    }
    match failed.len() {
        0 => Ok(done),
        1 => Err(failed.remove(0)),
        _ => Err(Error::Stop(failed)),
    }
}

/// Cancel every job of the cluster; with a slurmd to end them, wait until they are gone.
/// Returns the jobs cancelled and those still ending.
fn cancel_jobs(dir: &Path, slurmd: bool) -> (Vec<String>, Vec<String>) {
    let jobs = || -> Vec<String> {
        let out = client(dir, "squeue").args(["-h", "-o", "%A"]).output();
        let mut ids: Vec<String> = out
            .map(|o| {
                let text = String::from_utf8_lossy(&o.stdout);
                text.split_whitespace().map(str::to_string).collect()
            })
            .unwrap_or_default();
        ids.sort();
        ids.dedup();
        ids
    };
    let left = jobs();
    if left.is_empty() {
        return (left, Vec::new());
    }
    let _ = client(dir, "scancel").args(&left).status();
    let ended = || jobs().is_empty();
    if slurmd && wait_for("the jobs to end", Duration::from_secs(60), ended).is_err() {
        return (left, jobs());
    }
    (left, Vec::new())
}

/// A daemon's state, as [`status`] finds it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DaemonState {
    /// Started here and running, with its pid.
    Running(u32),
    /// munged only: not started here, but one answers on [`MUNGE_SOCKET`].
    Answering,
    /// Not running.
    Stopped,
}

/// Which daemons of a cluster run, and when its controller does, the node and the queue.
#[derive(Debug, Clone)]
pub struct Status {
    /// slurmd, slurmctld and munged.
    pub daemons: Vec<(&'static str, DaemonState)>,
    /// `sinfo -N -l` and `squeue` when slurmctld runs.
    pub tables: Option<String>,
    conf: PathBuf,
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (name, state) in &self.daemons {
            match state {
                DaemonState::Running(pid) => writeln!(f, "{name:<10} running, pid {pid}")?,
                DaemonState::Answering => {
                    writeln!(f, "{name:<10} the one on {MUNGE_SOCKET} (not started here)")?
                }
                DaemonState::Stopped => writeln!(f, "{name:<10} not running")?,
            }
        }
        match &self.tables {
            None => write!(
                f,
                "the test cluster is down (`cargo xtask slurm up` starts it)"
            ),
            Some(t) => write!(
                f,
                "export SLURM_CONF={}\n{}",
                self.conf.display(),
                t.trim_end()
            ),
        }
    }
}

/// The state of the cluster in `dir`.
///
/// # Errors
/// `sinfo` or `squeue` cannot be started while slurmctld runs.
pub fn status(dir: &Path) -> Result<Status, Error> {
    let daemons: Vec<(&'static str, DaemonState)> = daemons(dir)
        .iter()
        .map(|d| match pid_of(d) {
            Some(pid) => (d.name, DaemonState::Running(pid)),
            None if d.name == "munged" && munge_answers() => (d.name, DaemonState::Answering),
            None => (d.name, DaemonState::Stopped),
        })
        .collect();
    let mut tables = None;
    if matches!(daemons[1].1, DaemonState::Running(_)) {
        let mut text = String::new();
        for (prog, args) in [("sinfo", &["-N", "-l"][..]), ("squeue", &[][..])] {
            let mut cmd = client(dir, prog);
            let out = cmd.args(args).output().map_err(|source| Error::Spawn {
                command: format!("{cmd:?}"),
                source,
            })?;
            text.push_str(&String::from_utf8_lossy(&out.stdout));
        }
        tables = Some(text);
    }
    Ok(Status {
        daemons,
        tables,
        conf: conf(dir),
    })
}

/// A client command (`sinfo`, `squeue`, …) pointed at the cluster in `dir`.
fn client(dir: &Path, program: &str) -> Command {
    let mut c = Command::new(program);
    c.env("SLURM_CONF", conf(dir));
    c
}

/// The node's state as `sinfo` reports it (`idle`, `mixed`, `down*`, …).
fn node_state(dir: &Path) -> Option<String> {
    let out = client(dir, "sinfo")
        .args(["-h", "-N", "-o", "%T"])
        .output()
        .ok()?;
    let s = String::from_utf8_lossy(&out.stdout).trim().to_string();
    (out.status.success() && !s.is_empty()).then_some(s)
}

/// The last lines of each daemon's log, for an error message.
fn log_tails(dir: &Path) -> String {
    let mut s = String::new();
    for log in [
        dir.join("slurmctld.log"),
        dir.join("slurmd.log"),
        dir.join("munge").join("munged.log"),
    ] {
        if let Ok(text) = fs::read_to_string(&log) {
            let lines: Vec<&str> = text.lines().collect();
            s.push_str(&format!("\n--- {} (last lines):\n", log.display()));
            s.push_str(&lines[lines.len().saturating_sub(8)..].join("\n"));
        }
    }
    s
}

/// Whether the effective user is root (`/proc/self/status`'s `Uid:` line).
fn is_root() -> bool {
    let status = fs::read_to_string("/proc/self/status").unwrap_or_default();
    let uid = status.lines().find_map(|l| l.strip_prefix("Uid:"));
    uid.and_then(|u| u.split_whitespace().nth(1)) == Some("0")
}

/// Whether a munged answers on munge's standard socket.
fn munge_answers() -> bool {
    Command::new("munge")
        .args(["-n", "-S", MUNGE_SOCKET])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The node's CPUs, topology and memory as `slurmd -C` finds them, without its name.
fn node_line() -> Result<String, Error> {
    let mut cmd = Command::new("slurmd");
    let out = cmd.arg("-C").output().map_err(|source| Error::Spawn {
        command: format!("{cmd:?}"),
        source,
    })?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().next().unwrap_or("");
    match node_fields(line) {
        Some(fields) if out.status.success() => Ok(fields),
        _ => Err(Error::NodeLine { line: line.into() }),
    }
}

/// `slurmd -C`'s first line without its `NodeName=`, if it names the CPUs.
fn node_fields(line: &str) -> Option<String> {
    let fields: Vec<&str> = line
        .split_whitespace()
        .filter(|f| !f.starts_with("NodeName="))
        .collect();
    fields
        .iter()
        .any(|f| f.starts_with("CPUs="))
        .then(|| fields.join(" "))
}

/// Two free TCP ports (slurmctld's and slurmd's), so that the cluster does not collide with
/// another on the machine.
fn free_ports() -> Result<(u16, u16), Error> {
    let a = TcpListener::bind(("127.0.0.1", 0)).map_err(Error::Port)?;
    let b = TcpListener::bind(("127.0.0.1", 0)).map_err(Error::Port)?;
    let port = |l: &TcpListener| l.local_addr().map(|a| a.port()).map_err(Error::Port);
    Ok((port(&a)?, port(&b)?))
}

/// Run a program to its end (a daemon puts itself in the background), failing with its
/// stderr when it fails.
fn spawn_daemon(cmd: &mut Command) -> Result<(), Error> {
    let command = format!("{cmd:?}");
    let out = match cmd.output() {
        Ok(out) => out,
        Err(source) => return Err(Error::Spawn { command, source }),
    };
    if !out.status.success() {
        return Err(Error::Failed {
            command,
            status: out.status,
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    Ok(())
}

fn wait_for(what: &str, limit: Duration, mut ready: impl FnMut() -> bool) -> Result<(), Error> {
    let t0 = Instant::now();
    while !ready() {
        if t0.elapsed() > limit {
            return Err(Error::Timeout {
                what: what.into(),
                secs: limit.as_secs(),
            });
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    Ok(())
}

fn io_err(what: &'static str, path: &Path) -> impl FnOnce(io::Error) -> Error {
    let path = path.to_path_buf();
    move |source| Error::Io { what, path, source }
}

/// The pid in `d`'s pid file when that process is alive and is `d` (not a reused pid).
fn pid_of(d: &Daemon) -> Option<u32> {
    let pid: u32 = fs::read_to_string(&d.pid_file).ok()?.trim().parse().ok()?;
    alive(pid, d.name).then_some(pid)
}

/// Whether process `pid` runs and is called `name` (`/proc/PID/stat`: `PID (COMM) STATE …`;
/// a zombie does not count).
fn alive(pid: u32, name: &str) -> bool {
    let Ok(stat) = fs::read_to_string(format!("/proc/{pid}/stat")) else {
        return false;
    };
    let Some((head, tail)) = stat.rsplit_once(')') else {
        return false;
    };
    let comm = head.split_once('(').map_or("", |(_, c)| c);
    let state = tail.split_whitespace().next().unwrap_or("");
    comm == name && !matches!(state, "Z" | "X")
}

/// TERM, then KILL if it has not ended after 20 s.
fn end(d: &Daemon, pid: u32) -> Result<(), Error> {
    for (sig, grace) in [("-TERM", 20), ("-KILL", 5)] {
        let _ = Command::new("kill").args([sig, &pid.to_string()]).status();
        let what = format!("{} to stop", d.name);
        if wait_for(&what, Duration::from_secs(grace), || !alive(pid, d.name)).is_ok() {
            let _ = fs::remove_file(&d.pid_file);
            return Ok(());
        }
    }
    Err(Error::NotStopping { name: d.name, pid })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_configuration_names_the_directory_the_ports_and_the_node() {
        let text = config(Path::new("/t/c"), 6817, 6818, "CPUs=2 RealMemory=900");
        assert!(!text.contains('@'), "a placeholder is left: {text}");
        for line in [
            "SlurmctldPort=6817",
            "SlurmdPort=6818",
            "StateSaveLocation=/t/c/state",
            "SlurmdSpoolDir=/t/c/spool",
            "SlurmctldPidFile=/t/c/slurmctld.pid",
            "SlurmdPidFile=/t/c/slurmd.pid",
            "NodeName=localhost CPUs=2 RealMemory=900 State=UNKNOWN",
        ] {
            assert!(text.lines().any(|l| l == line), "no {line:?} in {text}");
        }
    }

    #[test]
    fn the_node_line_drops_the_name_and_needs_the_cpus() {
        let line = "NodeName=box CPUs=2 Boards=1 SocketsPerBoard=1 RealMemory=7937";
        assert_eq!(
            node_fields(line).as_deref(),
            Some("CPUs=2 Boards=1 SocketsPerBoard=1 RealMemory=7937")
        );
        assert_eq!(node_fields("NodeName=box RealMemory=7937"), None);
        assert_eq!(node_fields(""), None);
    }

    /// The name in `/proc/self/stat` (the kernel's `comm`, at most 15 bytes).
    fn own_comm() -> String {
        let stat = fs::read_to_string("/proc/self/stat").unwrap();
        let (head, _) = stat.rsplit_once(')').unwrap();
        head.split_once('(').unwrap().1.to_string()
    }

    #[test]
    fn a_process_is_alive_only_under_its_own_name() {
        let me = std::process::id();
        assert!(alive(me, &own_comm()));
        assert!(!alive(me, "slurmctld"));
        assert!(!alive(u32::MAX, &own_comm()));
    }
}
