//! The viewer as a process: the real `rerun` binary (the one the `rerun-sdk` wheel pinned in
//! `viewer/requirements.txt` bundles), started with SIGINT and SIGTERM at their defaults in a
//! process group of its own, and stopped by escalating signals (SIGINT, then SIGTERM, then
//! SIGKILL), each escalation reported, with nothing of its group left behind.
//!
//! Why not the `rerun` on `PATH`: that is the wheel's Python entry point, which runs the real
//! binary with `subprocess.call`. When the parent ignores SIGINT (`nohup`, `cmd &` in a script,
//! some CI runners) neither the wrapper nor the viewer reacts to it, and when it does react, the
//! wrapper SIGKILLs the viewer. A process started here never depends on what its parent inherited.

use crate::{ViewerError, VIEWER_VERSION};
use nix::errno::Errno;
use nix::sys::signal::{killpg, Signal};
use nix::unistd::Pid;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The environment variable that names the viewer binary, as the `rerun-sdk` wheel's own
/// launcher reads it.
pub const VIEWER_PATH_VARIABLE: &str = "RERUN_CLI_PATH";

/// How long a viewer is given to end after each signal before the next, stronger one.
pub const STOP_GRACE: Duration = Duration::from_secs(5);

/// How often a waiting loop looks again.
const POLL: Duration = Duration::from_millis(20);

/// Finds the viewer binary: `RERUN_CLI_PATH` when set; otherwise the binary bundled in the
/// installed `rerun-sdk` package (asked of `python3`, the interpreter `./setup` installs it
/// with); otherwise a `rerun` on `PATH` that is not the wheel's Python launcher.
pub fn viewer_program() -> Result<PathBuf, ViewerError> {
    if let Some(path) = std::env::var_os(VIEWER_PATH_VARIABLE) {
        return Ok(PathBuf::from(path));
    }
    if let Some(bundled) = bundled_viewer() {
        return Ok(bundled);
    }
    if let Some(on_path) = binary_on_path("rerun") {
        return Ok(on_path);
    }
    Err(ViewerError::Viewer(format!(
        "cannot find the Rerun viewer: no rerun-sdk package for python3 and no `rerun` binary \
         on PATH. Install it with ./setup (pip install -r viewer/requirements.txt), or name the \
         binary in {VIEWER_PATH_VARIABLE}"
    )))
}

/// The binary inside the `rerun-sdk` wheel (`rerun_cli/rerun`), if python3 has the package.
fn bundled_viewer() -> Option<PathBuf> {
    let out = Command::new("python3")
        .args([
            "-c",
            "import os, rerun_cli; print(os.path.dirname(os.path.abspath(rerun_cli.__file__)))",
        ])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let dir = String::from_utf8(out.stdout).ok()?;
    let binary = Path::new(dir.trim()).join("rerun");
    binary.is_file().then_some(binary)
}

/// A program on `PATH` that is an executable binary, not a script (the wheel's launcher is a
/// Python script; a pyenv shim is a shell script).
fn binary_on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|candidate| {
            use std::io::Read;
            let mut magic = [0u8; 2];
            std::fs::File::open(candidate)
                .and_then(|mut f| f.read_exact(&mut magic))
                .is_ok()
                && &magic != b"#!"
        })
}

/// Finds the viewer and checks that it is the version this crate logs with; a mismatched viewer
/// may not read the recording at all. Returns the binary's path.
pub fn check_viewer() -> Result<PathBuf, ViewerError> {
    let program = viewer_program()?;
    let shown = program.display();
    let out = Command::new(&program)
        .arg("--version")
        .env("RERUN_ANALYTICS", "false")
        .stdin(Stdio::null())
        .output()
        .map_err(|e| {
            ViewerError::Viewer(format!(
                "cannot run the Rerun viewer `{shown}`: {e}. Install it with ./setup \
                 (pip install -r viewer/requirements.txt)"
            ))
        })?;
    let text = String::from_utf8_lossy(&out.stdout);
    let version = text
        .lines()
        .find_map(|l| l.strip_prefix("rerun-cli "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or("unknown");
    if version != VIEWER_VERSION {
        return Err(ViewerError::Viewer(format!(
            "`{shown}` is Rerun {version}; Enact records with Rerun {VIEWER_VERSION}. \
             Install the matching viewer with ./setup (pip install -r viewer/requirements.txt)"
        )));
    }
    Ok(program)
}

/// Where a started viewer's own output goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewerOutput {
    /// The terminal of the command that started it (`enact view`).
    Inherit,
    /// Nowhere: a viewer that outlives the command must not hold its stdout open.
    Discard,
}

/// The signal that ended a viewer, or that it had ended already.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stopped {
    /// It had ended before it was asked to.
    AlreadyEnded,
    /// It ended on SIGINT, as on Ctrl-C.
    Interrupted,
    /// It ignored SIGINT and ended on SIGTERM.
    Terminated,
    /// It ignored both and was killed.
    Killed,
}

/// A viewer process this command started, in its own process group. Dropping it stops the
/// group (see [`ViewerProcess::stop`]); [`ViewerProcess::detach`] leaves it running instead.
pub struct ViewerProcess {
    child: Option<Child>,
    pid: u32,
    program: PathBuf,
}

impl ViewerProcess {
    /// Starts the checked viewer ([`check_viewer`]) with `args`.
    pub fn start<I, S>(args: I, output: ViewerOutput) -> Result<ViewerProcess, ViewerError>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        let program = check_viewer()?;
        Self::start_program(program, args, output)
    }

    /// Starts `program` with `args`: SIGINT and SIGTERM at their defaults whatever this process
    /// inherited, in a new process group led by the viewer, stdin closed.
    pub fn start_program<I, S>(
        program: PathBuf,
        args: I,
        output: ViewerOutput,
    ) -> Result<ViewerProcess, ViewerError>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        use std::os::unix::process::CommandExt;
        let mut command = Command::new(&program);
        command
            .args(args)
            .env("RERUN_ANALYTICS", "false")
            .stdin(Stdio::null())
            .process_group(0);
        if output == ViewerOutput::Discard {
            command.stdout(Stdio::null()).stderr(Stdio::null());
        }
        restore_stop_signals(&mut command);
        let child = command.spawn().map_err(|e| {
            ViewerError::Viewer(format!("cannot start `{}`: {e}", program.display()))
        })?;
        Ok(ViewerProcess {
            pid: child.id(),
            child: Some(child),
            program,
        })
    }

    /// The viewer's process id, which is also its process group's.
    pub fn pid(&self) -> u32 {
        self.pid
    }

    /// Waits until the viewer accepts connections on `port` of this host, failing at once if it
    /// ends first and after `timeout` if it never listens.
    pub fn wait_listening(&mut self, port: u16, timeout: Duration) -> Result<(), ViewerError> {
        let deadline = Instant::now() + timeout;
        loop {
            if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
                return Ok(());
            }
            if let Some(status) = self.try_status()? {
                return Err(ViewerError::Viewer(format!(
                    "the viewer `{}` ended ({status}) before it listened on port {port}",
                    self.program.display()
                )));
            }
            if Instant::now() >= deadline {
                return Err(ViewerError::Viewer(format!(
                    "the viewer `{}` (pid {}) did not listen on port {port} within {timeout:?}",
                    self.program.display(),
                    self.pid
                )));
            }
            std::thread::sleep(POLL);
        }
    }

    /// Waits for the viewer to end by itself, or stops it when this process receives SIGINT,
    /// SIGTERM or SIGHUP (the viewer is in a group of its own, so the terminal's Ctrl-C reaches
    /// only this process). Returns the viewer's status, or `None` if it was stopped.
    pub fn wait_or_stop_on_signal(&mut self) -> Result<Option<ExitStatus>, ViewerError> {
        let asked_to_stop = Arc::new(AtomicBool::new(false));
        let mut registered = Vec::new();
        for signal in [
            signal_hook::consts::SIGINT,
            signal_hook::consts::SIGTERM,
            signal_hook::consts::SIGHUP,
        ] {
            let id = signal_hook::flag::register(signal, Arc::clone(&asked_to_stop))
                .map_err(|e| ViewerError::Viewer(format!("cannot watch for signals: {e}")))?;
            registered.push(id);
        }
        let outcome = loop {
            if let Some(status) = self.try_status()? {
                break Ok(Some(status));
            }
            if asked_to_stop.load(Ordering::Relaxed) {
                tracing::info!("stopping the viewer (pid {})", self.pid);
                break self.stop(STOP_GRACE).map(|_| None);
            }
            std::thread::sleep(POLL);
        };
        for id in registered {
            signal_hook::low_level::unregister(id);
        }
        outcome
    }

    /// Stops the viewer's whole process group: SIGINT, then SIGTERM, then SIGKILL, each after
    /// `grace` without effect, and each escalation logged. Whatever is left of the group once
    /// the viewer ended is killed too.
    pub fn stop(&mut self, grace: Duration) -> Result<Stopped, ViewerError> {
        let pid = self.pid;
        let stopped = escalate(pid, grace, || self.try_status().map(|s| s.is_some()))?;
        if let Some(mut child) = self.child.take() {
            // Reaped, so that no zombie is left either.
            let _ = child.wait();
        }
        Ok(stopped)
    }

    /// Leaves the viewer running after this value is gone (a `--rerun spawn` viewer outlives
    /// the command) and returns its pid, which is also its process group's.
    pub fn detach(mut self) -> u32 {
        self.child = None;
        self.pid
    }

    fn try_status(&mut self) -> Result<Option<ExitStatus>, ViewerError> {
        match self.child.as_mut() {
            Some(child) => child
                .try_wait()
                .map_err(|e| ViewerError::Viewer(format!("cannot wait for the viewer: {e}"))),
            None => Ok((!process_exists(self.pid)).then(ExitStatus::default)),
        }
    }
}

impl Drop for ViewerProcess {
    fn drop(&mut self) {
        if self.child.is_some() {
            if let Err(e) = self.stop(STOP_GRACE) {
                tracing::warn!("{e}");
            }
        }
    }
}

/// Stops the process group led by `pid` (a viewer started by another process, e.g. one that a
/// `--rerun spawn` left running), as [`ViewerProcess::stop`] does.
pub fn stop_process_group(pid: u32, grace: Duration) -> Result<Stopped, ViewerError> {
    escalate(pid, grace, || Ok(!process_exists(pid)))
}

/// Whether any process of the group led by `pid` is still alive (zombies aside).
pub fn process_group_alive(pid: u32) -> bool {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return killpg(Pid::from_raw(pid as i32), None).is_ok();
    };
    entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter_map(process_stat)
        .any(|(state, group)| group == pid && state != 'Z')
}

/// Whether `pid` is a live process (not gone, not a zombie waiting to be reaped).
fn process_exists(pid: u32) -> bool {
    match process_stat(pid) {
        Some((state, _)) => state != 'Z',
        None => false,
    }
}

/// A process's state letter and process group, from `/proc/PID/stat`.
fn process_stat(pid: u32) -> Option<(char, u32)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name is in parentheses and may hold spaces: the fields after the last `)`.
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut fields = rest.split_whitespace();
    let state = fields.next()?.chars().next()?;
    let _parent = fields.next()?;
    let group = fields.next()?.parse().ok()?;
    Some((state, group))
}

/// The escalation shared by a child and a foreign group: each signal to the whole group, then
/// up to `grace` for `ended` to hold; afterwards no member of the group survives.
fn escalate(
    pid: u32,
    grace: Duration,
    mut ended: impl FnMut() -> Result<bool, ViewerError>,
) -> Result<Stopped, ViewerError> {
    let group = Pid::from_raw(pid as i32);
    if ended()? {
        kill_stragglers(pid, group);
        return Ok(Stopped::AlreadyEnded);
    }
    let steps = [
        (Signal::SIGINT, Stopped::Interrupted),
        (Signal::SIGTERM, Stopped::Terminated),
        (Signal::SIGKILL, Stopped::Killed),
    ];
    for (i, (signal, outcome)) in steps.into_iter().enumerate() {
        if i > 0 {
            tracing::warn!(
                "the viewer (pid {pid}) did not end within {grace:?} of {}; sending {signal}",
                steps[i - 1].0
            );
        }
        match killpg(group, signal) {
            Ok(()) => {}
            Err(Errno::ESRCH) => return Ok(Stopped::AlreadyEnded),
            Err(e) => {
                return Err(ViewerError::Viewer(format!(
                    "cannot send {signal} to the viewer (pid {pid}): {e}"
                )))
            }
        }
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if ended()? {
                kill_stragglers(pid, group);
                return Ok(outcome);
            }
            std::thread::sleep(POLL);
        }
    }
    Err(ViewerError::Viewer(format!(
        "the viewer (pid {pid}) did not end even on SIGKILL within {grace:?}"
    )))
}

/// Kills what the viewer left of its group (helpers it started), reporting it.
fn kill_stragglers(pid: u32, group: Pid) {
    if process_group_alive(pid) {
        tracing::warn!("the viewer (pid {pid}) left processes in its group; killing them");
        let _ = killpg(group, Signal::SIGKILL);
    }
}

/// Makes SIGINT and SIGTERM take their default action in the child, whatever this process
/// inherited (an ignored signal stays ignored across `exec`; a handled one is reset).
#[allow(unsafe_code)]
fn restore_stop_signals(command: &mut Command) {
    use nix::sys::signal::{signal, SigHandler};
    use std::os::unix::process::CommandExt;
    // SAFETY: the closure runs in the forked child before exec and only calls `signal(2)`,
    // which is async-signal-safe; it touches no memory shared with the parent.
    unsafe {
        command.pre_exec(|| {
            for stop in [Signal::SIGINT, Signal::SIGTERM] {
                signal(stop, SigHandler::SigDfl).map_err(std::io::Error::from)?;
            }
            Ok(())
        });
    }
}

/// Opens a recording in the viewer and waits until the viewer is closed. Ctrl-C (or SIGTERM)
/// to this command stops the viewer too.
pub fn view(file: &Path) -> Result<(), ViewerError> {
    if !file.is_file() {
        return Err(ViewerError::Viewer(format!(
            "{}: no such recording",
            file.display()
        )));
    }
    let mut viewer = ViewerProcess::start([file], ViewerOutput::Inherit)?;
    match viewer.wait_or_stop_on_signal()? {
        Some(status) if !status.success() => Err(ViewerError::Viewer(format!(
            "the viewer ended with {status} on {}",
            file.display()
        ))),
        Some(_) => Ok(()),
        None => Err(ViewerError::Interrupted),
    }
}
