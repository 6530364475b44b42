//! Worlds and relation extractors as the executor uses them: the traits, and `enact-worlds`
//! linked natively. Their components implement the same traits in `enact-components`; both give
//! the same bits (`enact-worlds` is deterministic across platforms).

use crate::ExecError;
use enact_vfsm::BitSet;
use enact_worlds::fluents::{Extractor, GroundFluent};
use enact_worlds::{Scenario, Vocabulary, WorldKind};
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// A world to act in or to simulate.
pub trait WorldSim {
    /// The scenario's vocabulary.
    fn vocabulary(&mut self) -> Result<Vocabulary, ExecError>;
    /// The start state.
    fn reset(&mut self, seed: u64) -> Result<Vec<f64>, ExecError>;
    /// One action; pure given the scenario.
    fn step(&mut self, state: &[f64], action: u32, seed: u64) -> Result<Vec<f64>, ExecError>;
}

/// A relation extractor.
pub trait Relations {
    /// The ground fluents it reports, for a world.
    fn declare(&mut self, vocabulary: &Vocabulary) -> Result<Vec<GroundFluent>, ExecError>;
    /// The true fluents (indices into the declared list).
    fn extract(&mut self, previous: Option<&[f64]>, current: &[f64]) -> Result<BitSet, ExecError>;
}

/// `enact-worlds` linked natively.
pub struct NativeWorld {
    /// The scenario.
    pub scenario: Scenario,
    /// The steps of this scenario already simulated in the process (deterministic worlds only).
    memo: Option<Arc<StepMemo>>,
}

impl NativeWorld {
    /// The scenario's world, its steps remembered across the process when the world is
    /// deterministic: an experiment runs each 3D scenario dozens of times from the same start
    /// state (every trajectory, every learner), and A* meets the same world steps every time.
    pub fn new(scenario: Scenario) -> NativeWorld {
        let memo = (scenario.world == WorldKind::ThreeD).then(|| StepMemo::of(&scenario));
        NativeWorld { scenario, memo }
    }

    /// How many steps of this scenario the process remembers (`None`: not memoised).
    pub fn memoised_steps(&self) -> Option<usize> {
        self.memo.as_ref().map(|m| m.len())
    }

    /// The scenario's world simulating every step afresh (a benchmark measuring the world).
    pub fn unmemoised(scenario: Scenario) -> NativeWorld {
        NativeWorld {
            scenario,
            memo: None,
        }
    }
}

impl WorldSim for NativeWorld {
    fn vocabulary(&mut self) -> Result<Vocabulary, ExecError> {
        Ok(enact_worlds::vocabulary(&self.scenario))
    }
    fn reset(&mut self, seed: u64) -> Result<Vec<f64>, ExecError> {
        Ok(enact_worlds::reset(&self.scenario, seed))
    }
    fn step(&mut self, state: &[f64], action: u32, seed: u64) -> Result<Vec<f64>, ExecError> {
        let Some(memo) = &self.memo else {
            return Ok(enact_worlds::step(&self.scenario, state, action, seed)?);
        };
        // The world ignores the seed: the key leaves it out, so every seed finds the step.
        let key = crate::combined::step_key(state, action, 0);
        if let Some(next) = memo.get(key, state) {
            return Ok(next);
        }
        let next = enact_worlds::step(&self.scenario, state, action, seed)?;
        memo.insert_within(key, state, &next, MEMO_BYTES);
        Ok(next)
    }
}

/// The world steps of one deterministic scenario simulated so far in this process: a pure
/// function of (state, action), remembered. Origin states are compared in full, so a hash
/// collision cannot mislead; every memo together holds at most [`MEMO_BYTES`].
pub struct StepMemo {
    steps: Mutex<Steps>,
}

impl Drop for StepMemo {
    fn drop(&mut self) {
        MEMO_USED.fetch_sub(self.lock().bytes, Ordering::Relaxed);
    }
}

/// A remembered step: the origin state and the next state.
type Remembered = (Box<[f64]>, Box<[f64]>);

#[derive(Default)]
struct Steps {
    /// Hash of (state bits, action) to (state, next state).
    map: HashMap<u64, Remembered>,
    /// The bytes of states `map` holds.
    bytes: usize,
}

/// The most bytes of states all step memos together hold; a memo that would pass it starts
/// again empty (some 800,000 steps of a 3D scenario of six objects). At 512 MiB the `deliver`
/// memos of Figure 2's 3D curves filled and started again; with 1 GiB they do not, and those
/// curves took 126–144 s instead of 139–171 s (interleaved runs, the process at 0.99 GB).
pub const MEMO_BYTES: usize = 1 << 30;

/// The bytes of states every memo together holds.
static MEMO_USED: AtomicUsize = AtomicUsize::new(0);

/// The memos by scenario (a few dozen scenarios at most: a linear search).
static MEMOS: Mutex<Vec<(Scenario, Arc<StepMemo>)>> = Mutex::new(Vec::new());

impl StepMemo {
    /// The process's memo of a scenario, made on first use.
    fn of(scenario: &Scenario) -> Arc<StepMemo> {
        let mut memos = MEMOS.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, memo)) = memos.iter().find(|(s, _)| s == scenario) {
            return memo.clone();
        }
        let memo = Arc::new(StepMemo {
            steps: Mutex::new(Steps::default()),
        });
        memos.push((scenario.clone(), memo.clone()));
        memo
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Steps> {
        // A panic elsewhere mid-insert leaves a map of whole entries.
        self.steps.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The remembered next state from `state` of the step whose inputs hash to `key`.
    fn get(&self, key: u64, state: &[f64]) -> Option<Vec<f64>> {
        let steps = self.lock();
        match steps.map.get(&key) {
            Some((origin, next)) if **origin == *state => Some(next.to_vec()),
            _ => None,
        }
    }

    /// Remembers the step from `state` whose inputs hash to `key`, every memo together holding
    /// at most `limit` bytes of states.
    fn insert_within(&self, key: u64, state: &[f64], next: &[f64], limit: usize) {
        let bytes = (state.len() + next.len()) * std::mem::size_of::<f64>();
        let mut steps = self.lock();
        // A colliding step stays simulated every time; the first one keeps its place.
        if steps.map.contains_key(&key) {
            return;
        }
        if MEMO_USED.load(Ordering::Relaxed) + bytes > limit {
            MEMO_USED.fetch_sub(steps.bytes, Ordering::Relaxed);
            *steps = Steps::default();
        }
        steps.map.insert(key, (state.into(), next.into()));
        steps.bytes += bytes;
        MEMO_USED.fetch_add(bytes, Ordering::Relaxed);
    }

    /// How many steps the memo holds.
    pub fn len(&self) -> usize {
        self.lock().map.len()
    }

    /// Whether the memo is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The spatial relations linked natively.
#[derive(Default)]
pub struct NativeRelations {
    extractor: Option<Extractor>,
}

impl Relations for NativeRelations {
    fn declare(&mut self, vocabulary: &Vocabulary) -> Result<Vec<GroundFluent>, ExecError> {
        let x = Extractor::new(vocabulary).map_err(ExecError::Relations)?;
        let fluents = x.fluents().to_vec();
        self.extractor = Some(x);
        Ok(fluents)
    }
    fn extract(&mut self, previous: Option<&[f64]>, current: &[f64]) -> Result<BitSet, ExecError> {
        let x = self
            .extractor
            .as_ref()
            .ok_or(ExecError::RelationsNotDeclared)?;
        let indices = x.extract(previous, current).map_err(ExecError::Relations)?;
        Ok(indices.into_iter().collect())
    }
}

/// A predicate name as the `'static` string [`GroundFluent`] holds (leaked once per name).
pub fn intern(name: &str) -> &'static str {
    use std::collections::HashSet;
    use std::sync::Mutex;
    static NAMES: Mutex<Option<HashSet<&'static str>>> = Mutex::new(None);
    let mut guard = NAMES.lock().unwrap_or_else(|p| p.into_inner());
    let set = guard.get_or_insert_with(HashSet::new);
    if let Some(&n) = set.get(name) {
        return n;
    }
    let leaked: &'static str = Box::leak(name.to_string().into_boxed_str());
    set.insert(leaked);
    leaked
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(world: &str) -> Scenario {
        let (class, extra) = match world {
            "3d" => (
                "robot",
                "[[object]]\nname = \"block\"\nclass = \"block\"\nx = 0.45\ny = 0.0\n",
            ),
            _ => ("agent", ""),
        };
        Scenario::parse(&format!(
            "world = \"{world}\"\n[command]\nverb = \"go\"\nbinding = {{ Robot = \"me\" }}\n\
             [[object]]\nname = \"me\"\nclass = \"{class}\"\nx = 0.0\ny = 0.0\n\
             [[object]]\nname = \"wall\"\nclass = \"{}\"\nx = 0.0\ny = 0.9\n{extra}",
            if world == "3d" { "wall" } else { "obstacle" }
        ))
        .expect("scenario")
    }

    #[test]
    fn a_remembered_3d_step_is_the_simulated_one_and_shared_by_every_world_of_the_scenario() {
        let s = scenario("3d");
        let mut first = NativeWorld::new(s.clone());
        let mut fresh = NativeWorld::unmemoised(s.clone());
        let start = first.reset(0).expect("reset");
        // Forward pushes the block, then a turn and forward again toward the wall.
        let mut at = start.clone();
        let mut states = Vec::new();
        for action in [0, 0, 1, 1, 0, 0] {
            let next = first.step(&at, action, 7).expect("step");
            assert_eq!(next, fresh.step(&at, action, 7).expect("step"));
            states.push((at, action, next.clone()));
            at = next;
        }
        let held = first.memoised_steps().expect("a 3D world is memoised");
        assert!(held > 0, "nothing held");
        // Another world of the same scenario answers from the memo, bit for bit.
        let mut second = NativeWorld::new(s);
        assert_eq!(second.memoised_steps(), Some(held));
        for (from, action, next) in &states {
            let again = second.step(from, *action, 99).expect("step");
            assert!(again
                .iter()
                .zip(next)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        assert_eq!(
            second.memoised_steps(),
            Some(held),
            "nothing simulated again"
        );
    }

    #[test]
    fn a_memo_past_its_budget_starts_again_empty_and_keeps_answering_right() {
        let memo = StepMemo {
            steps: Mutex::new(Steps::default()),
        };
        let state = |k: usize| vec![k as f64; 24];
        let entry = 48 * std::mem::size_of::<f64>();
        // Room for a few entries beyond what every other memo of the process holds now.
        let limit = MEMO_USED.load(Ordering::Relaxed) + 4 * entry;
        let key = |k: usize, action: u32| crate::combined::step_key(&state(k), action, 0);
        for k in 0..200 {
            memo.insert_within(key(k, 0), &state(k), &state(k + 1), limit);
            assert_eq!(memo.get(key(k, 0), &state(k)), Some(state(k + 1)));
            assert!(memo.len() <= 5, "{} steps held past the budget", memo.len());
        }
        assert_eq!(
            memo.get(key(0, 0), &state(0)),
            None,
            "the oldest steps were let go"
        );
        assert_eq!(
            memo.get(key(199, 1), &state(199)),
            None,
            "another action is another step"
        );
        let held = memo.lock().bytes;
        assert_eq!(held, memo.len() * entry);
    }

    #[test]
    fn a_stochastic_world_is_not_memoised() {
        assert_eq!(NativeWorld::new(scenario("2d")).memoised_steps(), None);
    }
}
