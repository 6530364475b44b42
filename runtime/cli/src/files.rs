//! Reading and writing the user's files, with the file and line in every error.

use anyhow::{anyhow, bail, Context, Result};
use enact_vfsm::{Atom, VerbModel};
use std::io::Write;
use std::path::Path;

pub use enact_vfsm::TraceRecord;

/// A trace with the place it came from, for error messages.
pub struct Located<T> {
    /// `file:line`.
    pub place: String,
    /// The value.
    pub value: T,
}

/// The largest file the command line reads whole (a trace of 10^6 steps is about 60 MB).
const MAX_FILE_BYTES: u64 = 1 << 30;

/// Reads a regular file of at most [`MAX_FILE_BYTES`] as UTF-8 text, naming the line and column
/// of the first byte that is not.
pub fn read(path: &Path) -> Result<String> {
    let shown = path.display();
    let bytes = enact_host::files::read_bounded(path, MAX_FILE_BYTES)
        .with_context(|| format!("cannot read {shown}"))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let (line, column) = enact_host::files::line_and_column(e.as_bytes(), at);
        anyhow!(
            "{shown}:{line}:{column}: not valid UTF-8 (byte 0x{:02x}); the file must be UTF-8 text",
            e.as_bytes()[at]
        )
    })
}

/// Reads a JSON Lines file of traces; blank lines and lines starting with `#` are skipped. A
/// file with no trace at all is refused, so that learning from it never writes an empty model.
pub fn read_traces_jsonl(path: &Path) -> Result<Vec<Located<TraceRecord>>> {
    let records = parse_traces_jsonl(&read(path)?, &path.display().to_string())?;
    if records.is_empty() {
        bail!(
            "{}: no trace in the file (every line is blank or a `#` comment); nothing was learned",
            path.display()
        );
    }
    Ok(records)
}

/// Parses JSON Lines text of traces; `name` is used in error messages.
pub fn parse_traces_jsonl(text: &str, name: &str) -> Result<Vec<Located<TraceRecord>>> {
    let records =
        enact_vfsm::parse_jsonl(text).map_err(|(line, e)| anyhow!("{name}:{line}: {e}"))?;
    Ok(records
        .into_iter()
        .map(|(line, value)| Located {
            place: format!("{name}:{line}"),
            value,
        })
        .collect())
}

/// Reads one trace from a JSON file.
pub fn read_trace(path: &Path) -> Result<Located<TraceRecord>> {
    let text = read(path)?;
    let record: TraceRecord =
        serde_json::from_str(&text).map_err(|e| anyhow!("{}:{}: {e}", path.display(), e.line()))?;
    Ok(Located {
        place: path.display().to_string(),
        value: record,
    })
}

/// Parses the ground fluents of a trace, naming the step of a bad one.
pub fn ground_steps(trace: &Located<TraceRecord>) -> Result<Vec<Vec<Atom>>> {
    trace
        .value
        .states
        .iter()
        .enumerate()
        .map(|(i, step)| {
            step.iter()
                .map(|f| Atom::parse(f))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| anyhow!("{}: step {}: {e}", trace.place, i + 1))
        })
        .collect()
}

/// Reads a saved verb model.
pub fn read_model(path: &Path) -> Result<VerbModel> {
    let text = read(path)?;
    if is_lexicon_file(&text) {
        return lexicon_model(path, &text);
    }
    VerbModel::from_json(&text).map_err(|e| anyhow!("{}: {e}", path.display()))
}

/// The model a lexicon's own file (`lexicon/go.verb.json`, read from `path` as `text`) names:
/// the learned one, or for a composed verb the one composed from its parts in the same lexicon.
pub fn lexicon_model(path: &Path, text: &str) -> Result<VerbModel> {
    let entry: enact_teach::LexiconEntry =
        serde_json::from_str(text).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = entry
        .name()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    enact_teach::Lexicon::open(dir)
        .and_then(|l| l.model(&name))
        .map_err(|e| anyhow!("{}: {e}", path.display()))
}

/// Whether `text` is a lexicon's own file (`enact.lexicon-verb`), not a bare verb model.
pub fn is_lexicon_file(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text).is_ok_and(|v| {
        v.get("format").and_then(|f| f.as_str()) == Some(enact_teach::lexicon::FORMAT)
    })
}

/// Writes a file atomically: a temporary file in the same folder, synced, then renamed over the
/// target. A crash leaves either the old file or the new one, never half of either.
pub fn write_atomic(path: &Path, contents: &str) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    // Temporary files are created private; the result is an ordinary file for its owner's group.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    tmp.write_all(contents.as_bytes())
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.persist(path)
        .map_err(|e| anyhow!("cannot replace {}: {}", path.display(), e.error))?;
    Ok(())
}
