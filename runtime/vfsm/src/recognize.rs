//! Recognition: which verbs a trace of ground fluents completes, violates or leaves incomplete,
//! under which binding, and at which step. (The paper leaves recognition as future work.)

use crate::bitset::BitSet;
use crate::error::VfsmError;
use crate::machine::Outcome;
use crate::model::VerbModel;
use crate::trace::Binding;
use crate::vocab::{Atom, Proposition};

/// What one verb made of a trace under one binding.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Recognition {
    /// Objects bound to the verb's roles.
    pub binding: Binding,
    /// The outcome at the end of the trace (success and violation are absorbing).
    pub outcome: Outcome,
    /// The first step (0-based, in the uncompressed trace) at which the outcome was reached;
    /// `None` for incomplete.
    pub step: Option<usize>,
}

/// Default bound on the number of bindings tried.
pub const DEFAULT_BINDING_LIMIT: usize = 100_000;

/// The objects named in a ground trace, in order of first appearance.
pub fn objects_of(steps: &[Vec<Atom>]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for atom in steps.iter().flatten() {
        for arg in &atom.args {
            if !out.contains(arg) {
                out.push(arg.clone());
            }
        }
    }
    out
}

/// Every injective assignment of `objects` to the verb's roles.
pub fn candidate_bindings(
    model: &VerbModel,
    objects: &[String],
    limit: usize,
) -> Result<Vec<Binding>, VfsmError> {
    let k = model.signature().roles.len();
    let n = objects.len();
    let count: u128 = if k > n {
        0
    } else {
        ((n - k + 1)..=n).map(|x| x as u128).product()
    };
    if count > limit as u128 {
        return Err(VfsmError::TooManyBindings {
            count,
            objects: n,
            signature: model.signature().to_string(),
            limit,
        });
    }
    let mut out = Vec::new();
    let mut chosen: Vec<usize> = Vec::new();
    fn rec(
        k: usize,
        n: usize,
        chosen: &mut Vec<usize>,
        objects: &[String],
        out: &mut Vec<Binding>,
    ) {
        if chosen.len() == k {
            out.push(Binding {
                objects: chosen.iter().map(|&i| objects[i].clone()).collect(),
            });
            return;
        }
        for i in 0..n {
            if !chosen.contains(&i) {
                chosen.push(i);
                rec(k, n, chosen, objects, out);
                chosen.pop();
            }
        }
    }
    rec(k, n, &mut chosen, objects, &mut out);
    Ok(out)
}

/// Something that tracks relational states through a verb machine: a [`VerbModel`] here, or a
/// verb held by a plugin in the runtime.
pub trait VerbTracking {
    /// What can go wrong.
    type Error;
    /// The active set before any observation.
    fn initial(&mut self) -> Result<Vec<u32>, Self::Error>;
    /// The active set after observing `observed` (role-level propositions).
    fn step(&mut self, active: &[u32], observed: &[Proposition]) -> Result<Vec<u32>, Self::Error>;
    /// The outcome of an active set.
    fn outcome(&mut self, active: &[u32]) -> Result<Outcome, Self::Error>;
}

impl VerbTracking for &VerbModel {
    type Error = std::convert::Infallible;
    fn initial(&mut self) -> Result<Vec<u32>, Self::Error> {
        Ok(self.machine().initial().to_vec())
    }
    fn step(&mut self, active: &[u32], observed: &[Proposition]) -> Result<Vec<u32>, Self::Error> {
        let set: BitSet = observed
            .iter()
            .filter_map(|p| self.table().lookup(p))
            .collect();
        Ok(self
            .machine()
            .step(active, &set, self.match_mode())
            .to_vec())
    }
    fn outcome(&mut self, active: &[u32]) -> Result<Outcome, Self::Error> {
        Ok(self.machine().outcome(active))
    }
}

/// Tracks a ground trace under one binding, skipping repeated relational states.
pub fn track_ground<T: VerbTracking>(
    tracker: &mut T,
    steps: &[Vec<Atom>],
    binding: &Binding,
) -> Result<Recognition, T::Error> {
    let mut active = tracker.initial()?;
    let mut previous: Option<Vec<Proposition>> = None;
    let mut first_success = None;
    for (i, atoms) in steps.iter().enumerate() {
        let mut observed = binding.lift(atoms);
        observed.sort();
        observed.dedup();
        if previous.as_ref() != Some(&observed) {
            active = tracker.step(&active, &observed)?;
            previous = Some(observed);
        }
        match tracker.outcome(&active)? {
            // Violation is absorbing and wins: nothing later can change it.
            Outcome::Violation => {
                return Ok(Recognition {
                    binding: binding.clone(),
                    outcome: Outcome::Violation,
                    step: Some(i),
                })
            }
            Outcome::Success if first_success.is_none() => first_success = Some(i),
            _ => {}
        }
    }
    Ok(Recognition {
        binding: binding.clone(),
        outcome: tracker.outcome(&active)?,
        step: first_success,
    })
}

/// Tracks a ground trace under one binding.
pub fn recognize_with(model: &VerbModel, steps: &[Vec<Atom>], binding: &Binding) -> Recognition {
    match track_ground(&mut &*model, steps, binding) {
        Ok(r) => r,
        Err(never) => match never {},
    }
}

/// Tracks a ground trace under the given binding, or under every binding of the trace's objects,
/// and returns the results best first: successes by step, then violations by step, then
/// incomplete.
pub fn recognize(
    model: &VerbModel,
    steps: &[Vec<Atom>],
    binding: Option<&Binding>,
    limit: usize,
) -> Result<Vec<Recognition>, VfsmError> {
    let bindings = match binding {
        Some(b) => vec![b.clone()],
        None => candidate_bindings(model, &objects_of(steps), limit)?,
    };
    let mut out: Vec<Recognition> = bindings
        .iter()
        .map(|b| recognize_with(model, steps, b))
        .collect();
    out.sort_by_key(|r| (r.outcome, r.step));
    Ok(out)
}
