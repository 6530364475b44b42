//! Where a replaceable part of the system runs.

use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// Where a replaceable part runs (a verb learner, a world and its relations, a baseline): linked
/// into the binary, or as its WebAssembly component in the sandbox. Both give the same results
/// (tested); native is faster, the component is what a user's plugin replaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// Linked into the binary.
    Native,
    /// As a WebAssembly component.
    Wasm,
}

impl FromStr for Engine {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "native" => Ok(Engine::Native),
            "wasm" => Ok(Engine::Wasm),
            other => Err(format!("unknown engine `{other}` (native or wasm)")),
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Engine::Native => "native",
            Engine::Wasm => "wasm",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_engine_reads_back_as_it_is_shown() {
        for e in [Engine::Native, Engine::Wasm] {
            assert_eq!(e.to_string().parse::<Engine>(), Ok(e));
        }
        assert!("component".parse::<Engine>().is_err());
    }
}
