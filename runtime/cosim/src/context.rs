//! What every node of a run shares: the scenario, the verb, its binding, and how relational
//! states are written. Both the node behaviours and the trace read it (it depends on neither).

use crate::graph::Graph;
use crate::CosimError;
use enact_vfsm::{Binding, BitSet, VerbModel};
use enact_worlds::Scenario;

/// What every node of a run knows: the scenario, the verb and its binding.
pub struct RunContext {
    /// The scenario's text (components parse it themselves).
    pub scenario_text: String,
    /// The scenario.
    pub scenario: Scenario,
    /// The verb the agent executes.
    pub verb: VerbModel,
    /// The command's binding.
    pub binding: Binding,
}

impl RunContext {
    /// Reads the graph's scenario and verb.
    pub fn load(graph: &Graph) -> Result<RunContext, CosimError> {
        let path = graph
            .run
            .scenario
            .as_ref()
            .ok_or_else(|| CosimError::Graph {
                path: graph.path.clone(),
                message: "a teaching graph's nodes take their scenario from each episode".into(),
            })?;
        let scenario_text =
            enact_host::files::read_text_bounded(path, 1 << 20).map_err(|e| CosimError::Graph {
                path: graph.path.clone(),
                message: format!("cannot read the scenario {}: {e}", path.display()),
            })?;
        let scenario = Scenario::parse(&scenario_text).map_err(|e| CosimError::Graph {
            path: graph.path.clone(),
            message: format!("scenario {}: {e}", path.display()),
        })?;
        let verb = match &graph.run.verb {
            Some(p) => {
                let text =
                    enact_host::files::read_text_bounded(p, enact_host::files::MAX_TEXT_BYTES)
                        .map_err(|e| CosimError::Graph {
                            path: graph.path.clone(),
                            message: format!("cannot read the verb {}: {e}", p.display()),
                        })?;
                VerbModel::from_json(&text).map_err(|e| CosimError::Graph {
                    path: graph.path.clone(),
                    message: format!("verb {}: {e}", p.display()),
                })?
            }
            None => enact_exec::ground_truth::load(scenario.world, &scenario.command.verb)?,
        };
        Self::assemble(graph, scenario_text, scenario, verb)
    }

    /// A teaching episode's scenario and the verb as learned so far.
    pub fn episode(
        graph: &Graph,
        episode: &crate::message::EpisodeSpec,
    ) -> Result<RunContext, CosimError> {
        let scenario = Scenario::parse(&episode.scenario).map_err(|e| {
            CosimError::Protocol(format!(
                "episode {}: scenario {}: {e}",
                episode.episode, episode.name
            ))
        })?;
        let verb = VerbModel::from_json(&episode.verb).map_err(|e| {
            CosimError::Protocol(format!("episode {}: the verb model: {e}", episode.episode))
        })?;
        Self::assemble(graph, episode.scenario.clone(), scenario, verb)
    }

    fn assemble(
        graph: &Graph,
        scenario_text: String,
        scenario: Scenario,
        verb: VerbModel,
    ) -> Result<RunContext, CosimError> {
        let binding = Binding::parse(
            &scenario.command.binding_pairs().join(","),
            verb.signature(),
        )
        .map_err(|e| CosimError::Graph {
            path: graph.path.clone(),
            message: format!(
                "the scenario's binding does not fit {}: {e}",
                verb.signature()
            ),
        })?;
        Ok(RunContext {
            scenario_text,
            scenario,
            verb,
            binding,
        })
    }
}

/// A relational state's proposition names, sorted (as the execution's trace shows them).
pub fn render_observed(words: &[u64], names: &[String]) -> Vec<String> {
    let mut out: Vec<String> = BitSet::from_words(words)
        .iter()
        .filter_map(|i| names.get(i as usize).cloned())
        .collect();
    out.sort();
    out
}
