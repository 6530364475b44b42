//! The planning bench's UCT decision (2D `go`, scenario 09, 500 simulations) as one component:
//! the world (`NativeWorld`), the relations (`NativeRelations`) and the verb's tracking
//! (`Combined`) are linked into the planner, so a simulation's plies never leave wasm. The bench
//! (`ENACT_BENCH_MONOLITH`) checks that it recommends what the native decision does and times
//! both: the ratio is the floor of any design that composes the planner, world and extractor
//! components into one (docs/performance.md, last section).

use enact_exec::combined::{Lifting, Node};
use enact_exec::{ground_truth, Combined, NativeRelations, NativeWorld, Relations, VerbMachine};
use enact_planning::{uct, UctConfig};
use enact_plugin_sdk::planner::enact::plugin::types::PluginError;
use enact_plugin_sdk::planner::exports::enact::plugin::planner::{Guest, Plan};
use enact_vfsm::Binding;
use enact_worlds::Scenario;
use std::cell::RefCell;
use std::sync::Arc;

/// The bench's scenario, built in: the experiment measures one fixed decision.
const SCENARIO: &str = include_str!("../../../../worlds/scenarios/2d/go/09.toml");

thread_local! {
    /// The combined model and the decision's root, set up by `init`.
    static DECISION: RefCell<Option<(Combined, Node)>> = const { RefCell::new(None) };
}

fn failed(what: &str, e: impl std::fmt::Display) -> PluginError {
    PluginError::Failed(format!("{what}: {e}"))
}

/// The start of the scenario and a combined model over native world and relations, as the
/// bench's `Decision::native` builds them.
fn decision() -> Result<(Combined, Node), PluginError> {
    let scenario = Scenario::parse(SCENARIO).map_err(|e| failed("scenario 2d/go/09", e))?;
    let verb = Arc::new(ground_truth::load(scenario.world, "go").map_err(|e| failed("go", e))?);
    let vocabulary = enact_worlds::vocabulary(&scenario);
    let mut relations = NativeRelations::default();
    let fluents = relations
        .declare(&vocabulary)
        .map_err(|e| failed("relations", e))?;
    let binding = Binding::parse(
        &scenario.command.binding_pairs().join(","),
        verb.signature(),
    )
    .map_err(|e| failed("binding", e))?;
    let lifting = Arc::new(Lifting::new(&fluents, &vocabulary, verb.as_ref(), &binding));
    let state = enact_worlds::reset(&scenario, 0);
    let observed = relations
        .extract(None, &state)
        .map_err(|e| failed("relations", e))?;
    let root =
        Node::start(verb.as_ref(), &lifting, state, observed).map_err(|e| failed("start", e))?;
    let mut model_relations = NativeRelations::default();
    model_relations
        .declare(&vocabulary)
        .map_err(|e| failed("relations", e))?;
    let combined = Combined::new(
        Box::new(NativeWorld::unmemoised(scenario.clone())),
        Box::new(model_relations),
        verb as Arc<dyn VerbMachine>,
        lifting,
        vocabulary.actions.len() as u32,
        root.clone(),
    );
    Ok((combined, root))
}

struct MonolithicUct;

impl Guest for MonolithicUct {
    fn init(_settings: Vec<(String, String)>) -> Result<(), PluginError> {
        let built = decision()?;
        DECISION.with(|d| *d.borrow_mut() = Some(built));
        Ok(())
    }

    /// One decision from the scenario's start, as the bench's native one (`forget_steps`,
    /// `reroot`, the default UCT settings with `seed`).
    fn recommend(seed: u64, _max_depth: u32) -> Result<Plan, PluginError> {
        DECISION.with(|d| {
            let mut d = d.borrow_mut();
            let (combined, root) = d
                .as_mut()
                .ok_or_else(|| PluginError::Failed("recommend before init".into()))?;
            combined.forget_steps();
            combined.reroot(root.clone());
            let plan = uct(
                combined,
                UctConfig {
                    seed,
                    ..UctConfig::default()
                },
            )
            .map_err(|e| failed("uct", e))?;
            Ok(Plan {
                actions: plan.actions,
                expanded: plan.expanded,
                reaches_goal: plan.reaches_goal,
            })
        })
    }
}

enact_plugin_sdk::planner::export_planner!(MonolithicUct);
