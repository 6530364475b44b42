//! A verb model: signature, proposition table, example sets and machine, with its saved form.

use crate::bitset::BitSet;
use crate::error::VfsmError;
use crate::learn::{ExampleSets, Learner, UpdateEffect};
use crate::machine::{Machine, MachineBuilder, MatchMode, Outcome, StateInfo, Tracker};
use crate::trace::{Label, Trace};
use crate::vocab::{PropositionTable, Signature};
use serde::{Deserialize, Serialize};

/// The saved form's name, so that other JSON files are refused clearly.
pub const FORMAT_NAME: &str = "enact.verb-model";
/// The saved form's version. Bump it on any incompatible change; older versions are refused
/// with a message until a migration is written.
pub const FORMAT_VERSION: u32 = 1;

/// Everything the agent knows of one verb.
#[derive(Clone, Debug)]
pub struct VerbModel {
    signature: Signature,
    table: PropositionTable,
    examples: ExampleSets,
    definition: Option<String>,
    mode: MatchMode,
    learner: Learner,
    machine: Machine,
}

impl VerbModel {
    /// A verb with no examples yet: its machine accepts nothing.
    pub fn new(signature: Signature) -> Self {
        VerbModel {
            signature,
            table: PropositionTable::new(),
            examples: ExampleSets::new(),
            definition: None,
            mode: MatchMode::default(),
            learner: Learner::Corepath,
            machine: Machine::from_core_paths([], []),
        }
    }

    /// A verb with no examples yet that learns with `learner`.
    pub fn with_learner(signature: Signature, learner: Learner) -> Self {
        VerbModel {
            learner,
            ..VerbModel::new(signature)
        }
    }

    /// How the verb learns.
    pub fn learner(&self) -> Learner {
        self.learner
    }

    /// A composed verb (see [`crate::compose`]).
    pub(crate) fn composed(
        signature: Signature,
        table: PropositionTable,
        definition: String,
        machine: Machine,
    ) -> Self {
        VerbModel {
            signature,
            table,
            examples: ExampleSets::new(),
            definition: Some(definition),
            mode: MatchMode::default(),
            learner: Learner::Corepath,
            machine,
        }
    }

    /// The verb's signature.
    pub fn signature(&self) -> &Signature {
        &self.signature
    }

    /// The verb's interned propositions.
    pub fn table(&self) -> &PropositionTable {
        &self.table
    }

    /// The stored examples.
    pub fn examples(&self) -> &ExampleSets {
        &self.examples
    }

    /// The definition text of a composed verb.
    pub fn definition(&self) -> Option<&str> {
        self.definition.as_deref()
    }

    /// The current machine.
    pub fn machine(&self) -> &Machine {
        &self.machine
    }

    /// How the tracker matches edges for this verb.
    pub fn match_mode(&self) -> MatchMode {
        self.mode
    }

    /// Sets how the tracker matches edges.
    pub fn set_match_mode(&mut self, mode: MatchMode) {
        self.mode = mode;
    }

    /// Interns a role-level proposition (checking its roles against the signature and its
    /// predicate's arity), returning its index in this verb's table.
    pub fn intern(&mut self, prop: crate::vocab::Proposition) -> Result<u32, VfsmError> {
        if let Some(&r) = prop
            .roles
            .iter()
            .find(|&&r| r as usize >= self.signature.roles.len())
        {
            return Err(VfsmError::InvalidModel(format!(
                "proposition `{}` names role {r}, but {} has {} role(s)",
                prop.predicate,
                self.signature,
                self.signature.roles.len()
            )));
        }
        self.table.intern(prop)
    }

    /// Parses a trace written as role-level proposition strings, interning new propositions.
    pub fn intern_trace<S: AsRef<str>>(&mut self, states: &[Vec<S>]) -> Result<Trace, VfsmError> {
        Ok(Trace::new(
            self.table.parse_states(states, &self.signature)?,
        ))
    }

    /// Parses a trace for tracking only, without growing the verb's table. Propositions the
    /// verb never saw get scratch indices that no edge mentions; they are kept so that the
    /// trace is compressed on the full relational state (a step where only such a proposition
    /// changes is still a step).
    pub fn observe_trace<S: AsRef<str>>(&self, states: &[Vec<S>]) -> Result<Trace, VfsmError> {
        let mut scratch = self.table.clone();
        Ok(Trace::new(scratch.parse_states(states, &self.signature)?))
    }

    /// Algorithm 1: updates the example sets with a labelled trace and rebuilds the machine if
    /// they changed. A composed verb learns only through the verbs it is made of.
    pub fn update(&mut self, trace: Trace, label: Label) -> Result<UpdateEffect, VfsmError> {
        if let Some(def) = &self.definition {
            return Err(VfsmError::BadDefinition {
                definition: def.clone(),
                reason: "a composed verb is taught through the verbs it is defined from".into(),
            });
        }
        let effect = match self.learner {
            Learner::Corepath => self.examples.update(trace, label),
            Learner::Signature { .. } => self.examples.keep(trace, label),
        };
        if effect.changed_machine() {
            self.rebuild();
        }
        Ok(effect)
    }

    /// Parses and learns one labelled trace of role-level propositions.
    pub fn learn<S: AsRef<str>>(
        &mut self,
        states: &[Vec<S>],
        label: Label,
    ) -> Result<UpdateEffect, VfsmError> {
        let trace = self.intern_trace(states)?;
        self.update(trace, label)
    }

    fn rebuild(&mut self) {
        self.machine = match self.learner {
            Learner::Corepath => Machine::from_core_paths(
                self.examples.positive.iter().map(Trace::states),
                self.examples.negative.iter().map(Trace::states),
            ),
            Learner::Signature { threshold } => {
                // Ties broken by the propositions' order, not their numbers (which a reload
                // changes).
                let mut by_name: Vec<u32> = (0..self.table.len() as u32).collect();
                by_name.sort_by(|&a, &b| self.table.get(a).cmp(&self.table.get(b)));
                let mut rank = vec![0u32; by_name.len()];
                for (r, &p) in by_name.iter().enumerate() {
                    rank[p as usize] = r as u32;
                }
                let rank = |p: u32| rank.get(p as usize).copied().unwrap_or(p);
                crate::signature::machine(
                    &self.examples.positive,
                    &self.examples.negative,
                    threshold,
                    &rank,
                )
            }
        };
    }

    /// The outcome of a whole trace.
    pub fn outcome(&self, trace: &Trace) -> Outcome {
        self.machine.run(trace.states(), self.mode)
    }

    /// A tracker over this verb's machine.
    pub fn tracker(&self) -> Tracker<'_> {
        Tracker::start(&self.machine, self.mode)
    }

    fn render_trace(&self, t: &Trace) -> Vec<Vec<String>> {
        t.states()
            .iter()
            .map(|s| self.table.render_set(s, &self.signature))
            .collect()
    }

    /// The saved form.
    pub fn to_saved(&self) -> SavedVerbModel {
        let m = &self.machine;
        SavedVerbModel {
            format: FORMAT_NAME.into(),
            version: FORMAT_VERSION,
            signature: self.signature.to_string(),
            definition: self.definition.clone(),
            match_mode: self.mode,
            learner: self.learner,
            examples: SavedExamples {
                positive: self
                    .examples
                    .positive
                    .iter()
                    .map(|t| self.render_trace(t))
                    .collect(),
                negative: self
                    .examples
                    .negative
                    .iter()
                    .map(|t| self.render_trace(t))
                    .collect(),
                incomplete: self
                    .examples
                    .incomplete
                    .iter()
                    .map(|t| self.render_trace(t))
                    .collect(),
            },
            machine: SavedMachine {
                states: m.states().to_vec(),
                edges: {
                    let mut edges: Vec<SavedEdge> = (0..m.state_count() as u32)
                        .flat_map(|from| {
                            m.edges_from(from)
                                .iter()
                                .map(move |(label, to)| (from, label, *to))
                        })
                        .map(|(from, label, to)| SavedEdge {
                            from,
                            to,
                            label: self.table.render_set(label, &self.signature),
                        })
                        .collect();
                    // In an order of their own, not of how the table numbers propositions (a
                    // component numbers them as the host declares them).
                    edges.sort_by(|a, b| (a.from, &a.label, a.to).cmp(&(b.from, &b.label, b.to)));
                    edges
                },
            },
        }
    }

    /// Serialises to pretty JSON.
    pub fn to_json(&self) -> String {
        // Serialising plain structs of strings and numbers cannot fail.
        serde_json::to_string_pretty(&self.to_saved())
            .unwrap_or_else(|e| unreachable!("verb model serialisation: {e}"))
    }

    /// Reads a saved model, refusing other formats and versions with a clear message.
    pub fn from_json(text: &str) -> Result<VerbModel, VfsmError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| VfsmError::Json(e.to_string()))?;
        let format = value.get("format").and_then(|f| f.as_str());
        if format != Some(FORMAT_NAME) {
            return Err(VfsmError::Json(format!(
                "not a verb model (expected \"format\": \"{FORMAT_NAME}\")"
            )));
        }
        let version = value.get("version").and_then(|v| v.as_u64()).unwrap_or(0);
        if version != u64::from(FORMAT_VERSION) {
            return Err(VfsmError::FormatVersion {
                found: u32::try_from(version).unwrap_or(u32::MAX),
                supported: FORMAT_VERSION,
            });
        }
        let saved: SavedVerbModel =
            serde_json::from_value(value).map_err(|e| VfsmError::Json(e.to_string()))?;
        Self::from_saved(saved)
    }

    /// Rebuilds a model from its saved form. A learned verb's machine is rebuilt from its
    /// examples (the examples are the truth; the saved machine is for readers of the file); a
    /// composed verb's machine is read as saved.
    pub fn from_saved(saved: SavedVerbModel) -> Result<VerbModel, VfsmError> {
        let signature = Signature::parse(&saved.signature)?;
        let mut model = VerbModel::with_learner(signature, saved.learner);
        model.mode = saved.match_mode;
        let mut read = |paths: &[Vec<Vec<String>>]| -> Result<Vec<Trace>, VfsmError> {
            paths.iter().map(|p| model.intern_trace(p)).collect()
        };
        let positive = read(&saved.examples.positive)?;
        let negative = read(&saved.examples.negative)?;
        let incomplete = read(&saved.examples.incomplete)?;
        model.examples = ExampleSets {
            positive,
            negative,
            incomplete,
        };
        match saved.definition {
            None => model.rebuild(),
            Some(def) => {
                let mut b = MachineBuilder::new();
                b.states = saved.machine.states;
                for e in &saved.machine.edges {
                    let label: BitSet = model.table.parse_state(&e.label, &model.signature)?;
                    b.add_edge(e.from, label, e.to);
                }
                model.machine = b.finish().map_err(VfsmError::InvalidModel)?;
                model.definition = Some(def);
            }
        }
        Ok(model)
    }
}

/// The JSON shape of a saved verb model.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedVerbModel {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// Always [`FORMAT_VERSION`] when written by this release.
    pub version: u32,
    /// `go(Robot,Target)`.
    pub signature: String,
    /// The definition of a composed verb.
    #[serde(default)]
    pub definition: Option<String>,
    /// The tracker's edge-matching rule.
    #[serde(default)]
    pub match_mode: MatchMode,
    /// How the verb learns (core paths unless the file says otherwise).
    #[serde(default, skip_serializing_if = "is_corepath")]
    pub learner: Learner,
    /// The example sets.
    pub examples: SavedExamples,
    /// The machine.
    pub machine: SavedMachine,
}

fn is_corepath(learner: &Learner) -> bool {
    *learner == Learner::Corepath
}

/// Example sets as lists of traces of role-level proposition strings (for the signature
/// learner, every trace of each label).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedExamples {
    /// Positive core paths (the signature learner: every positive trace).
    pub positive: Vec<Vec<Vec<String>>>,
    /// Negative core paths (the signature learner: every negative trace).
    pub negative: Vec<Vec<Vec<String>>>,
    /// Incomplete traces.
    pub incomplete: Vec<Vec<Vec<String>>>,
}

/// A machine's states and edges.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedMachine {
    /// The states in id order.
    pub states: Vec<StateInfo>,
    /// The edges.
    pub edges: Vec<SavedEdge>,
}

/// One edge with its label as proposition strings.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedEdge {
    /// Source state.
    pub from: u32,
    /// Target state.
    pub to: u32,
    /// The label's propositions.
    pub label: Vec<String>,
}
