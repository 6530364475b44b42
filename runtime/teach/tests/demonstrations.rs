//! The teacher demonstrates every verb of the paper in every shipped scenario with a trace its
//! ground truth labels `success` (issue 17: a failed demonstration teaches nothing).

use enact_teach::teacher::{survey, Teacher};
use enact_worlds::WorldKind;

fn all_demonstrated(world: WorldKind, verb: &str, episodes: u32) {
    let teacher = Teacher::builtin(world, verb).unwrap();
    let tasks = enact_teach::scenarios::builtin(world, verb).unwrap();
    let rows = survey(&teacher, &tasks, 0, episodes, 2, &|| {}).unwrap();
    assert_eq!(rows.len(), tasks.len());
    for r in rows {
        assert_eq!(r.asked, episodes);
        assert_eq!(
            r.succeeded, r.asked,
            "{verb}: the teacher failed to demonstrate in {}",
            r.scenario
        );
    }
}

#[test]
fn go_go_via_and_intercept_are_demonstrated_in_every_2d_scenario() {
    for verb in ["go", "go-via", "intercept"] {
        all_demonstrated(WorldKind::TwoD, verb, 5);
    }
}

#[test]
fn go_and_deliver_are_demonstrated_in_every_3d_scenario() {
    for verb in ["go", "deliver"] {
        all_demonstrated(WorldKind::ThreeD, verb, 2);
    }
}

#[test]
fn a_scripted_demonstration_stops_at_its_goal() {
    // go's script touches the target facing it; the execution ends at success, well inside
    // the horizon, and its first attempt is the script.
    let teacher = Teacher::builtin(WorldKind::TwoD, "go").unwrap();
    let tasks = enact_teach::scenarios::builtin(WorldKind::TwoD, "go").unwrap();
    let demo = teacher.demonstrate(&tasks[0], 0).unwrap();
    assert_eq!(demo.label, enact_vfsm::Label::Success);
    assert_eq!(demo.attempts, 1);
    assert!(
        demo.execution.steps.len() < 15,
        "{}",
        demo.execution.steps.len()
    );
    assert!(demo.execution.steps.iter().all(|s| s.expanded == 0));
}
