//! The combined model of Algorithm 2: a world and a verb machine, stepped together.
//!
//! A node is a world state with the relational state it shows and the verb machine's active
//! set. A step takes the action in the world, extracts the true fluents, lifts them under the
//! command's binding into the verb's propositions, and moves the machine (unless the relational
//! state repeats: traces are compressed). The reward is 0 at the verb's success and -1
//! otherwise; success and violation are terminal; the heuristic is Φ.

use crate::sim::{Relations, WorldSim};
use crate::verb::VerbMachine;
use crate::ExecError;
use enact_planning::{Mdp, Transition};
use enact_vfsm::{ActiveSet, Atom, Binding, BitSet, Outcome};
use enact_worlds::fluents::GroundFluent;
use enact_worlds::Vocabulary;
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex};

/// Maps ground fluents to the verb's role-level propositions under a binding.
#[derive(Clone, Debug)]
pub struct Lifting {
    /// Per fluent: the verb's indices of the propositions it lifts to.
    map: Vec<Vec<u32>>,
    /// Per fluent: a numbering of every proposition it lifts to, known to the verb or not, so
    /// that repeated relational states are recognised on the full state.
    full: Vec<Vec<u32>>,
    /// The propositions of the full numbering, by index.
    props: Vec<enact_vfsm::Proposition>,
}

impl Lifting {
    /// Precomputes, for every declared fluent, the propositions it lifts to (none when an
    /// argument is unbound).
    pub fn new(
        fluents: &[GroundFluent],
        vocabulary: &Vocabulary,
        verb: &dyn VerbMachine,
        binding: &Binding,
    ) -> Lifting {
        let mut numbering: std::collections::HashMap<enact_vfsm::Proposition, u32> =
            std::collections::HashMap::new();
        let (mut map, mut full) = (Vec::new(), Vec::new());
        for f in fluents {
            let atom = Atom {
                predicate: f.predicate.to_string(),
                args: f
                    .args
                    .iter()
                    .map(|&o| {
                        vocabulary
                            .objects
                            .get(o as usize)
                            .map_or(String::new(), |(n, _)| n.clone())
                    })
                    .collect(),
            };
            let lifted = binding.lift([&atom]);
            map.push(lifted.iter().filter_map(|p| verb.proposition(p)).collect());
            full.push(
                lifted
                    .into_iter()
                    .map(|p| {
                        let next = numbering.len() as u32;
                        *numbering.entry(p).or_insert(next)
                    })
                    .collect(),
            );
        }
        let mut props = vec![None; numbering.len()];
        for (p, i) in numbering {
            props[i as usize] = Some(p);
        }
        Lifting {
            map,
            full,
            props: props.into_iter().flatten().collect(),
        }
    }

    /// A full relational state as sorted proposition strings over the signature's roles.
    pub fn render_full(&self, set: &BitSet, signature: &enact_vfsm::Signature) -> Vec<String> {
        let mut out: Vec<String> = set
            .iter()
            .filter_map(|i| self.props.get(i as usize))
            .map(|p| {
                let roles: Vec<&str> = p
                    .roles
                    .iter()
                    .map(|&r| signature.roles.get(r as usize).map_or("?", String::as_str))
                    .collect();
                format!("{}({})", p.predicate, roles.join(","))
            })
            .collect();
        out.sort();
        out
    }

    /// Every proposition of the full numbering rendered over the signature's roles, by index
    /// (what a bus declares once, so that later steps carry only numbers).
    pub fn full_names(&self, signature: &enact_vfsm::Signature) -> Vec<String> {
        (0..self.props.len() as u32)
            .map(|i| {
                let mut one = BitSet::new();
                one.insert(i);
                self.render_full(&one, signature).concat()
            })
            .collect()
    }

    fn gather(table: &[Vec<u32>], fluents: &BitSet) -> BitSet {
        let mut out = BitSet::new();
        for i in fluents.iter() {
            for &p in table.get(i as usize).map_or(&[][..], Vec::as_slice) {
                out.insert(p);
            }
        }
        out
    }

    /// The verb's relational state of a set of true fluents.
    pub fn lift(&self, fluents: &BitSet) -> BitSet {
        Self::gather(&self.map, fluents)
    }

    /// The full relational state (every lifted proposition), for recognising repeats.
    pub fn lift_full(&self, fluents: &BitSet) -> BitSet {
        Self::gather(&self.full, fluents)
    }
}

/// A combined state.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The world state.
    pub state: Vec<f64>,
    /// The true fluents.
    pub fluents: BitSet,
    /// The verb's relational state.
    pub relational: BitSet,
    /// The full relational state (every lifted proposition), which decides repeats.
    pub observed: BitSet,
    /// The verb machine's active states.
    pub active: ActiveSet,
    /// The verb's outcome so far.
    pub outcome: Outcome,
    /// Φ.
    pub heuristic: Option<u32>,
}

impl Node {
    /// The first node of an execution: the start state observed once.
    pub fn start(
        verb: &dyn VerbMachine,
        lifting: &Lifting,
        state: Vec<f64>,
        fluents: BitSet,
    ) -> Result<Node, ExecError> {
        let relational = lifting.lift(&fluents);
        let observed = lifting.lift_full(&fluents);
        let (active, outcome, heuristic) = verb.advance(&verb.initial()?, &relational)?;
        Ok(Node {
            outcome,
            heuristic,
            state,
            fluents,
            relational,
            observed,
            active,
        })
    }

    /// The node after this one when the world moved to `state` showing `fluents`.
    pub fn then(
        &self,
        verb: &dyn VerbMachine,
        lifting: &Lifting,
        state: Vec<f64>,
        fluents: BitSet,
    ) -> Result<Node, ExecError> {
        let observed = lifting.lift_full(&fluents);
        // Traces are compressed: a repeated relational state does not move the machine. The
        // verb's relational state is a function of the full one (each proposition has one
        // number in each), so a repeat repeats it too and need not be lifted again: half the
        // steps of a UCT search are repeats.
        let (relational, active, outcome, heuristic) = if observed == self.observed {
            let relational = self.relational.clone();
            (
                relational,
                self.active.clone(),
                self.outcome,
                self.heuristic,
            )
        } else {
            let relational = lifting.lift(&fluents);
            let (active, outcome, heuristic) = verb.advance(&self.active, &relational)?;
            (relational, active, outcome, heuristic)
        };
        Ok(Node {
            outcome,
            heuristic,
            state,
            fluents,
            relational,
            observed,
            active,
        })
    }
}

/// The combined model over a world simulator, an extractor and a verb, rooted at one node. It
/// owns its parts, so that it can be shared with a planner component ([`SharedCombined`]).
pub struct Combined {
    world: Box<dyn WorldSim + Send>,
    relations: Box<dyn Relations + Send>,
    verb: Arc<dyn VerbMachine>,
    lifting: Arc<Lifting>,
    actions: u32,
    /// The search's nodes by id; a released node's slot is empty.
    nodes: Vec<Option<Box<Node>>>,
    /// Nodes held (created and not released).
    live: usize,
    /// World steps already simulated with seed 0: hash of (state bits, action, seed) to
    /// (state, next state, its fluents). The world step is a pure function of these, and
    /// consecutive searches of an execution (A* replanning from the next state) cover mostly
    /// the same ground; the origin state is compared in full, so a hash collision cannot
    /// mislead.
    steps: HashMap<u64, (Vec<f64>, Vec<f64>, BitSet)>,
    /// What the executor's A* keeps between decisions (`astar_continuing`): one combined model
    /// serves one execution, so the plan is forgotten when the execution ends.
    pub garden_path: enact_planning::GardenPath,
}

/// The most world steps a combined model remembers (some 50 MB at worst).
const STEP_CACHE_LIMIT: usize = 100_000;

/// The most nodes one search (one decision) may hold at once: some 400 B each in the 2D world,
/// so under 1 GB. A* at its 10,000 expansions creates under 100,000; a planner that steps
/// without end is stopped here, not by the host running out of memory.
pub const MAX_LIVE_NODES: usize = 2_000_000;

/// The most nodes one search may create, released or not (an empty slot is 8 bytes).
pub const MAX_NODES_CREATED: usize = 16_000_000;

/// A hash of a world step's inputs (the state's bits, the action, the seed), for the caches of
/// world steps.
pub(crate) fn step_key(state: &[f64], action: u32, seed: u64) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for v in state {
        v.to_bits().hash(&mut h);
    }
    action.hash(&mut h);
    seed.hash(&mut h);
    h.finish()
}

impl Combined {
    /// A model rooted at `root`.
    pub fn new(
        world: Box<dyn WorldSim + Send>,
        relations: Box<dyn Relations + Send>,
        verb: Arc<dyn VerbMachine>,
        lifting: Arc<Lifting>,
        actions: u32,
        root: Node,
    ) -> Self {
        Combined {
            world,
            relations,
            verb,
            lifting,
            actions,
            nodes: vec![Some(Box::new(root))],
            live: 1,
            steps: HashMap::new(),
            garden_path: Default::default(),
        }
    }

    /// Starts a new search from `root`, forgetting the nodes of the last one.
    pub fn reroot(&mut self, root: Node) {
        self.nodes.clear();
        self.nodes.push(Some(Box::new(root)));
        self.live = 1;
    }

    /// Frees nodes the planner no longer needs (the root stays); a released node may not be
    /// named again.
    pub fn release(&mut self, ids: &[u32]) {
        for &id in ids {
            if id == 0 {
                continue;
            }
            if let Some(slot) = self.nodes.get_mut(id as usize) {
                if slot.take().is_some() {
                    self.live -= 1;
                }
            }
        }
    }

    /// How many nodes the search holds (created and not released).
    pub fn live_nodes(&self) -> usize {
        self.live
    }

    /// Forgets the cached world steps (a benchmark measuring a cold search calls this).
    pub fn forget_steps(&mut self) {
        self.steps.clear();
    }

    /// A node by id.
    pub fn node(&self, id: u32) -> Option<&Node> {
        self.nodes.get(id as usize).and_then(|n| n.as_deref())
    }

    /// How many nodes the current search created.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    fn get(&self, id: u32) -> Result<&Node, ExecError> {
        self.node(id).ok_or(ExecError::NodeNotHeld(id))
    }
}

impl Mdp for Combined {
    type Node = u32;
    type Error = ExecError;

    fn root(&mut self) -> u32 {
        0
    }

    fn action_count(&mut self) -> u32 {
        self.actions
    }

    fn step(&mut self, origin: u32, action: u32, seed: u64) -> Result<Transition<u32>, ExecError> {
        if action >= self.actions {
            return Err(ExecError::NoSuchAction {
                action,
                actions: self.actions,
            });
        }
        let Combined {
            world,
            relations,
            verb,
            lifting,
            nodes,
            live,
            steps,
            ..
        } = self;
        if *live >= MAX_LIVE_NODES || nodes.len() >= MAX_NODES_CREATED {
            return Err(ExecError::NodeBudget {
                live: *live,
                created: nodes.len(),
                max_live: MAX_LIVE_NODES,
                max_created: MAX_NODES_CREATED,
            });
        }
        let from = nodes
            .get(origin as usize)
            .and_then(|n| n.as_deref())
            .ok_or(ExecError::NodeNotHeld(origin))?;
        // Only steps drawn with seed 0 are kept: A* steps with seed 0 and meets the same steps
        // again at every decision, where a stochastic search draws a fresh seed for every
        // step, so its steps never recur and keeping them would only cost (a hash, three
        // copies and an insertion a step).
        let key = (seed == 0).then(|| step_key(&from.state, action, seed));
        let cached = key.and_then(|k| steps.get(&k));
        let (state, fluents) = match cached {
            Some((origin_state, state, fluents)) if *origin_state == from.state => {
                (state.clone(), fluents.clone())
            }
            _ => {
                let state = world.step(&from.state, action, seed)?;
                let fluents = relations.extract(Some(&from.state), &state)?;
                if let Some(key) = key {
                    if steps.len() >= STEP_CACHE_LIMIT {
                        steps.clear();
                    }
                    steps.insert(key, (from.state.clone(), state.clone(), fluents.clone()));
                }
                (state, fluents)
            }
        };
        let next = from.then(verb.as_ref(), lifting, state, fluents)?;
        let t = Transition {
            next: self.nodes.len() as u32,
            reward: enact_vfsm::reward(next.outcome),
            terminal: next.outcome != Outcome::Incomplete,
            heuristic: next.heuristic,
        };
        self.nodes.push(Some(Box::new(next)));
        self.live += 1;
        Ok(t)
    }

    fn heuristic(&mut self, node: u32) -> Result<Option<u32>, ExecError> {
        Ok(self.get(node)?.heuristic)
    }

    fn fingerprint(&mut self, node: u32) -> Result<u64, ExecError> {
        // States equal to 10 µm and 10 µrad are the same place for the search.
        let n = self.get(node)?;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for v in &n.state {
            ((v * 1e5).round() as i64).hash(&mut h);
        }
        n.active.hash(&mut h);
        Ok(h.finish())
    }
}

/// The combined model shared with a planner that searches it from outside (a planner
/// component, through the host's `combined-model` import). The executor keeps the other handle
/// to re-root it between decisions.
#[derive(Clone)]
pub struct SharedCombined(pub Arc<Mutex<Combined>>);

impl SharedCombined {
    /// The model, for one call.
    pub fn lock(&self) -> std::sync::MutexGuard<'_, Combined> {
        // A poisoned lock means a panic elsewhere mid-step; the node list is still consistent.
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}
