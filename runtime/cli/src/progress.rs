//! Progress on long work: an indicatif bar on a terminal; elsewhere (a log, a pipe, CI) a line
//! on stderr every few seconds, so a long run is never silent.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often a line is written where no bar can be drawn.
const PLAIN_EVERY: Duration = Duration::from_secs(5);

/// Progress over `len` units of `what` ("trajectories", "demonstrations").
pub struct Progress {
    bar: ProgressBar,
    what: &'static str,
    plain: Option<Mutex<Instant>>,
    started: Instant,
}

impl Progress {
    /// A bar (or plain lines, off a terminal) over `len` units, starting at `at`.
    pub fn new(len: u64, at: u64, what: &'static str) -> Progress {
        let bar = ProgressBar::new(len);
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{bar:30}} {{pos}}/{{len}} {what}, {{elapsed}} ({{eta}} left) {{msg}}"
            ))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_position(at);
        let plain =
            (!std::io::stderr().is_terminal()).then(|| Mutex::new(Instant::now() - PLAIN_EVERY));
        Progress {
            bar,
            what,
            plain,
            started: Instant::now(),
        }
    }

    /// One more unit done; `message` says what it was.
    pub fn inc(&self, message: Option<String>) {
        if let Some(m) = &message {
            self.bar.set_message(m.clone());
        }
        self.bar.inc(1);
        let Some(last) = &self.plain else { return };
        let mut last = last.lock().unwrap_or_else(|p| p.into_inner());
        let (pos, len) = (self.bar.position(), self.bar.length().unwrap_or(0));
        if last.elapsed() >= PLAIN_EVERY || pos == len {
            *last = Instant::now();
            eprintln!(
                "{pos}/{len} {}, {:.0} s{}",
                self.what,
                self.started.elapsed().as_secs_f64(),
                message.map_or(String::new(), |m| format!(": {m}"))
            );
        }
    }

    /// Runs `f` with the bar out of the way (lines printed in it stay intact).
    pub fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        self.bar.suspend(f)
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
