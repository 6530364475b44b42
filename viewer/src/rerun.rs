//! The Rerun SDK under the names the `rerun` facade crate gives it: `re_sdk` (recording streams,
//! sinks, blueprints, entity paths) with the archetypes, components and datatypes of
//! `re_sdk_types`. The facade itself is not a dependency (see `Cargo.toml`).

pub use re_sdk::*;
pub use re_sdk_types::archetypes::*;
pub use re_sdk_types::components::{Color, FillMode, TextLogLevel};
pub use re_sdk_types::datatypes::{Angle, RotationAxisAngle};
