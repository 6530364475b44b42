//! Labels, compressed traces, containment and lifting.

use crate::bitset::BitSet;
use crate::error::VfsmError;
use crate::vocab::{Atom, Proposition, Signature};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The three-valued judgement of a trace: what the teacher says of a whole trace, and what the
/// tracker says of a trace so far ([`crate::Outcome`] is the same type). The one label type of
/// the system; the WIT contracts' copies convert to and from it at the host's and the plugins'
/// edges (`From`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Label {
    /// The verb was carried out.
    Success,
    /// The verb was partly carried out.
    Incomplete,
    /// The verb's meaning was violated.
    Violation,
}

impl fmt::Display for Label {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Label::Success => "success",
            Label::Incomplete => "incomplete",
            Label::Violation => "violation",
        })
    }
}

impl FromStr for Label {
    type Err = VfsmError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "success" => Ok(Label::Success),
            "incomplete" => Ok(Label::Incomplete),
            "violation" => Ok(Label::Violation),
            other => Err(VfsmError::Syntax {
                text: other.into(),
                reason: "a label is `success`, `incomplete` or `violation`".into(),
            }),
        }
    }
}

/// One trace as written in a `.json` file or on one line of a `.jsonl` file:
/// `{"label": "success", "states": [["InFrontOf(Robot,Target)", ...], ...]}`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraceRecord {
    /// The teacher's label; required for learning, ignored for checking.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<Label>,
    /// The propositions true at each step.
    pub states: Vec<Vec<String>>,
    /// Free text for the reader of the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comment: Option<String>,
}

/// Parses JSON Lines of traces; blank lines and lines starting with `#` are skipped. Returns
/// each record with its 1-based line number, or the line number and message of the first bad
/// line.
pub fn parse_jsonl(text: &str) -> Result<Vec<(usize, TraceRecord)>, (usize, String)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let record = serde_json::from_str(trimmed).map_err(|e| (i + 1, e.to_string()))?;
        out.push((i + 1, record));
    }
    Ok(out)
}

/// A sequence of relational states with no state equal to its predecessor.
///
/// The model keeps the order of stages, not their duration, so repeats are dropped on
/// construction.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Trace {
    states: Vec<BitSet>,
}

impl Trace {
    /// Builds a compressed trace from any sequence of relational states.
    pub fn new<I: IntoIterator<Item = BitSet>>(states: I) -> Self {
        let mut out: Vec<BitSet> = Vec::new();
        for s in states {
            if out.last() != Some(&s) {
                out.push(s);
            }
        }
        Trace { states: out }
    }

    /// The compressed states.
    pub fn states(&self) -> &[BitSet] {
        &self.states
    }

    /// Number of compressed states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether the trace has no states.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Whether `self` contains `inner`: `inner` is strictly shorter and some contiguous window of
    /// `self` is, step by step, a superset of `inner` (`vfsm.md`, Containment).
    pub fn contains(&self, inner: &Trace) -> bool {
        let (a, b) = (&self.states, &inner.states);
        if b.len() >= a.len() {
            return false;
        }
        (0..=a.len() - b.len()).any(|i| b.iter().zip(&a[i..]).all(|(bj, aij)| bj.is_subset(aij)))
    }

    /// Whether `self` is equal to `inner` or contains it: `inner` already explains `self`.
    pub fn is_explained_by(&self, inner: &Trace) -> bool {
        self == inner || self.contains(inner)
    }
}

/// An assignment of one object to each role of a signature.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Binding {
    /// `objects[r]` is the object bound to role `r`.
    pub objects: Vec<String>,
}

impl Binding {
    /// Parses `Robot=robot,Target=goal` against a signature; every role must be bound once.
    pub fn parse(text: &str, signature: &Signature) -> Result<Binding, VfsmError> {
        let mut objects: Vec<Option<String>> = vec![None; signature.roles.len()];
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((role, object)) = part.split_once('=') else {
                return Err(VfsmError::Syntax {
                    text: text.into(),
                    reason: format!("`{part}` is not `Role=object`"),
                });
            };
            let r = signature
                .role_index(role.trim())
                .ok_or_else(|| VfsmError::UnknownRole {
                    role: role.trim().into(),
                    proposition: text.into(),
                    signature: signature.to_string(),
                })?;
            objects[r] = Some(object.trim().to_string());
        }
        let objects = objects
            .into_iter()
            .enumerate()
            .map(|(r, o)| {
                o.ok_or_else(|| VfsmError::Syntax {
                    text: text.into(),
                    reason: format!("role `{}` is not bound", signature.roles[r]),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Binding { objects })
    }

    /// Lifts ground fluents to role-level propositions: keeps the fluents whose arguments are all
    /// bound and rewrites objects as roles. An object bound to several roles yields every reading.
    pub fn lift<'a>(&self, ground: impl IntoIterator<Item = &'a Atom>) -> Vec<Proposition> {
        let mut out = Vec::new();
        for atom in ground {
            let choices: Vec<Vec<u16>> = atom
                .args
                .iter()
                .map(|obj| {
                    self.objects
                        .iter()
                        .enumerate()
                        .filter(|(_, o)| *o == obj)
                        .map(|(r, _)| r as u16)
                        .collect()
                })
                .collect();
            if choices.iter().any(Vec::is_empty) {
                continue;
            }
            // Cartesian product of the role choices; one reading for injective bindings.
            let mut readings: Vec<Vec<u16>> = vec![Vec::new()];
            for options in &choices {
                readings = readings
                    .into_iter()
                    .flat_map(|prefix| {
                        options.iter().map(move |&r| {
                            let mut next = prefix.clone();
                            next.push(r);
                            next
                        })
                    })
                    .collect();
            }
            out.extend(readings.into_iter().map(|roles| Proposition {
                predicate: atom.predicate.clone(),
                roles,
            }));
        }
        out
    }

    /// Renders as `Role=object,...`.
    pub fn display(&self, signature: &Signature) -> String {
        signature
            .roles
            .iter()
            .zip(&self.objects)
            .map(|(r, o)| format!("{r}={o}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(states: &[&[u32]]) -> Trace {
        Trace::new(
            states
                .iter()
                .map(|s| BitSet::from_indices(s.iter().copied())),
        )
    }

    #[test]
    fn compresses_repeats() {
        assert_eq!(t(&[&[1], &[1], &[2], &[2], &[1]]).len(), 3);
    }

    #[test]
    fn containment_is_windowed_superset() {
        let long = t(&[&[0], &[1, 2], &[2, 3], &[4]]);
        assert!(long.contains(&t(&[&[1], &[3]])));
        assert!(!long.contains(&t(&[&[1], &[4]])), "not contiguous");
        assert!(!long.contains(&long), "strictly shorter");
        assert!(long.is_explained_by(&long));
    }

    #[test]
    fn lifts_under_binding() {
        let sig = Signature::parse("deliver(Robot,Object,Target)").unwrap();
        let b = Binding::parse("Robot=r, Object=block2, Target=goal", &sig).unwrap();
        let ground: Vec<Atom> = [
            "InFrontOf(r,block2)",
            "InFrontOf(r,block1)",
            "At(block2,goal)",
        ]
        .iter()
        .map(|s| Atom::parse(s).unwrap())
        .collect();
        let lifted = b.lift(&ground);
        assert_eq!(lifted.len(), 2);
        assert_eq!(lifted[0].roles, vec![0, 1]);
        assert_eq!(lifted[1].roles, vec![1, 2]);
    }
}
