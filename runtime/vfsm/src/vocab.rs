//! Atoms, verb signatures and the proposition table that interns role-level propositions.

use crate::bitset::BitSet;
use crate::error::VfsmError;
use std::collections::HashMap;
use std::fmt;

/// A predicate applied to named arguments, as written: `InFrontOf(robot, block2)`.
///
/// Arguments are object names for ground fluents and role names for role-level propositions.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Atom {
    /// The predicate, for example `InFrontOf`.
    pub predicate: String,
    /// The arguments in order.
    pub args: Vec<String>,
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_' || c == '-' || c == '.'
}

fn check_name(name: &str, text: &str, what: &str) -> Result<(), VfsmError> {
    if name.is_empty() || !name.chars().all(is_name_char) {
        return Err(VfsmError::Syntax {
            text: text.to_string(),
            reason: format!("`{name}` is not a valid {what} (letters, digits, `_`, `-`, `.`)"),
        });
    }
    Ok(())
}

impl Atom {
    /// Parses `Name(a, b)`, `Name()` or a bare `Name` (arity zero).
    pub fn parse(text: &str) -> Result<Atom, VfsmError> {
        let trimmed = text.trim();
        let (predicate, args) = match trimmed.find('(') {
            None => (trimmed, Vec::new()),
            Some(open) => {
                let Some(inner) = trimmed[open + 1..].strip_suffix(')') else {
                    return Err(VfsmError::Syntax {
                        text: text.to_string(),
                        reason: "missing closing `)`".into(),
                    });
                };
                let inner = inner.trim();
                let args = if inner.is_empty() {
                    Vec::new()
                } else {
                    inner.split(',').map(|a| a.trim().to_string()).collect()
                };
                (trimmed[..open].trim(), args)
            }
        };
        check_name(predicate, text, "predicate name")?;
        for arg in &args {
            check_name(arg, text, "argument")?;
        }
        Ok(Atom {
            predicate: predicate.to_string(),
            args,
        })
    }
}

impl fmt::Display for Atom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}({})", self.predicate, self.args.join(","))
    }
}

/// A verb's lexical form and its ordered roles: `deliver(Robot, Object, Target)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Signature {
    /// The verb's name, for example `go-via`.
    pub name: String,
    /// The role names in order.
    pub roles: Vec<String>,
}

impl Signature {
    /// Parses `go(Robot,Target)`. Roles must be distinct.
    pub fn parse(text: &str) -> Result<Signature, VfsmError> {
        let atom = Atom::parse(text)?;
        for (i, role) in atom.args.iter().enumerate() {
            if atom.args[..i].contains(role) {
                return Err(VfsmError::Syntax {
                    text: text.to_string(),
                    reason: format!("role `{role}` appears twice"),
                });
            }
        }
        Ok(Signature {
            name: atom.predicate,
            roles: atom.args,
        })
    }

    /// The index of a role by name.
    pub fn role_index(&self, role: &str) -> Option<usize> {
        self.roles.iter().position(|r| r == role)
    }

    /// Reads a role-level atom such as `At(Robot,Target)` as a proposition over this
    /// signature's roles.
    pub fn proposition(&self, atom: &Atom) -> Result<Proposition, VfsmError> {
        let roles = atom
            .args
            .iter()
            .map(|name| {
                self.role_index(name)
                    .map(|i| i as u16)
                    .ok_or_else(|| VfsmError::UnknownRole {
                        role: name.clone(),
                        proposition: atom.to_string(),
                        signature: self.to_string(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Proposition {
            predicate: atom.predicate.clone(),
            roles,
        })
    }
}

impl fmt::Display for Signature {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}({})", self.name, self.roles.join(","))
    }
}

/// A role-level proposition: a predicate over role indices of one signature.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Proposition {
    /// The predicate name.
    pub predicate: String,
    /// Role indices into the verb's signature.
    pub roles: Vec<u16>,
}

/// Interns role-level propositions of one verb to dense indices, so that relational states are
/// bitsets. Also remembers each predicate's arity, so that a proposition used with two arities
/// is refused.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PropositionTable {
    props: Vec<Proposition>,
    index: HashMap<Proposition, u32>,
    arity: HashMap<String, usize>,
}

impl PropositionTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of interned propositions.
    pub fn len(&self) -> usize {
        self.props.len()
    }

    /// Whether no proposition is interned.
    pub fn is_empty(&self) -> bool {
        self.props.is_empty()
    }

    /// The proposition at `index`.
    pub fn get(&self, index: u32) -> Option<&Proposition> {
        self.props.get(index as usize)
    }

    /// The index of a proposition, if interned.
    pub fn lookup(&self, prop: &Proposition) -> Option<u32> {
        self.index.get(prop).copied()
    }

    /// Interns a proposition, checking its predicate's arity against earlier uses.
    pub fn intern(&mut self, prop: Proposition) -> Result<u32, VfsmError> {
        if let Some(&i) = self.index.get(&prop) {
            return Ok(i);
        }
        match self.arity.get(&prop.predicate) {
            Some(&expected) if expected != prop.roles.len() => {
                return Err(VfsmError::ArityMismatch {
                    predicate: prop.predicate.clone(),
                    expected,
                    found: prop.roles.len(),
                })
            }
            _ => {}
        }
        self.arity.insert(prop.predicate.clone(), prop.roles.len());
        let i = u32::try_from(self.props.len()).map_err(|_| VfsmError::TooManyPropositions)?;
        self.props.push(prop.clone());
        self.index.insert(prop, i);
        Ok(i)
    }

    /// Interns a role-level atom such as `At(Robot,Target)` against a signature.
    pub fn intern_atom(&mut self, atom: &Atom, signature: &Signature) -> Result<u32, VfsmError> {
        let roles =
            atom.args
                .iter()
                .map(|name| {
                    signature.role_index(name).map(|i| i as u16).ok_or_else(|| {
                        VfsmError::UnknownRole {
                            role: name.clone(),
                            proposition: atom.to_string(),
                            signature: signature.to_string(),
                        }
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
        self.intern(Proposition {
            predicate: atom.predicate.clone(),
            roles,
        })
    }

    /// Parses and interns a relational state written as role-level proposition strings.
    pub fn parse_state<S: AsRef<str>>(
        &mut self,
        props: &[S],
        signature: &Signature,
    ) -> Result<BitSet, VfsmError> {
        let mut set = BitSet::new();
        for text in props {
            let atom = Atom::parse(text.as_ref())?;
            set.insert(self.intern_atom(&atom, signature)?);
        }
        Ok(set)
    }

    /// Parses and interns a whole trace of relational states, parsing each distinct string once
    /// (a long recorded journey repeats the same few propositions at every step).
    pub fn parse_states<S: AsRef<str>>(
        &mut self,
        states: &[Vec<S>],
        signature: &Signature,
    ) -> Result<Vec<BitSet>, VfsmError> {
        let mut parsed: HashMap<&str, u32, rustc_hash::FxBuildHasher> = HashMap::default();
        let mut sets = Vec::with_capacity(states.len());
        for state in states {
            let mut set = BitSet::new();
            for text in state {
                let text = text.as_ref();
                let index = match parsed.get(text) {
                    Some(&index) => index,
                    None => {
                        let index = self.intern_atom(&Atom::parse(text)?, signature)?;
                        parsed.insert(text, index);
                        index
                    }
                };
                set.insert(index);
            }
            sets.push(set);
        }
        Ok(sets)
    }

    /// Like [`parse_state`](Self::parse_state) but never grows the table: propositions this verb
    /// has never seen cannot match any edge, so they are dropped. Unknown roles are still errors.
    pub fn parse_state_known<S: AsRef<str>>(
        &self,
        props: &[S],
        signature: &Signature,
    ) -> Result<BitSet, VfsmError> {
        let mut scratch = self.clone();
        let before = scratch.len();
        let set = scratch.parse_state(props, signature)?;
        Ok(set.iter().filter(|&i| (i as usize) < before).collect())
    }

    /// Every interned proposition, in index order.
    pub fn propositions(&self) -> &[Proposition] {
        &self.props
    }

    /// Renders a proposition over the signature's role names.
    pub fn render(&self, index: u32, signature: &Signature) -> String {
        match self.get(index) {
            None => format!("#{index}"),
            Some(p) => {
                let args: Vec<&str> = p
                    .roles
                    .iter()
                    .map(|&r| signature.roles.get(r as usize).map_or("?", |s| s.as_str()))
                    .collect();
                format!("{}({})", p.predicate, args.join(","))
            }
        }
    }

    /// Renders a relational state as sorted proposition strings.
    pub fn render_set(&self, set: &BitSet, signature: &Signature) -> Vec<String> {
        let mut out: Vec<String> = set.iter().map(|i| self.render(i, signature)).collect();
        out.sort();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_atoms() {
        let a = Atom::parse(" InFrontOf( Robot , Target ) ").unwrap();
        assert_eq!(a.predicate, "InFrontOf");
        assert_eq!(a.args, vec!["Robot", "Target"]);
        assert_eq!(Atom::parse("Moving").unwrap().args.len(), 0);
        assert!(Atom::parse("At(Robot").is_err());
        assert!(Atom::parse("At(Robot,)").is_err());
    }

    #[test]
    fn refuses_unknown_roles_and_arity_changes() {
        let sig = Signature::parse("go(Robot,Target)").unwrap();
        let mut table = PropositionTable::new();
        table.parse_state(&["At(Robot,Target)"], &sig).unwrap();
        assert!(matches!(
            table.parse_state(&["At(Robot,Ghost)"], &sig),
            Err(VfsmError::UnknownRole { .. })
        ));
        assert!(matches!(
            table.parse_state(&["At(Robot)"], &sig),
            Err(VfsmError::ArityMismatch { .. })
        ));
        assert!(Signature::parse("go(R,R)").is_err());
    }
}
