//! Compiled components kept on disk, so that no command compiles the same component twice.
//!
//! Compiling a component with cranelift is most of the cost of loading it (seconds for the
//! built-in worlds), far more than any command's own work. The first load of a component
//! compiles it and saves its machine code as `<sha-256 of the wasm>-<engine>.cwasm` in the cache
//! folder; every later load, in any process, maps that file instead. The name holds both the
//! content and the engine's configuration (wasmtime's compatibility hash), so a changed plugin
//! or another engine is compiled afresh, and wasmtime checks the file against the engine again
//! when it loads it: a stale, foreign or damaged file is compiled over, never run.
//!
//! Loading machine code runs it as native code, so the folder must be the user's own: it is
//! created private (mode 0700), and a folder or file another user could have written is not
//! used (the component is then compiled in memory, as without a cache).

use sha2::{Digest, Sha256};
use std::hash::{Hash, Hasher};
use std::io::Write;
use std::path::{Path, PathBuf};
use wasmtime::component::Component;
use wasmtime::Engine;

/// The environment variable naming the cache folder; set to the empty string it turns the cache
/// off.
pub const CACHE_DIR_VAR: &str = "ENACT_CACHE_DIR";

/// A component's SHA-256: its name in the disk cache and in a runtime's memory.
pub type ContentHash = [u8; 32];

/// The SHA-256 of a component's bytes.
pub fn content_hash(bytes: &[u8]) -> ContentHash {
    Sha256::digest(bytes).into()
}

/// A folder of compiled components (see the module's documentation).
#[derive(Clone, Debug)]
pub struct DiskCache {
    dir: PathBuf,
}

/// How a component came to be loaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// Mapped from the disk cache.
    Cache,
    /// Compiled now (and saved to the cache, if there is one).
    Compiled,
}

impl DiskCache {
    /// The user's cache: `$ENACT_CACHE_DIR` if set (the empty string: none), else
    /// `enact/components` in the platform's cache folder (`~/.cache` on Linux).
    pub fn from_env() -> Option<DiskCache> {
        match std::env::var_os(CACHE_DIR_VAR) {
            Some(dir) if dir.is_empty() => None,
            Some(dir) => Some(DiskCache::at(PathBuf::from(dir))),
            None => dirs::cache_dir().map(|d| DiskCache::at(d.join("enact").join("components"))),
        }
    }

    /// A cache in `dir` (created on first use).
    pub fn at(dir: PathBuf) -> DiskCache {
        DiskCache { dir }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file that holds `bytes` compiled by `engine`.
    pub fn path_for(&self, engine: &Engine, bytes: &[u8]) -> PathBuf {
        self.path_of(engine, &content_hash(bytes))
    }

    /// The file that holds the component of SHA-256 `content` compiled by `engine`.
    fn path_of(&self, engine: &Engine, content: &ContentHash) -> PathBuf {
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        engine.precompile_compatibility_hash().hash(&mut hasher);
        let hex: String = content.iter().map(|b| format!("{b:02x}")).collect();
        self.dir
            .join(format!("{hex}-{:016x}.cwasm", hasher.finish()))
    }

    /// `bytes` compiled by `engine`: mapped from the cache when it holds them, else compiled and
    /// saved. Failures of the cache itself are logged and cost only the compilation.
    pub(crate) fn load_or_compile(
        &self,
        engine: &Engine,
        plugin: &str,
        bytes: &[u8],
        content: &ContentHash,
    ) -> wasmtime::Result<(Component, Origin)> {
        let path = self.path_of(engine, content);
        let trusted = match self.prepare() {
            Ok(()) => true,
            Err(reason) => {
                tracing::warn!(
                    "not using the component cache {}: {reason}; compiling `{plugin}` in memory",
                    self.dir.display()
                );
                false
            }
        };
        if trusted && private_file(&path) {
            // SAFETY: the file was written by `save` below from `Component::serialize`, in a
            // folder and as a file that only this user can write (checked above), and wasmtime
            // checks its header and its engine's compatibility before using it; a file that
            // fails those checks is compiled over below.
            #[allow(unsafe_code)]
            let cached = unsafe { Component::deserialize_file(engine, &path) };
            match cached {
                Ok(component) => return Ok((component, Origin::Cache)),
                Err(e) => tracing::info!(
                    "recompiling `{plugin}`: its cached form {} does not fit this engine ({e})",
                    path.display()
                ),
            }
        }
        tracing::info!("compiling `{plugin}` (once; later runs load it from the cache)");
        let component = Component::new(engine, bytes)?;
        if trusted {
            if let Err(e) = component
                .serialize()
                .map_err(std::io::Error::other)
                .and_then(|compiled| save(&path, &compiled))
            {
                tracing::warn!("could not cache `{plugin}` in {}: {e}", path.display());
            }
        }
        Ok((component, Origin::Compiled))
    }

    /// Creates the folder private to this user, or checks that an existing one is.
    fn prepare(&self) -> Result<(), String> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::{DirBuilderExt, MetadataExt};
            if !self.dir.is_dir() {
                if let Some(parent) = self.dir.parent() {
                    std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
                }
                match std::fs::DirBuilder::new().mode(0o700).create(&self.dir) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                    Err(e) => return Err(e.to_string()),
                }
            }
            let meta = std::fs::symlink_metadata(&self.dir).map_err(|e| e.to_string())?;
            if !meta.is_dir() {
                return Err("it is not a folder".into());
            }
            if meta.uid() != rustix::process::geteuid().as_raw() {
                return Err("another user owns it".into());
            }
            if meta.mode() & 0o022 != 0 {
                return Err("other users may write to it (it should be mode 0700)".into());
            }
            Ok(())
        }
        #[cfg(not(unix))]
        {
            std::fs::create_dir_all(&self.dir).map_err(|e| e.to_string())
        }
    }
}

/// Whether `path` is a regular file (not a link) that only this user could have written.
fn private_file(path: &Path) -> bool {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        meta.is_file()
            && meta.uid() == rustix::process::geteuid().as_raw()
            && meta.mode() & 0o022 == 0
    }
    #[cfg(not(unix))]
    {
        meta.is_file()
    }
}

/// Writes `compiled` to `path` whole or not at all (a temporary file renamed over it), so a
/// process killed while saving, or two saving at once, never leave half a file under its name.
fn save(path: &Path, compiled: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut file = tempfile::Builder::new()
        .prefix(".partial-")
        .tempfile_in(dir)?;
    file.write_all(compiled)?;
    file.as_file().sync_all()?;
    file.persist(path).map_err(|e| e.error)?;
    Ok(())
}
