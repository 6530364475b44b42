//! # enact-host: loading and calling Enact plugins
//!
//! Plugins are WebAssembly components (WIT in `wit/`). The host compiles a component once,
//! checks which plugin kind it implements (refusing a mismatch with the missing or mistyped
//! export named), and runs instances of it sandboxed (see [`sandbox`]): no files, network,
//! clock or environment unless granted, a memory limit, and a deadline per call. A plugin that
//! traps, overruns its deadline or exhausts its memory fails that call with an error naming it;
//! the host stays up, and the next call runs on a fresh instance.

pub mod bindings;
pub mod builtin;
pub mod cache;
pub mod combined;
pub mod error;
pub mod extractor;
pub mod files;
pub mod host_state;
pub mod instance;
pub mod kind;
pub mod labels;
pub mod learner;
pub mod planner;
pub mod policy;
pub mod sandbox;
pub mod simulator;
pub mod text;
pub mod world;

pub use bindings::enact::plugin::types::{FluentDecl, ObjectDecl, WorldVocabulary};
pub use builtin::Builtin;
pub use cache::{DiskCache, Origin};
pub use combined::CombinedModel;
pub use error::HostError;
pub use extractor::FluentExtractor;
pub use instance::{Instance, Loaded, Runtime};
pub use kind::{Kind, WIT_PACKAGE};
pub use learner::{VerbHandle, VerbLearner};
pub use planner::Planner;
pub use policy::PolicyLearner;
pub use sandbox::{DirGrant, Grants, NetworkGrant, Sandbox};
pub use simulator::Simulate;
pub use world::WorldModel;
