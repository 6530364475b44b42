//! The plugin components built from `plugins/` for `wasm32-wasip2` by this crate's build script.
//!
//! [`BUILTIN`] lists the ones that ship inside the `enact` binary; [`COMPONENT_DIR`] holds every
//! built component as a file, examples and test fixtures included.

include!(concat!(env!("OUT_DIR"), "/components.rs"));

/// A plugin that ships inside the binary.
#[derive(Clone, Copy, Debug)]
pub struct Builtin {
    /// The name users give it (`--plugin verb-learner`).
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// The component.
    pub wasm: &'static [u8],
}

/// The built-in plugins.
pub const BUILTIN: &[Builtin] = &[
    Builtin {
        name: "vfsm-learner",
        description: "the VFSM verb learner (enact-vfsm as a component)",
        wasm: ENACT_VERB_LEARNER,
    },
    Builtin {
        name: "worlds",
        description: "the stochastic 2D and deterministic 3D worlds (rapier3d)",
        wasm: ENACT_WORLDS_COMPONENT,
    },
    Builtin {
        name: "astar",
        description: "A* over the combined model (deterministic worlds)",
        wasm: ENACT_ASTAR_PLANNER,
    },
    Builtin {
        name: "uct",
        description: "UCT with potential-based shaping over the combined model (stochastic worlds)",
        wasm: ENACT_UCT_PLANNER,
    },
    Builtin {
        name: "spatial-fluents",
        description: "spatial relations: contact, bearings, distance change, holding, at",
        wasm: ENACT_SPATIAL_FLUENTS,
    },
    Builtin {
        name: "ml-learner",
        description: "the maximum-likelihood baseline (Kollar et al.) as a policy learner",
        wasm: ENACT_ML_LEARNER,
    },
    Builtin {
        name: "irl-learner",
        description: "apprenticeship learning by inverse RL (Abbeel & Ng) as a policy learner",
        wasm: ENACT_IRL_LEARNER,
    },
];

/// A built-in plugin by name.
pub fn builtin(name: &str) -> Option<&'static Builtin> {
    BUILTIN.iter().find(|b| b.name == name)
}

/// The path of a built component file in [`COMPONENT_DIR`], by file stem (`near_extractor`).
pub fn component_path(stem: &str) -> std::path::PathBuf {
    std::path::Path::new(COMPONENT_DIR).join(format!("{stem}.wasm"))
}
