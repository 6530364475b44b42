//! zenoh credentials for a coordinator (a run or a distributed experiment) and the processes it
//! starts: the user's `user:password` file plus one secret made for this coordinator's own
//! local processes, in a private copy that lives as long as the coordinator.

use crate::CosimError;
use std::path::Path;
use std::process::Command;

/// The user name of a coordinator's own local processes.
pub const LOCAL_USER: &str = "enact-local";

/// A coordinator's accepted credentials, and its local processes' own.
pub struct Credentials {
    dictionary: tempfile::NamedTempFile,
    secret: String,
}

/// A secret no other process can guess from outside (hashed with the process's random keys).
pub fn local_secret() -> String {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_u32(std::process::id());
    format!("{:016x}", h.finish())
}

impl Credentials {
    /// The users of `users` (`user:password` lines) and a fresh local secret.
    pub fn with_local(users: &Path) -> Result<Credentials, CosimError> {
        use std::io::Write;
        let text =
            enact_host::files::read_text_bounded(users, 1 << 20).map_err(|e| CosimError::Io {
                what: format!("cannot read {}", users.display()),
                source: e,
            })?;
        let written = |e| CosimError::Io {
            what: "cannot write a credentials file".into(),
            source: e,
        };
        let secret = local_secret();
        let mut dictionary = tempfile::NamedTempFile::new().map_err(written)?;
        writeln!(dictionary, "{}", text.trim_end())
            .and_then(|_| writeln!(dictionary, "{LOCAL_USER}:{secret}"))
            .map_err(written)?;
        Ok(Credentials { dictionary, secret })
    }

    /// The file zenoh's router reads the accepted credentials from.
    pub fn dictionary(&self) -> &Path {
        self.dictionary.path()
    }

    /// Gives a local process the local credentials (`--user`, and the password in its
    /// environment, never on its command line).
    pub fn hand_to(&self, command: &mut Command) {
        command
            .args(["--user", LOCAL_USER])
            .env("ENACT_ZENOH_PASSWORD", &self.secret);
    }
}
