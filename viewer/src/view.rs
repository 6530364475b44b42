//! The viewer program: the `rerun` binary of the `rerun-sdk` wheel pinned in
//! `viewer/requirements.txt`.

use crate::{ViewerError, VIEWER_VERSION};
use std::path::Path;
use std::process::Command;

/// The viewer program's name (overridable with `ENACT_RERUN`, e.g. for a viewer outside `PATH`).
pub fn viewer_program() -> String {
    std::env::var("ENACT_RERUN").unwrap_or_else(|_| "rerun".to_string())
}

/// Checks that the viewer is installed and is the version this crate logs with; a mismatched
/// viewer may not read the recording at all.
pub fn check_viewer() -> Result<(), ViewerError> {
    let program = viewer_program();
    let out = Command::new(&program)
        .arg("--version")
        .env("RERUN_ANALYTICS", "false")
        .output()
        .map_err(|e| {
            ViewerError::Viewer(format!(
                "cannot run the Rerun viewer `{program}`: {e}. Install it with ./setup \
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
            "`{program}` is Rerun {version}; Enact records with Rerun {VIEWER_VERSION}. \
             Install the matching viewer with ./setup (pip install -r viewer/requirements.txt)"
        )));
    }
    Ok(())
}

/// Opens a recording in the viewer and waits until the viewer is closed.
pub fn view(file: &Path) -> Result<(), ViewerError> {
    if !file.is_file() {
        return Err(ViewerError::Viewer(format!(
            "{}: no such recording",
            file.display()
        )));
    }
    check_viewer()?;
    let program = viewer_program();
    let status = Command::new(&program)
        .arg(file)
        .status()
        .map_err(|e| ViewerError::Viewer(format!("cannot start `{program}`: {e}")))?;
    if !status.success() {
        return Err(ViewerError::Viewer(format!(
            "the viewer ended with {status} on {}",
            file.display()
        )));
    }
    Ok(())
}
