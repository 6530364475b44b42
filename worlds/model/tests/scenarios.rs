//! Every shipped scenario loads, a scripted controller reaches each `go` target in both
//! worlds, and a broken scenario file is reported with its line and column.

mod common;
use enact_worlds::fluents::Extractor;
use enact_worlds::{reset, step, vocabulary, wrap_angle, Scenario, WorldKind};

#[test]
fn every_shipped_scenario_loads_steps_and_extracts() {
    let all = common::shipped();
    let count = |part: &str| {
        all.iter()
            .filter(|p| p.to_string_lossy().contains(part))
            .count()
    };
    assert!(count("/2d/go/") >= 12 && count("/3d/go/") >= 12);
    for part in [
        "/2d/go-via/",
        "/3d/deliver/",
        "/2d/intercept/",
        "/2d/avoid/",
        "/2d/follow/",
        "/2d/meet/",
    ] {
        assert!(count(part) >= 3, "{part}");
    }
    for path in &all {
        let s = common::load(path);
        let v = vocabulary(&s);
        let x = Extractor::new(&v).unwrap();
        let start = reset(&s, 11);
        let next = step(&s, &start, 1, 12).unwrap();
        assert!(!x.fluents().is_empty(), "{}", path.display());
        x.extract(Some(&start), &next).unwrap();
        for (role, object) in &s.command.binding {
            assert!(s.index_of(object).is_some(), "{}: {role}", path.display());
        }
    }
}

/// Steers toward the target: turn when it is off to a side, else go forward.
fn controller(
    world: WorldKind,
    v: &enact_worlds::Vocabulary,
    state: &[f64],
    robot: usize,
    target: usize,
) -> u32 {
    let stride = v.attributes.len();
    let (x, y, h) = (
        state[robot * stride],
        state[robot * stride + 1],
        state[robot * stride + v.attribute("heading").unwrap()],
    );
    let (tx, ty) = (state[target * stride], state[target * stride + 1]);
    let rel = wrap_angle((ty - y).atan2(tx - x) - h);
    let act = |name: &str| v.actions.iter().position(|a| a == name).unwrap() as u32;
    match world {
        WorldKind::TwoD if rel > 0.6 => act("left"),
        WorldKind::TwoD if rel < -0.6 => act("right"),
        WorldKind::TwoD if rel > 0.15 => act("forward-left"),
        WorldKind::TwoD if rel < -0.15 => act("forward-right"),
        WorldKind::TwoD => act("forward"),
        WorldKind::ThreeD if rel > std::f64::consts::FRAC_PI_8 => act("turn-left"),
        WorldKind::ThreeD if rel < -std::f64::consts::FRAC_PI_8 => act("turn-right"),
        WorldKind::ThreeD => act("forward"),
    }
}

#[test]
fn a_scripted_controller_reaches_every_go_target() {
    for path in common::shipped()
        .iter()
        .filter(|p| p.to_string_lossy().contains("/go/"))
    {
        let s = common::load(path);
        let v = vocabulary(&s);
        let x = Extractor::new(&v).unwrap();
        let robot = s.index_of(&s.command.binding["Robot"]).unwrap();
        let target = s.index_of(&s.command.binding["Target"]).unwrap();
        let goal = match s.world {
            WorldKind::TwoD => format!("Collision({},{})", v.objects[robot].0, v.objects[target].0),
            WorldKind::ThreeD => format!("At({},{})", v.objects[robot].0, v.objects[target].0),
        };
        for seed in 0..3u64 {
            let mut state = reset(&s, seed);
            let mut reached = None;
            for k in 0..30 {
                let a = controller(s.world, &v, &state, robot, target);
                state = step(&s, &state, a, seed * 1000 + k).unwrap();
                if common::true_fluents(&x, &v, None, &state).contains(&goal) {
                    reached = Some(k + 1);
                    break;
                }
            }
            assert!(
                reached.is_some(),
                "{} seed {seed}: {goal} not reached in 30 steps",
                path.display()
            );
        }
    }
}

#[test]
fn a_broken_scenario_names_line_and_column() {
    let err =
        Scenario::parse("world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = agent }\n")
            .unwrap_err();
    let text = err.to_string();
    assert!(text.contains("line 4, column"), "{text}");
    let err = Scenario::parse("world = \"4d\"\n").unwrap_err().to_string();
    assert!(err.contains("line 1") && err.contains("4d"), "{err}");
    let err = Scenario::parse(
        "world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = \"agent\" }\n[[object]]\nname = \"agent\"\nclass = \"agent\"\nxx = 1.0\n",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("attribute `xx`"), "{err}");
    let err = Scenario::parse("world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = \"ghost\" }\n[[object]]\nname = \"agent\"\nclass = \"agent\"\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("binds Robot to `ghost`"), "{err}");
    // Errors found after parsing name where too: the binding's value ...
    assert!(err.starts_with("line 4, column 21: "), "{err}");
    // ... an attribute's value, in the second object ...
    let two = "world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = \"a\" }\n\
               [[object]]\nname = \"a\"\nclass = \"agent\"\n\
               [[object]]\nname = \"p\"\nclass = \"place\"\nx = nan\n";
    let err = Scenario::parse(two).unwrap_err().to_string();
    assert!(
        err.starts_with("line 11, column 5: object `p`: x = NaN"),
        "{err}"
    );
    // ... a class, a duplicate name, and the enemy's table.
    let err = Scenario::parse(&two.replace("\"place\"", "\"planet\""))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("line 10, column 9: "), "{err}");
    let err = Scenario::parse(&two.replace("\"p\"", "\"a\""))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("line 9, column 8: two objects"), "{err}");
    let enemy =
        two.replace("x = nan\n", "") + "[enemy]\nobject = \"p\"\ngoal = [0.0, 0.0]\nspeed = 1.0\n";
    let err = Scenario::parse(&enemy).unwrap_err().to_string();
    assert!(
        err.starts_with("line 12, column 10: the enemy `p`"),
        "{err}"
    );
}

/// A scenario whose agent has `attribute = value` (TOML), in `world`.
fn with_agent_attribute(world: &str, class: &str, attribute: &str, value: &str) -> String {
    format!(
        "world = \"{world}\"\n[command]\nverb = \"go\"\nbinding = {{ Robot = \"a\" }}\n\
         [[object]]\nname = \"a\"\nclass = \"{class}\"\n{attribute} = {value}\n"
    )
}

#[test]
fn numbers_out_of_range_are_refused_with_what_is_allowed() {
    for (world, class, attribute, value, allowed) in [
        ("2d", "agent", "x", "nan", "within 1000 of the origin"),
        ("2d", "agent", "y", "inf", "within 1000 of the origin"),
        ("2d", "agent", "x", "1e308", "within 1000 of the origin"),
        ("2d", "agent", "heading", "nan", "a finite number"),
        (
            "2d",
            "agent",
            "radius",
            "-0.5",
            "more than 0 and at most 100 metres",
        ),
        (
            "2d",
            "agent",
            "radius",
            "1e308",
            "more than 0 and at most 100 metres",
        ),
        (
            "2d",
            "agent",
            "x",
            "[0.0, inf]",
            "within 1000 of the origin",
        ),
        ("2d", "agent", "x", "[2.0, 1.0]", "is empty"),
        (
            "3d",
            "robot",
            "half_x",
            "-1.0",
            "more than 0 and at most 100 metres",
        ),
        ("3d", "robot", "held_by", "1", "the world sets it"),
    ] {
        let text = with_agent_attribute(world, class, attribute, value);
        let err = Scenario::parse(&text).unwrap_err().to_string();
        assert!(
            err.contains(&format!("object `a`: {attribute}"))
                || err.contains(&format!("object `a`: range {attribute}")),
            "{attribute} = {value}: {err}"
        );
        assert!(err.contains(allowed), "{attribute} = {value}: {err}");
    }
    // In range is fine.
    Scenario::parse(&with_agent_attribute("2d", "agent", "x", "[-2.0, 2.0]")).unwrap();

    let mut many =
        String::from("world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = \"o0\" }\n");
    for i in 0..=enact_worlds::scenario::MAX_OBJECTS {
        many.push_str(&format!("[[object]]\nname = \"o{i}\"\nclass = \"place\"\n"));
    }
    let err = Scenario::parse(&many).unwrap_err().to_string();
    assert!(
        err.contains("257 objects are more than a scenario may have (256)"),
        "{err}"
    );
}

#[test]
fn roles_must_fit_the_objects_they_are_bound_to() {
    let scenario = |binding: &str, agent_class: &str| {
        format!(
            "world = \"2d\"\n[command]\nverb = \"go\"\nbinding = {{ {binding} }}\n\
             [[object]]\nname = \"agent\"\nclass = \"{agent_class}\"\nx = 0.0\ny = 0.0\n\
             [[object]]\nname = \"place1\"\nclass = \"place\"\nx = 1.0\ny = 0.0\n"
        )
    };
    for (binding, class, expected) in [
        (
            "Robot = \"place1\", Target = \"agent\"",
            "agent",
            "binds Robot to `place1`, but the agent the actions move is `agent`",
        ),
        (
            "Robot = \"agent\", Target = \"agent\"",
            "agent",
            "binds both Robot and Target to `agent`",
        ),
        (
            "Robot = \"agent\", Target = \"place1\"",
            "obstacle",
            "no object of class `agent`",
        ),
    ] {
        let e = Scenario::parse(&scenario(binding, class))
            .unwrap_err()
            .to_string();
        assert!(e.contains(expected), "{binding}: {e}");
    }
    assert!(Scenario::parse(&scenario("Robot = \"agent\", Target = \"place1\"", "agent")).is_ok());
}
