//! `cargo xtask slurm up|down|status`: a single-node Slurm cluster on localhost, for the
//! cluster tests (`crates/cli/tests/slurm.rs`, run by `cargo xtask test`).
//!
//! Everything lives in `target/slurm-cluster/`: `slurm.conf`, the controller's state, slurmd's
//! spool, the logs, the pid files, and — when no munged answers already — our munged's key,
//! log and pid file. Start order: munged (on munge's standard socket, which configless slurmd
//! needs to fetch its configuration), slurmctld, slurmd (configless); no accounting, so follow
//! jobs with `squeue` and `scontrol show job`, not `sacct`. `down` stops exactly the daemons
//! `up` started, by their pid files, after cancelling the cluster's jobs.
//!
//! The client commands find the cluster through `SLURM_CONF=target/slurm-cluster/slurm.conf`
//! (`cargo xtask slurm status` prints the line to export).
use std::fs;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use crate::deps;

/// `cargo xtask slurm`.
#[derive(Debug, Clone, Copy, clap::Subcommand)]
pub enum SlurmCmd {
    /// Install Slurm and munge when missing, start munged, slurmctld and slurmd in
    /// target/slurm-cluster and wait until the node is idle.
    Up,
    /// Cancel the cluster's jobs and stop the daemons `up` started (by their pid files).
    Down,
    /// Which daemons run, the node and the queue.
    Status,
}

pub fn main(cmd: SlurmCmd) -> Result<()> {
    let cluster = Cluster::new();
    match cmd {
        SlurmCmd::Up => cluster.up(),
        SlurmCmd::Down => cluster.down(),
        SlurmCmd::Status => cluster.status(),
    }
}

/// Bring the cluster up, run `f` with its `slurm.conf`, and take the cluster down again
/// whatever `f` returned.
pub fn with_cluster(f: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let cluster = Cluster::new();
    cluster.up()?;
    let result = f(&cluster.conf());
    let down = cluster.down();
    result.and(down)
}

/// The munge socket configless slurmd authenticates its configuration request through.
const MUNGE_SOCKET: &str = "/run/munge/munge.socket.2";

/// A daemon of the cluster: its process name and pid file.
struct Daemon {
    name: &'static str,
    pid_file: PathBuf,
}

/// The cluster in `target/slurm-cluster/`.
pub struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    pub fn new() -> Self {
        Cluster {
            dir: crate::target_dir().join("slurm-cluster"),
        }
    }

    /// The configuration the client commands need (`SLURM_CONF`).
    pub fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    fn munge_dir(&self) -> PathBuf {
        self.dir.join("munge")
    }

    /// The daemons in the order they stop: slurmd, slurmctld, our munged.
    fn daemons(&self) -> [Daemon; 3] {
        [
            Daemon {
                name: "slurmd",
                pid_file: self.dir.join("slurmd.pid"),
            },
            Daemon {
                name: "slurmctld",
                pid_file: self.dir.join("slurmctld.pid"),
            },
            Daemon {
                name: "munged",
                pid_file: self.munge_dir().join("munged.pid"),
            },
        ]
    }

    /// A client command (`sinfo`, `squeue`, …) pointed at this cluster.
    fn client(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", self.conf());
        c
    }

    /// The node's state as `sinfo` reports it (`idle`, `mixed`, `down*`, …).
    fn node_state(&self) -> Option<String> {
        let out = self
            .client("sinfo")
            .args(["-h", "-N", "-o", "%T"])
            .output()
            .ok()?;
        let s = String::from_utf8_lossy(&out.stdout).trim().to_string();
        (out.status.success() && !s.is_empty()).then_some(s)
    }

    pub fn up(&self) -> Result<()> {
        if !deps::is_root() {
            bail!(
                "the test cluster's daemons run as root: run this as root (or leave the \
                 cluster tests out: `cargo xtask test --no-cluster`)"
            );
        }
        deps::ensure_slurm()?;
        let running: Vec<&'static str> = self
            .daemons()
            .iter()
            .filter(|d| pid_of(d).is_some())
            .map(|d| d.name)
            .collect();
        let ours = |n: &str| running.contains(&n);
        if ours("slurmd") && ours("slurmctld") && self.node_state().as_deref() == Some("idle") {
            eprintln!("the cluster is up already");
            return self.status();
        }
        if !running.is_empty() {
            eprintln!(
                "== a part of the cluster runs ({}): restarting it",
                running.join(", ")
            );
            self.down()?;
        }
        let t0 = Instant::now();
        if let Err(e) = self.start() {
            let logs = self.log_tails();
            let _ = self.down();
            return Err(e.context(format!("the test cluster did not come up{logs}")));
        }
        eprintln!(
            "== single-node Slurm up in {:.1} s; use it with\nexport SLURM_CONF={}",
            t0.elapsed().as_secs_f64(),
            self.conf().display()
        );
        Ok(())
    }

    fn start(&self) -> Result<()> {
        let dir_text = self
            .dir
            .to_str()
            .filter(|s| !s.contains(char::is_whitespace));
        if dir_text.is_none() {
            bail!(
                "{} holds white space or is not UTF-8: slurm.conf cannot name it; use a \
                 CARGO_TARGET_DIR without spaces",
                self.dir.display()
            );
        }
        // A clean start: no jobs, node state or logs from an earlier cluster.
        for sub in ["state", "spool"] {
            let p = self.dir.join(sub);
            if p.exists() {
                fs::remove_dir_all(&p).with_context(|| format!("cannot clear {}", p.display()))?;
            }
            fs::create_dir_all(&p).with_context(|| format!("cannot create {}", p.display()))?;
        }
        for log in ["slurmctld.log", "slurmd.log"] {
            let _ = fs::remove_file(self.dir.join(log));
        }
        self.start_munge()?;
        let (ctld_port, slurmd_port) = free_ports()?;
        fs::write(
            self.conf(),
            self.config(ctld_port, slurmd_port, &node_line()?),
        )
        .with_context(|| format!("cannot write {}", self.conf().display()))?;
        spawn_daemon(
            Command::new("slurmctld")
                .arg("-c")
                .arg("-f")
                .arg(self.conf())
                .env_remove("SLURM_CONF"),
        )?;
        wait_for("slurmctld to answer", Duration::from_secs(30), || {
            self.client("scontrol")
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
            self.node_state().as_deref() == Some("idle")
        })
    }

    /// Use the munged that answers on munge's socket, or start ours.
    fn start_munge(&self) -> Result<()> {
        if munge_answers() {
            eprintln!("== munged answers on {MUNGE_SOCKET} already: using it");
            return Ok(());
        }
        let dir = self.munge_dir();
        fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let key = dir.join("munge.key");
        if !key.is_file() {
            crate::run(
                Command::new("mungekey")
                    .arg("--create")
                    .arg(format!("--keyfile={}", key.display())),
            )?;
        }
        if let Some(run_dir) = Path::new(MUNGE_SOCKET).parent() {
            fs::create_dir_all(run_dir)
                .with_context(|| format!("cannot create {}", run_dir.display()))?;
        }
        spawn_daemon(
            Command::new("munged")
                .arg(format!("--socket={MUNGE_SOCKET}"))
                .arg(format!("--key-file={}", key.display()))
                .arg(format!("--log-file={}", dir.join("munged.log").display()))
                .arg(format!("--pid-file={}", dir.join("munged.pid").display()))
                .arg(format!("--seed-file={}", dir.join("munged.seed").display())),
        )?;
        wait_for("munged to answer", Duration::from_secs(10), munge_answers)
    }

    fn config(&self, ctld_port: u16, slurmd_port: u16, node: &str) -> String {
        let d = self.dir.display();
        format!(
            "# Written by `cargo xtask slurm up`: a single-node cluster for the tests.\n\
             ClusterName=generalist-test\n\
             SlurmctldHost=localhost\n\
             SlurmctldPort={ctld_port}\n\
             SlurmdPort={slurmd_port}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             SwitchType=switch/none\n\
             MpiDefault=none\n\
             ReturnToService=2\n\
             SlurmctldParameters=enable_configless\n\
             StateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\n\
             SlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\n\
             SlurmdLogFile={d}/slurmd.log\n\
             SchedulerType=sched/backfill\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\n\
             NodeName=localhost {node} State=UNKNOWN\n\
             PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n"
        )
    }

    pub fn down(&self) -> Result<()> {
        let daemons = self.daemons();
        if daemons.iter().all(|d| pid_of(d).is_none()) {
            for d in &daemons {
                let _ = fs::remove_file(&d.pid_file);
            }
            eprintln!("no daemon of the test cluster runs");
            return Ok(());
        }
        if pid_of(&daemons[1]).is_some() {
            self.cancel_jobs(pid_of(&daemons[0]).is_some());
        }
        let mut failed = Vec::new();
        for d in &daemons {
            match pid_of(d) {
                Some(pid) => {
                    if let Err(e) = stop(d, pid) {
                        failed.push(format!("{e:#}"));
                    } else {
                        eprintln!("stopped {} (pid {pid})", d.name);
                    }
                }
                None => {
                    let _ = fs::remove_file(&d.pid_file);
                }
            }
        }
        if !failed.is_empty() {
            bail!("{}", failed.join("; "));
        }
        Ok(())
    }

    /// Cancel every job of the cluster; with a slurmd to end them, wait until they are gone.
    fn cancel_jobs(&self, slurmd: bool) {
        let jobs = || -> Vec<String> {
            self.client("squeue")
                .args(["-h", "-o", "%A"])
                .output()
                .map(|o| {
                    let mut ids: Vec<String> = String::from_utf8_lossy(&o.stdout)
                        .split_whitespace()
                        .map(str::to_string)
                        .collect();
                    ids.sort();
                    ids.dedup();
                    ids
                })
                .unwrap_or_default()
        };
        let left = jobs();
        if left.is_empty() {
            return;
        }
        eprintln!("cancelling jobs {}", left.join(" "));
        let _ = self.client("scancel").args(&left).status();
        if slurmd
            && wait_for("the jobs to end", Duration::from_secs(60), || {
                jobs().is_empty()
            })
            .is_err()
        {
            eprintln!("warning: jobs {} are still ending", jobs().join(" "));
        }
    }

    pub fn status(&self) -> Result<()> {
        let daemons = self.daemons();
        for d in &daemons {
            match pid_of(d) {
                Some(pid) => println!("{:<10} running, pid {pid}", d.name),
                None if d.name == "munged" && munge_answers() => {
                    println!(
                        "{:<10} the one on {MUNGE_SOCKET} (not started here)",
                        d.name
                    )
                }
                None => println!("{:<10} not running", d.name),
            }
        }
        if pid_of(&daemons[1]).is_none() {
            println!("the test cluster is down (`cargo xtask slurm up` starts it)");
            return Ok(());
        }
        println!("export SLURM_CONF={}", self.conf().display());
        for (prog, args) in [("sinfo", &["-N", "-l"][..]), ("squeue", &[][..])] {
            let out = self
                .client(prog)
                .args(args)
                .output()
                .with_context(|| format!("cannot run {prog}"))?;
            print!("{}", String::from_utf8_lossy(&out.stdout));
        }
        Ok(())
    }

    /// The last lines of each daemon's log, for an error message.
    fn log_tails(&self) -> String {
        let mut s = String::new();
        for log in [
            self.dir.join("slurmctld.log"),
            self.dir.join("slurmd.log"),
            self.munge_dir().join("munged.log"),
        ] {
            if let Ok(text) = fs::read_to_string(&log) {
                let lines: Vec<&str> = text.lines().collect();
                s.push_str(&format!("\n--- {} (last lines):\n", log.display()));
                s.push_str(&lines[lines.len().saturating_sub(8)..].join("\n"));
            }
        }
        s
    }
}

/// Whether a munged answers on munge's standard socket.
fn munge_answers() -> bool {
    Command::new("munge")
        .args(["-n", "-S", MUNGE_SOCKET])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The node's CPUs, topology and memory as `slurmd -C` finds them, without its name.
fn node_line() -> Result<String> {
    let out = Command::new("slurmd")
        .arg("-C")
        .output()
        .context("cannot run slurmd -C")?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().next().unwrap_or("");
    let fields: Vec<&str> = line
        .split_whitespace()
        .filter(|f| !f.starts_with("NodeName="))
        .collect();
    if !out.status.success() || !fields.iter().any(|f| f.starts_with("CPUs=")) {
        bail!("slurmd -C printed no CPUs= line: {line:?}");
    }
    Ok(fields.join(" "))
}

/// Two free TCP ports (slurmctld's and slurmd's), so that the cluster does not collide with
/// another on the machine.
fn free_ports() -> Result<(u16, u16)> {
    let a = TcpListener::bind(("127.0.0.1", 0)).context("cannot find a free port")?;
    let b = TcpListener::bind(("127.0.0.1", 0)).context("cannot find a free port")?;
    Ok((a.local_addr()?.port(), b.local_addr()?.port()))
}

/// Start a daemon that puts itself in the background, failing with its output when it fails.
fn spawn_daemon(cmd: &mut Command) -> Result<()> {
    let shown = format!("{cmd:?}");
    let out = cmd
        .output()
        .with_context(|| format!("cannot start {shown}"))?;
    if !out.status.success() {
        bail!(
            "{shown} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(())
}

fn wait_for(what: &str, limit: Duration, mut ready: impl FnMut() -> bool) -> Result<()> {
    let t0 = Instant::now();
    while !ready() {
        if t0.elapsed() > limit {
            bail!("waited {} s for {what}", limit.as_secs());
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    Ok(())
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
fn stop(d: &Daemon, pid: u32) -> Result<()> {
    for (sig, grace) in [("-TERM", 20), ("-KILL", 5)] {
        let _ = Command::new("kill").args([sig, &pid.to_string()]).status();
        if wait_for(
            &format!("{} to stop", d.name),
            Duration::from_secs(grace),
            || !alive(pid, d.name),
        )
        .is_ok()
        {
            let _ = fs::remove_file(&d.pid_file);
            return Ok(());
        }
    }
    bail!("{} (pid {pid}) does not stop", d.name)
}
