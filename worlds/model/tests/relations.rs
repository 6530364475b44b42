//! The spatial relations on hand-placed layouts.

mod common;
use common::{scenario, true_fluents};
use enact_worlds::fluents::Extractor;
use enact_worlds::{reset, step, vocabulary};

fn world2d(others: &str) -> enact_worlds::Scenario {
    scenario(&format!(
        r#"world = "2d"
           [command]
           verb = "go"
           binding = {{ Robot = "agent" }}
           [[object]]
           name = "agent"
           class = "agent"
           x = 0.0
           y = 0.0
           heading = 0.0
           {others}"#
    ))
}

fn place(name: &str, x: f64, y: f64) -> String {
    format!("[[object]]\nname = \"{name}\"\nclass = \"place\"\nx = {x}\ny = {y}\n")
}

#[test]
fn bearings_follow_the_heading_in_quarter_bands() {
    let d = 3.0_f64;
    let at = |deg: f64| (d * deg.to_radians().cos(), d * deg.to_radians().sin());
    let (a, l, r, b, l2) = (at(10.0), at(100.0), at(-100.0), at(180.0), at(50.0));
    let s = world2d(
        &[
            place("ahead", a.0, a.1),
            place("left", l.0, l.1),
            place("right", r.0, r.1),
            place("behind", b.0, b.1),
            place("leftish", l2.0, l2.1),
        ]
        .concat(),
    );
    let v = vocabulary(&s);
    let x = Extractor::new(&v).unwrap();
    let f = true_fluents(&x, &v, None, &reset(&s, 0));
    for want in [
        "InFrontOf(agent,ahead)",
        "LeftOf(agent,left)",
        "RightOf(agent,right)",
        "Behind(agent,behind)",
        "LeftOf(agent,leftish)",
    ] {
        assert!(f.contains(&want.to_string()), "{want} missing from {f:?}");
    }
    assert!(
        !f.iter().any(|x| x.starts_with("Distance")),
        "no change fluents at the first step"
    );
    assert!(!f.iter().any(|x| x.starts_with("Collision")));
}

#[test]
fn moving_closer_decreases_distance_and_contact_is_collision() {
    let s = world2d(&place("goal", 1.5, 0.0));
    let v = vocabulary(&s);
    let x = Extractor::new(&v).unwrap();
    let start = reset(&s, 0);
    let next = step(&s, &start, 1, 9).unwrap();
    let f = true_fluents(&x, &v, Some(&start), &next);
    assert!(
        f.contains(&"DistanceDecreased(agent,goal)".to_string()),
        "{f:?}"
    );
    assert!(f.contains(&"InFrontOf(agent,goal)".to_string()), "{f:?}");
    // Keep driving: the physics stops the agent at the place, touching it.
    let mut state = next;
    for seed in 0..8 {
        state = step(&s, &state, 1, seed).unwrap();
    }
    let f = true_fluents(&x, &v, None, &state);
    assert!(
        f.contains(&"Collision(agent,goal)".to_string()),
        "{f:?} at {:?}",
        &state[..2]
    );
    assert!(
        !f.iter().any(|x| x.starts_with("InFrontOf")),
        "no bearing while colliding: {f:?}"
    );
    let gap = (1.5 - state[0]).hypot(state[1]) - 0.75;
    assert!(
        gap > -0.01,
        "the place is solid: the agent overlaps it by {}",
        -gap
    );
    // Turning on the spot keeps the distance constant.
    let turned = step(&s, &state, 3, 1).unwrap();
    let f = true_fluents(&x, &v, Some(&state), &turned);
    assert!(
        f.contains(&"DistanceConstant(agent,goal)".to_string()),
        "{f:?}"
    );
}

fn world3d() -> enact_worlds::Scenario {
    scenario(
        r#"world = "3d"
           [command]
           verb = "deliver"
           binding = { Robot = "robot", Object = "block", Target = "goal" }
           [[object]]
           name = "robot"
           class = "robot"
           x = 0.0
           y = 0.0
           [[object]]
           name = "block"
           class = "block"
           x = 0.45
           y = 0.0
           [[object]]
           name = "goal"
           class = "location"
           x = 0.0
           y = 1.5"#,
    )
}

#[test]
fn carried_blocks_move_with_the_robot_and_land_at_the_goal() {
    let s = world3d();
    let v = vocabulary(&s);
    let x = Extractor::new(&v).unwrap();
    let act = |name: &str| v.actions.iter().position(|a| a == name).unwrap() as u32;
    let start = reset(&s, 0);
    let f = true_fluents(&x, &v, None, &start);
    assert!(f.contains(&"InFrontOf(robot,block)".to_string()), "{f:?}");
    assert!(f.contains(&"LeftOf(robot,goal)".to_string()), "{f:?}");

    let held = step(&s, &start, act("pick-up"), 0).unwrap();
    let f = true_fluents(&x, &v, Some(&start), &held);
    assert!(f.contains(&"Holding(robot,block)".to_string()), "{f:?}");
    assert!(
        !f.contains(&"Carrying(robot,block)".to_string()),
        "not moving yet: {f:?}"
    );

    // Turn left twice (π/2) and drive: the block rides along.
    let mut state = held;
    for a in ["turn-left", "turn-left"] {
        state = step(&s, &state, act(a), 0).unwrap();
    }
    assert!(
        (state[3] - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
        "heading {}",
        state[3]
    );
    let mut prev = state.clone();
    // Three 0.5 m moves bring it over the goal, 1.5 m away.
    for _ in 0..3 {
        prev = state.clone();
        state = step(&s, &state, act("forward"), 0).unwrap();
    }
    let stride = v.attributes.len();
    let (rx, ry, bx, by) = (state[0], state[1], state[stride], state[stride + 1]);
    assert!(ry > 1.0, "the robot drove toward the goal: y = {ry}");
    assert!(
        (rx - bx).abs() < 1e-9 && (ry - by).abs() < 1e-9,
        "the block is on the robot"
    );
    let f = true_fluents(&x, &v, Some(&prev), &state);
    assert!(f.contains(&"Carrying(robot,block)".to_string()), "{f:?}");
    assert!(f.contains(&"At(robot,goal)".to_string()), "{f:?}");
    assert!(
        !f.contains(&"At(block,goal)".to_string()),
        "a carried block is not At: {f:?}"
    );

    let down = step(&s, &state, act("put-down"), 0).unwrap();
    let f = true_fluents(&x, &v, Some(&state), &down);
    assert!(!f.contains(&"Holding(robot,block)".to_string()), "{f:?}");
    assert!(
        f.contains(&"At(block,goal)".to_string()),
        "{f:?} block at {:?}",
        &down[stride..stride + 3]
    );
    assert!(
        f.contains(&"InFrontOf(robot,block)".to_string())
            || f.contains(&"Contact(robot,block)".to_string()),
        "{f:?}"
    );
}

#[test]
fn walls_stop_the_robot() {
    let s = scenario(
        r#"world = "3d"
           [command]
           verb = "go"
           binding = { Robot = "robot" }
           [[object]]
           name = "robot"
           class = "robot"
           x = 0.0
           y = 0.0
           [[object]]
           name = "wall"
           class = "wall"
           x = 0.6
           y = 0.0
           heading = 1.5707963267948966
           half_x = 1.0
           half_y = 0.05"#,
    );
    let v = vocabulary(&s);
    let x = Extractor::new(&v).unwrap();
    let mut state = reset(&s, 0);
    for _ in 0..4 {
        state = step(&s, &state, 0, 0).unwrap();
    }
    assert!(
        state[0] < 0.6 - 0.05 - 0.2 + 0.03,
        "robot went through the wall: x = {}",
        state[0]
    );
    let f = true_fluents(&x, &v, None, &state);
    assert!(f.contains(&"Contact(robot,wall)".to_string()), "{f:?}");
}
