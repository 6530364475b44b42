//! Helpers shared by the world tests.
#![allow(dead_code)]

use enact_worlds::fluents::Extractor;
use enact_worlds::{Scenario, Vocabulary};
use std::path::{Path, PathBuf};

pub fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

/// Every shipped scenario file, sorted.
pub fn shipped() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&scenarios_dir(), &mut out);
    out.sort();
    out
}

pub fn load(path: &Path) -> Scenario {
    Scenario::parse(&std::fs::read_to_string(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The true fluents of a state, rendered over object names.
pub fn true_fluents(
    x: &Extractor,
    v: &Vocabulary,
    prev: Option<&[f64]>,
    cur: &[f64],
) -> Vec<String> {
    x.extract(prev, cur)
        .unwrap()
        .into_iter()
        .map(|i| x.render(i, v))
        .collect()
}

/// A scenario from inline TOML.
pub fn scenario(text: &str) -> Scenario {
    Scenario::parse(text).unwrap()
}
