//! One teaching loop for every teacher: a person who judges as the automatic teacher does, and
//! types the actions of its demonstrations, teaches the same episodes and the same model.

use enact_exec::Execution;
use enact_teach::lexicon::Lexicon;
use enact_teach::session::{Demonstration, Judge};
use enact_teach::{Engine, Person, Prompter, Task, TeachError, Teacher, TeachingSession};
use enact_vfsm::Label;
use enact_worlds::WorldKind;
use std::collections::VecDeque;

/// The automatic teacher, noting what it said so that a person can say it again.
struct Noting<'t> {
    teacher: &'t Teacher,
    keys: Vec<char>,
    lines: Vec<String>,
}

impl Judge for Noting<'_> {
    fn judge(
        &mut self,
        episode: u32,
        task: &Task,
        execution: &Execution,
    ) -> Result<Option<Label>, TeachError> {
        let label = (&mut self.teacher).judge(episode, task, execution)?;
        self.keys.push(match label {
            Some(Label::Success) => 's',
            Some(Label::Incomplete) => 'i',
            Some(Label::Violation) => 'v',
            None => 'q',
        });
        Ok(label)
    }

    fn demonstrate(
        &mut self,
        task: &Task,
        seed: u64,
        label: Label,
    ) -> Result<Option<Demonstration>, TeachError> {
        let demo = (&mut self.teacher).demonstrate(task, seed, label)?;
        if let Some(d) = &demo {
            // The person types the same actions; the automatic teacher's failed demonstrations
            // would teach nothing, and a person's are taken as successes.
            assert_eq!(
                d.label,
                Label::Success,
                "a demonstration in {} failed",
                task.name
            );
            let actions: Vec<&str> = d
                .execution
                .steps
                .iter()
                .map(|s| s.action.as_str())
                .collect();
            self.lines.push(actions.join(" "));
        }
        Ok(demo)
    }
}

/// A person reading their answers from a script, and nothing printed.
struct Script {
    keys: VecDeque<char>,
    lines: VecDeque<String>,
    said: Vec<String>,
}

impl Prompter for Script {
    fn say(&mut self, text: &str) {
        self.said.push(text.to_string());
    }
    fn key(&mut self, _prompt: &str) -> Result<Option<char>, TeachError> {
        Ok(self.keys.pop_front())
    }
    fn line(&mut self, _prompt: &str) -> Result<Option<String>, TeachError> {
        Ok(self.lines.pop_front())
    }
}

fn session(lexicon: &Lexicon) -> TeachingSession<'_> {
    TeachingSession::open(lexicon, "go", WorldKind::ThreeD, Engine::Native, None, 3).unwrap()
}

#[test]
fn a_person_judging_as_the_teacher_teaches_the_same_episodes() {
    const EPISODES: u32 = 5;
    let dir = tempfile::tempdir().unwrap();
    let (automatic, by_hand) = (
        Lexicon::open(&dir.path().join("automatic")).unwrap(),
        Lexicon::open(&dir.path().join("by-hand")).unwrap(),
    );
    let teacher = Teacher::builtin(WorldKind::ThreeD, "go").unwrap();
    let mut noting = Noting {
        teacher: &teacher,
        keys: Vec::new(),
        lines: Vec::new(),
    };
    let mut first = session(&automatic);
    let taught = first
        .run(&mut noting, Some(EPISODES), false, &mut |_| Ok(()))
        .unwrap();
    assert_eq!(taught, EPISODES);
    assert!(
        !noting.lines.is_empty() && noting.keys.contains(&'s'),
        "the run demonstrates and succeeds: {:?}",
        noting.keys
    );

    // The person: the same keys, the same demonstrations, then `q`.
    let mut keys: VecDeque<char> = noting.keys.iter().copied().collect();
    keys.push_back('q');
    let signature = first.signature().clone();
    let mut person = Person::new(
        Script {
            keys,
            lines: noting.lines.iter().cloned().collect(),
            said: Vec::new(),
        },
        signature,
    );
    let mut second = session(&by_hand);
    let taught = second
        .run(&mut person, None, false, &mut |_| Ok(()))
        .unwrap();
    assert_eq!(
        taught, EPISODES,
        "the person stopped with `q` after the same episodes"
    );

    // Same episodes (planning time aside: it is measured), same traces, same model.
    let without_time = |lexicon: &Lexicon| {
        let entry = lexicon.get("go").unwrap().unwrap();
        let episodes: Vec<_> = entry
            .episodes
            .iter()
            .map(|e| {
                let mut e = e.clone();
                e.planning_ms = 0.0;
                e
            })
            .collect();
        let traces: Vec<_> = entry
            .traces
            .iter()
            .map(|t| (t.episode, t.label, t.states.clone()))
            .collect();
        (
            episodes,
            traces,
            serde_json::to_string(&entry.model).unwrap(),
            entry.progress,
        )
    };
    assert_eq!(without_time(&automatic), without_time(&by_hand));
    assert!(person
        .prompter
        .said
        .iter()
        .any(|l| l == "learned from your demonstration"));
}
