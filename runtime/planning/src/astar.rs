//! A* for deterministic worlds: unit step cost, Φ as the heuristic, an expansion cap.
//!
//! Φ is admissible and consistent (see `enact-vfsm`), so a plan found is a shortest one. When
//! the cap is reached first, the plan leads to the most promising node seen (lowest Φ, then
//! fewest steps), so that an executor that replans every step still makes progress; such a
//! plan has `reaches_goal = false`. Violated nodes are never expanded.
//!
//! [`astar_continuing`] is what an executor calls once per step: in a deterministic world the
//! step it takes is the one its plan predicted, so the rest of that plan is still the search's
//! answer and need not be searched again (the authors' executor followed its plan the same way,
//! replanning only when it "fell off the garden path"). A plan that stopped at the expansion
//! cap is followed to its end while it still leads to a node of lower Φ than the one reached:
//! a search from there sees farther than one from a step along the way, which would explore
//! the same ground again.

use crate::{Mdp, Plan};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

/// A*'s settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AstarConfig {
    /// Most nodes expanded per search (the paper: 10,000).
    pub max_expansions: u64,
    /// Deepest plan considered (the execution's remaining steps).
    pub max_depth: u32,
}

impl Default for AstarConfig {
    fn default() -> Self {
        AstarConfig {
            max_expansions: 10_000,
            max_depth: 30,
        }
    }
}

/// What an executor's A* remembers between two decisions: the rest of the last plan and the
/// node it expects to stand on when it asks again. Empty at the start of an execution.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GardenPath {
    /// The fingerprint of the node the last plan's first action leads to, and the steps the
    /// execution then has left.
    expected: Option<(u64, u32)>,
    /// The last plan without its first action.
    rest: Vec<u32>,
}

impl GardenPath {
    /// Forgets the last plan (a new execution begins).
    pub fn clear(&mut self) {
        *self = GardenPath::default();
    }
}

/// One decision of an execution: the rest of the last plan where the execution stands where
/// that plan said it would and the rest still holds in the model (it reaches the goal, or a
/// node of lower Φ than the root), else a new [`astar`] search. `path` is updated for the
/// next decision, which is expected after the plan's first action with one step less left.
/// A continued plan reports 0 expansions.
pub fn astar_continuing<M: Mdp>(
    model: &mut M,
    config: AstarConfig,
    path: &mut GardenPath,
) -> Result<Plan, M::Error> {
    let root = model.root();
    let plan = match path.expected {
        Some(expected) if expected == (model.fingerprint(root)?, config.max_depth) => {
            match follow(model, root, &path.rest)? {
                Some(plan) => plan,
                None => astar(model, config)?,
            }
        }
        _ => astar(model, config)?,
    };
    path.clear();
    if let Some((&first, rest)) = plan.actions.split_first() {
        if !plan.reaches_goal && !rest.is_empty() && config.max_depth > 1 {
            let next = model.step(root, first, 0)?.next;
            path.expected = Some((model.fingerprint(next)?, config.max_depth - 1));
            path.rest = rest.to_vec();
        }
    }
    Ok(plan)
}

/// `actions` from `root` in the model, as a plan: up to the goal where they reach it, whole
/// where they end at a lower Φ than the root's, else `None`.
fn follow<M: Mdp>(model: &mut M, root: M::Node, actions: &[u32]) -> Result<Option<Plan>, M::Error> {
    let Some(h0) = model.heuristic(root)? else {
        return Ok(None);
    };
    let mut node = root;
    let mut h = h0;
    for (k, &a) in actions.iter().enumerate() {
        let t = model.step(node, a, 0)?;
        let Some(next_h) = t.heuristic else {
            return Ok(None);
        };
        if t.succeeded() {
            return Ok(Some(Plan {
                actions: actions[..=k].to_vec(),
                expanded: 0,
                reaches_goal: true,
            }));
        }
        if t.terminal {
            return Ok(None);
        }
        (node, h) = (t.next, next_h);
    }
    Ok((!actions.is_empty() && h < h0).then(|| Plan {
        actions: actions.to_vec(),
        expanded: 0,
        reaches_goal: false,
    }))
}

struct SearchNode<N> {
    node: N,
    parent: usize,
    action: u32,
    g: u32,
    h: u32,
}

/// Searches from the model's root.
pub fn astar<M: Mdp>(model: &mut M, config: AstarConfig) -> Result<Plan, M::Error> {
    let root = model.root();
    let Some(h0) = model.heuristic(root)? else {
        return Ok(Plan {
            actions: vec![],
            expanded: 0,
            reaches_goal: false,
        });
    };
    let actions = model.action_count();
    let mut nodes = vec![SearchNode {
        node: root,
        parent: usize::MAX,
        action: 0,
        g: 0,
        h: h0,
    }];
    // Ordered by f, then h (deeper among equals), then insertion order.
    let mut open: BinaryHeap<Reverse<(u32, u32, usize)>> = BinaryHeap::new();
    open.push(Reverse((h0, h0, 0)));
    let mut seen: HashSet<u64> = HashSet::new();
    seen.insert(model.fingerprint(root)?);
    let mut best = 0usize;
    let mut expanded = 0u64;
    let plan_to = |nodes: &[SearchNode<M::Node>], mut i: usize| {
        let mut path = Vec::new();
        while nodes[i].parent != usize::MAX {
            path.push(nodes[i].action);
            i = nodes[i].parent;
        }
        path.reverse();
        path
    };
    while let Some(Reverse((_, _, i))) = open.pop() {
        if expanded >= config.max_expansions {
            break;
        }
        expanded += 1;
        if nodes[i].g >= config.max_depth {
            continue;
        }
        for a in 0..actions {
            let t = model.step(nodes[i].node, a, 0)?;
            let Some(h) = t.heuristic else { continue };
            if !seen.insert(model.fingerprint(t.next)?) {
                continue;
            }
            let g = nodes[i].g + 1;
            nodes.push(SearchNode {
                node: t.next,
                parent: i,
                action: a,
                g,
                h,
            });
            let j = nodes.len() - 1;
            if t.succeeded() {
                return Ok(Plan {
                    actions: plan_to(&nodes, j),
                    expanded,
                    reaches_goal: true,
                });
            }
            if (h, g) < (nodes[best].h, nodes[best].g) || best == 0 {
                best = j;
            }
            if !t.terminal {
                open.push(Reverse((g + h, h, j)));
            }
        }
    }
    Ok(Plan {
        actions: plan_to(&nodes, best),
        expanded,
        reaches_goal: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Transition;
    use std::convert::Infallible;

    /// A corridor of cells `0..=goal`: action 0 steps left, 1 right, 2 waits; Φ is the distance
    /// to the goal.
    struct Corridor {
        root: i64,
        goal: i64,
    }

    impl Mdp for Corridor {
        type Node = i64;
        type Error = Infallible;
        fn root(&mut self) -> i64 {
            self.root
        }
        fn action_count(&mut self) -> u32 {
            3
        }
        fn step(&mut self, x: i64, a: u32, _seed: u64) -> Result<Transition<i64>, Infallible> {
            let next = match a {
                0 => (x - 1).max(0),
                1 => (x + 1).min(self.goal),
                _ => x,
            };
            let done = next == self.goal;
            Ok(Transition {
                next,
                reward: if done { 0.0 } else { -1.0 },
                terminal: done,
                heuristic: Some((self.goal - next) as u32),
            })
        }
        fn heuristic(&mut self, x: i64) -> Result<Option<u32>, Infallible> {
            Ok(Some((self.goal - x) as u32))
        }
        fn fingerprint(&mut self, x: i64) -> Result<u64, Infallible> {
            Ok(x as u64)
        }
    }

    fn capped(expansions: u64, depth: u32) -> AstarConfig {
        AstarConfig {
            max_expansions: expansions,
            max_depth: depth,
        }
    }

    /// Whether the decision searched (rather than continued the last plan).
    fn searched(model: &mut Corridor, config: AstarConfig, path: &mut GardenPath) -> bool {
        astar_continuing(model, config, path).unwrap().expanded > 0
    }

    #[test]
    fn a_plan_cut_off_by_the_cap_is_followed_while_the_execution_keeps_to_it() {
        let mut model = Corridor { root: 0, goal: 50 };
        let mut path = GardenPath::default();
        let first = astar_continuing(&mut model, capped(4, 30), &mut path).unwrap();
        assert!(!first.reaches_goal);
        assert!(first.expanded > 0);
        assert_eq!(first.actions, vec![1; first.actions.len()]);
        // The execution took the first action and stands where the plan said.
        model.root = 1;
        let second = astar_continuing(&mut model, capped(4, 29), &mut path).unwrap();
        assert_eq!(second.expanded, 0);
        assert_eq!(second.actions, first.actions[1..].to_vec());
        // Off the path (pushed back to 0), or with other steps left: a new search.
        model.root = 0;
        assert!(searched(&mut model, capped(4, 28), &mut path));
        model.root = 1;
        let mut elsewhere = GardenPath::default();
        astar_continuing(&mut model, capped(4, 29), &mut elsewhere).unwrap();
        model.root = 2;
        assert!(searched(&mut model, capped(4, 20), &mut elsewhere));
    }

    #[test]
    fn a_plan_that_reaches_the_goal_is_searched_again_and_a_spent_plan_is_not_followed() {
        let mut model = Corridor { root: 0, goal: 5 };
        let mut path = GardenPath::default();
        let first = astar_continuing(&mut model, capped(10_000, 30), &mut path).unwrap();
        assert!(first.reaches_goal);
        assert_eq!(first.actions, vec![1; 5]);
        model.root = 1;
        let second = astar_continuing(&mut model, capped(10_000, 29), &mut path).unwrap();
        assert!(second.expanded > 0);
        assert_eq!(second, astar(&mut model, capped(10_000, 29)).unwrap());
        // A cut-off plan of one action leaves nothing to follow.
        let mut model = Corridor { root: 0, goal: 50 };
        let mut path = GardenPath::default();
        let one = astar_continuing(&mut model, capped(1, 30), &mut path).unwrap();
        assert_eq!(one.actions, vec![1]);
        model.root = 1;
        assert!(searched(&mut model, capped(1, 29), &mut path));
    }
}
