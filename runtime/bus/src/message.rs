//! What crosses the bus. Every data message carries the step it belongs to; names (objects,
//! actions, fluents, propositions) are declared once in step 0's messages, and later steps
//! carry only numbers.
//!
//! Messages are JSON (UTF-8), so any zenoh client reads them without Enact's code: the key
//! layout and every message's fields are in `docs/cosim.md`, and `clients/python/follow_run.py` follows
//! a live run with the official Python bindings alone. Enums are externally tagged (serde's
//! default): `{"State": {"state": [...], "vocabulary": null}}`, `"Go"`. Floats are written in
//! their shortest exact form, so a state read back is bit for bit the state sent; a world
//! must not publish NaN or infinities (the world node refuses them).

use crate::BusError;
use enact_vfsm::{Label, Outcome};
use serde::{Deserialize, Serialize};

/// A data message: one step's output of one node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The step: 0 is the start state; an action at step `k` leads to state `k + 1`.
    pub step: u32,
    /// The teaching episode it belongs to (1-based; 0, left out, in a run of one execution).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub episode: u32,
    /// What the node produced.
    pub body: Body,
}

/// The scenario's names, declared with the first state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VocabularyDecl {
    /// `(name, class)` of each object, in state order.
    pub objects: Vec<(String, String)>,
    /// Attribute names.
    pub attributes: Vec<String>,
    /// Action names.
    pub actions: Vec<String>,
}

/// The extractor's fluents, declared with the first fluent set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FluentDecl {
    /// The vocabulary they range over (forwarded, so readers of fluents need nothing else).
    pub vocabulary: VocabularyDecl,
    /// `(predicate, object indices)` of each fluent, by index.
    pub fluents: Vec<(String, Vec<u32>)>,
    /// Each fluent rendered, for people.
    pub names: Vec<String>,
}

/// One node's output for a step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Body {
    /// The world state (environment).
    State {
        /// `objects × attributes` values.
        state: Vec<f64>,
        /// Step 0 only.
        vocabulary: Option<VocabularyDecl>,
    },
    /// The true fluents (extractor), a bitset's words.
    Fluents {
        /// Bit `i` of word `i / 64` is fluent `i`.
        words: Vec<u64>,
        /// Step 0 only.
        declared: Option<FluentDecl>,
    },
    /// The verb machine after observing the step's fluents (tracker).
    Stage {
        /// The full relational state (every lifted proposition), a bitset's words.
        observed: Vec<u64>,
        /// Active machine states.
        active: Vec<u32>,
        /// The verb's outcome so far.
        outcome: Outcome,
        /// Φ (`None` is infinite).
        heuristic: Option<u32>,
        /// Step 0 only: the full relational numbering, rendered over the verb's roles.
        propositions: Option<Vec<String>>,
    },
    /// The action to take at this step (planner); `None` ends the run here.
    Action {
        /// The action's index.
        action: Option<u32>,
    },
    /// What the planner intends from this step on.
    Plan {
        /// Intended actions, the first is taken.
        intended: Vec<u32>,
        /// Nodes expanded or simulations run.
        expanded: u64,
        /// Whether the plan reaches the verb's success in the planner's model.
        reaches_goal: bool,
        /// Wall-clock time of the search (ms); the only field that differs between runs.
        planning_ms: f64,
    },
    /// The teacher's label of the whole execution (sent at the last step).
    Label {
        /// The label.
        label: Label,
    },
    /// A teaching graph's teacher, after its label: what the learner learns from.
    Lesson {
        /// The agent's execution, one relational state (proposition names over the verb's
        /// roles, sorted) per step from the start state on.
        execution: Vec<Vec<String>>,
        /// Its label.
        label: Label,
        /// The teacher's demonstration in the same scenario, when it gave one.
        demonstration: Option<Demonstration>,
    },
    /// A teaching graph's learner, after a lesson: the verb model it learned.
    Model {
        /// The model, in the verb-model JSON format (`enact verb show` reads it).
        model: String,
        /// Its machine's number of states.
        states: u32,
    },
}

/// A demonstration, as a lesson carries it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Demonstration {
    /// One relational state per step, as [`Body::Lesson`]'s `execution`.
    pub states: Vec<Vec<String>>,
    /// The ground truth's label of it: a demonstration that is not a success teaches nothing.
    pub label: Label,
}

/// One teaching episode, as the coordinator of a teaching graph hands it to every node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// 1-based.
    pub episode: u32,
    /// The scenario's name (`go/06`).
    pub name: String,
    /// The scenario file's text.
    pub scenario: String,
    /// The execution's seed (world noise, planner draws).
    pub seed: u64,
    /// The verb model the agent executes, as learned so far (verb-model JSON).
    pub verb: String,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// Control messages, on the run's control topic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Control {
    /// A node has opened all its ports and waits for `Go`.
    Ready {
        /// The node.
        node: String,
    },
    /// Every node is ready: start.
    Go,
    /// A node failed; the run stops.
    Failed {
        /// The node.
        node: String,
        /// Why.
        error: String,
    },
    /// The run is over (or aborted): nodes exit.
    Stop,
    /// A teaching graph: the next episode. Nodes build their part for it and answer
    /// `Prepared`; the coordinator repeats it until all have.
    Episode(EpisodeSpec),
    /// A node is built for an episode and waits for `Start`.
    Prepared {
        /// The node.
        node: String,
        /// The episode.
        episode: u32,
    },
    /// Every node is prepared: the episode's step 0 may begin.
    Start {
        /// The episode.
        episode: u32,
    },
}

/// Encodes a message.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, BusError> {
    serde_json::to_vec(message).map_err(BusError::Encode)
}

/// Decodes a message; `from` names the topic for the error.
pub fn decode<'a, T: Deserialize<'a>>(bytes: &'a [u8], from: &str) -> Result<T, BusError> {
    serde_json::from_slice(bytes).map_err(|source| BusError::Decode {
        topic: from.to_string(),
        source,
    })
}
