//! The components a binary ships inside itself, registered once by that binary.
//!
//! The `enact` binary registers `enact-builtin-plugins`' list when it starts; the libraries
//! that load a built-in component by name (teaching, co-simulation) find it here instead of
//! depending on the crate whose build script compiles the components. So they compile while
//! that nested build still runs, and a clean build no longer ends with them alone on one core
//! (docs/build.md). A library user who never registers a list gets a clear error naming the
//! component, not a missing symbol.

use std::sync::OnceLock;

/// A plugin component that ships inside the binary.
#[derive(Clone, Copy, Debug)]
pub struct Builtin {
    /// The name users give it (`--plugin verb-learner`).
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// The component.
    pub wasm: &'static [u8],
}

static REGISTERED: OnceLock<&'static [Builtin]> = OnceLock::new();

/// Registers the binary's built-in components. The first list registered stays for the
/// process; registering the same list again (as every test of a test binary may) does nothing.
pub fn register(list: &'static [Builtin]) {
    let kept = REGISTERED.get_or_init(|| list);
    if !std::ptr::eq(*kept, list) {
        tracing::warn!("a second list of built-in components was registered and ignored");
    }
}

/// Every registered built-in component (none before [`register`]).
pub fn registered() -> &'static [Builtin] {
    REGISTERED.get().copied().unwrap_or(&[])
}

/// A registered built-in component by name.
pub fn find(name: &str) -> Option<&'static Builtin> {
    registered().iter().find(|b| b.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    static LIST: [Builtin; 2] = [
        Builtin {
            name: "one",
            description: "the first",
            wasm: b"\0asm",
        },
        Builtin {
            name: "two",
            description: "the second",
            wasm: b"\0asm",
        },
    ];
    static OTHER: [Builtin; 1] = [Builtin {
        name: "three",
        description: "never registered",
        wasm: b"\0asm",
    }];

    #[test]
    fn the_first_list_registered_is_found_by_name() {
        register(&LIST);
        register(&LIST);
        register(&OTHER);
        assert_eq!(registered().len(), 2);
        assert_eq!(find("two").map(|b| b.description), Some("the second"));
        assert!(find("three").is_none());
    }
}
