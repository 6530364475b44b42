//! The baselines of Section VI, as `../shared/spec/vfsm.md` fixes them: the maximum-likelihood
//! model after Kollar et al. 2010 ([`ml`]) and apprenticeship learning by inverse RL after
//! Abbeel & Ng 2004 ([`irl`]). Both see the same lifted relations as the VFSM.

pub mod irl;
pub mod ml;

use std::collections::HashMap;

/// A growing vocabulary of relation names (the features both baselines use).
#[derive(Clone, Debug, Default)]
pub struct Features {
    /// Name to index.
    pub index: HashMap<String, usize>,
    /// Index to name.
    pub names: Vec<String>,
}

impl Features {
    /// The index of a relation, adding it if new.
    pub fn intern(&mut self, name: &str) -> usize {
        if let Some(&i) = self.index.get(name) {
            return i;
        }
        self.names.push(name.to_string());
        self.index.insert(name.to_string(), self.names.len() - 1);
        self.names.len() - 1
    }

    /// How many there are.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}
