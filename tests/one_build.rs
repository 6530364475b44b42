//! The README's two commands share one build: every crate the demo's build compiles
//! (`cargo run -p enact`) has the features the test command's build gives it
//! (`cargo test --workspace`, dev-dependencies included). A crate whose features differ is
//! compiled twice from a fresh clone, and with it every crate above it: a dev-dependency that
//! turned on regex's default features once cost the test command 60 crates (the Rerun SDK,
//! zenoh, ours) built again. `.ci/feature-drift` lists such crates.

use std::path::Path;
use std::process::Command;

#[test]
fn the_demo_and_the_tests_build_every_shared_crate_with_the_same_features() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Command::new("bash")
        .arg(repo.join(".ci/feature-drift"))
        .env("CARGO_TERM_COLOR", "never")
        .output()
        .expect("bash runs .ci/feature-drift");
    assert!(
        out.status.success(),
        "crates built twice, once for the demo and once for the tests (give the normal \
         dependency the features the dev-dependency turns on):\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
