//! The nodes of a graph and the lockstep loop that drives each of them.
//!
//! A node acts on step `k` only when it holds all of its inputs for `k` (the environment reads
//! the action of step `k - 1`). It publishes its outputs for `k`, then waits for `k + 1`. The
//! nodes compute exactly what [`enact_exec::execute`] computes, split at the topics: the same
//! seeds, the same search ([`enact_exec::plan_step`]), so a run's trace does not depend on
//! where its nodes run.

mod build;
mod declarations;
mod extractor;
mod learner;
mod lockstep;
mod planner;
mod plugins;
mod teacher;
mod tracker;
mod viewer;
mod world;

pub use declarations::declare_vocabulary;
pub use lockstep::{run_node, ControlOutlet};

use build::*;
use declarations::*;
use extractor::*;
use learner::*;
use planner::*;
use plugins::*;
use teacher::*;
use tracker::*;
use viewer::*;
use world::*;

use crate::context::{render_observed, RunContext};
use crate::graph::{Graph, NodeKind, NodeSpec, PluginSource, Port};
use crate::message::{encode, Body, Control, Envelope, EpisodeSpec, FluentDecl, VocabularyDecl};
use crate::transport::{Bus, Mailbox, Outlet};
use crate::CosimError;
use enact_components::{ComponentPlanner, ComponentRelations, ComponentVerb, ComponentWorld};
use enact_exec::combined::{Combined, Lifting, Node as CombinedNode};
use enact_exec::{
    plan_step, NativeRelations, NativeWorld, PlannerChoice, PlannerComponent, Planning, Relations,
    SharedCombined, VerbMachine, WorldSim,
};
use enact_host::{FluentExtractor, Planner, Runtime, Sandbox, VerbLearner, WorldModel};
use enact_planning::{AstarConfig, UctConfig};
use enact_vfsm::{ActiveSet, Binding, BitSet, Label, Outcome, VerbModel};
use enact_worlds::fluents::GroundFluent;
use enact_worlds::Vocabulary;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The control topic every node and the coordinator share.
pub const CONTROL: &str = "control";

/// One step's inputs, by port.
type Inputs = BTreeMap<Port, Envelope>;

/// What a node does with a step's inputs.
trait Behaviour {
    /// The outputs for step `step`. An empty list from the environment ends its part.
    fn act(&mut self, step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError>;
    /// Called once when the run stops.
    fn finish(&mut self) -> Result<(), CosimError> {
        Ok(())
    }
}

fn missing(port: Port) -> CosimError {
    CosimError::Protocol(format!("no {} message", port.name()))
}
