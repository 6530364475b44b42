//! Where a recording goes: `--rerun save FILE.rrd`, `--rerun spawn`, `--rerun connect ADDR`.

use crate::rerun::{self, RecordingStream, RecordingStreamBuilder};
use crate::view::{ViewerOutput, ViewerProcess};
use crate::ViewerError;
use std::path::PathBuf;
use std::time::Duration;

/// The Rerun version this crate logs with; the viewer must be the same version.
pub const VIEWER_VERSION: &str = "0.36.3";

/// A recording's destination.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// Write an `.rrd` file (complete when the command ends).
    Save(PathBuf),
    /// Start a local viewer (the binary of the `rerun-sdk` wheel, or `RERUN_CLI_PATH`) listening
    /// on this port, unless something listens there already, and stream to it. The viewer
    /// outlives the command.
    Spawn(u16),
    /// Stream to a running viewer over gRPC: `HOST:PORT` or a `rerun+http://HOST:PORT/proxy`
    /// address.
    Connect(String),
}

/// Whether a file is a Rerun recording (or empty): it starts with an RRD magic number.
fn is_recording(path: &std::path::Path) -> bool {
    use std::io::Read;
    // Only a regular file is opened: a FIFO would block the open.
    if !path.metadata().is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut head = [0u8; 4];
    match std::fs::File::open(path).and_then(|f| f.take(4).read(&mut head)) {
        Ok(0) => true,
        Ok(4) => [b"RRF0", b"RRF1", b"RRF2"].iter().any(|m| head == **m),
        _ => false,
    }
}

impl Sink {
    /// Parses the words after `--rerun`.
    pub fn parse(words: &[String]) -> Result<Sink, ViewerError> {
        let words: Vec<&str> = words.iter().map(String::as_str).collect();
        match words.as_slice() {
            ["save", file] => {
                let path = PathBuf::from(file);
                if path.extension().and_then(|e| e.to_str()) != Some("rrd") {
                    return Err(ViewerError::Sink(format!(
                        "`save {file}`: a recording is an .rrd file"
                    )));
                }
                // A missing folder is named now, not as "its thread ended" mid-run.
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    if !dir.is_dir() {
                        return Err(ViewerError::Sink(format!(
                            "`save {file}`: {} is not a folder",
                            dir.display()
                        )));
                    }
                }
                // Saving replaces a recording, never another kind of file.
                if path.exists() && !is_recording(&path) {
                    return Err(ViewerError::Sink(format!(
                        "`save {file}`: the file exists and is not a Rerun recording; it is not \
                         overwritten"
                    )));
                }
                Ok(Sink::Save(path))
            }
            ["save"] => Err(ViewerError::Sink(
                "`save` needs a file: save FILE.rrd".into(),
            )),
            ["spawn"] => Ok(Sink::Spawn(rerun::DEFAULT_SERVER_PORT)),
            ["spawn", port] => port
                .parse()
                .map(Sink::Spawn)
                .map_err(|_| ViewerError::Sink(format!("`spawn {port}`: the port is a number"))),
            ["connect"] => Ok(Sink::Connect(format!(
                "127.0.0.1:{}",
                rerun::DEFAULT_SERVER_PORT
            ))),
            ["connect", addr] => Ok(Sink::Connect(addr.to_string())),
            _ => Err(ViewerError::Sink(format!(
                "`{}`: expected `save FILE.rrd`, `spawn [PORT]` or `connect [HOST:PORT]`",
                words.join(" ")
            ))),
        }
    }

    /// The gRPC address of a `connect` sink.
    fn url(addr: &str) -> String {
        if addr.starts_with("rerun") {
            addr.to_string()
        } else {
            format!("rerun+http://{addr}/proxy")
        }
    }

    /// Opens the stream.
    pub(crate) fn open(&self, application: &str) -> Result<RecordingStream, ViewerError> {
        let builder =
            RecordingStreamBuilder::new(rerun::ApplicationId::new_or_unknown(application));
        Ok(match self {
            Sink::Save(path) => {
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    if !dir.is_dir() {
                        return Err(ViewerError::Sink(format!(
                            "cannot save {}: {} is not a folder",
                            path.display(),
                            dir.display()
                        )));
                    }
                }
                builder.save(path)?
            }
            Sink::Spawn(port) => {
                spawn_viewer(*port)?;
                builder.connect_grpc_opts(Self::url(&format!("127.0.0.1:{port}")))?
            }
            Sink::Connect(addr) => builder.connect_grpc_opts(Self::url(addr))?,
        })
    }
}

/// How long a spawned viewer may take to listen.
const SPAWN_TIMEOUT: Duration = Duration::from_secs(60);

/// Starts a viewer on `port` (in a process group of its own, its output discarded so that it
/// does not hold this command's stdout open) and waits until it listens; a process already
/// listening there is taken to be a viewer, as Rerun's own `spawn` does.
fn spawn_viewer(port: u16) -> Result<(), ViewerError> {
    if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
        tracing::info!("a process already listens on port {port}; streaming to it as a viewer");
        return Ok(());
    }
    let mut viewer = ViewerProcess::start(
        [
            format!("--port={port}"),
            "--memory-limit=75%".to_string(),
            "--expect-data-soon".to_string(),
        ],
        ViewerOutput::Discard,
    )?;
    viewer.wait_listening(port, SPAWN_TIMEOUT)?;
    let pid = viewer.detach();
    tracing::info!("started the Rerun viewer (pid {pid}, its own process group) on port {port}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_crate_the_viewer_and_the_code_agree_on_the_rerun_version() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        for sdk_crate in ["re_sdk", "re_sdk_types"] {
            let pin = format!("{sdk_crate} = {{ version = \"={VIEWER_VERSION}\"");
            assert!(read("Cargo.toml").contains(&pin), "{pin}");
        }
        assert!(read("requirements.txt").contains(&format!("rerun-sdk=={VIEWER_VERSION}\n")));
    }

    fn words(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn parses_the_three_sinks_and_refuses_the_rest() {
        let dir = std::env::temp_dir().join(format!("enact-sink-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rrd = dir.join("b.rrd");
        let save = |p: &std::path::Path| Sink::parse(&words(&format!("save {}", p.display())));
        assert_eq!(save(&rrd).ok(), Some(Sink::Save(rrd.clone())));
        // A missing folder is named at once; another kind of file is never overwritten; an
        // earlier recording is.
        let e = save(&dir.join("missing/b.rrd")).unwrap_err().to_string();
        assert!(e.contains("is not a folder"), "{e}");
        std::fs::write(&rrd, "precious notes").unwrap();
        let e = save(&rrd).unwrap_err().to_string();
        assert!(e.contains("is not a Rerun recording"), "{e}");
        std::fs::write(&rrd, b"RRF2 and the rest").unwrap();
        assert!(save(&rrd).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(Sink::parse(&words("spawn")).ok(), Some(Sink::Spawn(9876)));
        assert_eq!(
            Sink::parse(&words("spawn 9000")).ok(),
            Some(Sink::Spawn(9000))
        );
        assert_eq!(
            Sink::parse(&words("connect 10.0.0.2:9876")).ok(),
            Some(Sink::Connect("10.0.0.2:9876".into()))
        );
        assert_eq!(
            Sink::url("10.0.0.2:9876"),
            "rerun+http://10.0.0.2:9876/proxy"
        );
        for bad in ["save", "save run.txt", "serve", "spawn now", "spawn 1 2"] {
            assert!(Sink::parse(&words(bad)).is_err(), "{bad}");
        }
    }
}
