//! A* for deterministic worlds: unit step cost, Φ as the heuristic, an expansion cap.
//!
//! Φ is admissible and consistent (see `enact-vfsm`), so a plan found is a shortest one. When
//! the cap is reached first, the plan leads to the most promising node seen (lowest Φ, then
//! fewest steps), so that an executor that replans every step still makes progress; such a
//! plan has `reaches_goal = false`. Violated nodes are never expanded.
//!
//! A node whose steps so far plus Φ exceed the depth left cannot reach the goal in time (Φ
//! never overestimates), so it is never expanded: a search whose goal is out of reach ends
//! when the reachable part is spent instead of at the cap. Along any path f = g + Φ never
//! falls (Φ is consistent), so the nodes expanded before the goal or the cap are the same as
//! without the bound; only the hopeless tail of a search is cut.
//!
//! [`astar_continuing`] is what an executor calls once per step: in a deterministic world the
//! step it takes is the one its plan predicted, so the rest of that plan is still the search's
//! answer and need not be searched again (the authors' executor followed its plan the same way,
//! replanning only when it "fell off the garden path"). A plan that stopped at the expansion
//! cap is followed to its end while it still leads to a node of lower Φ than the one reached:
//! a search from there sees farther than one from a step along the way, which would explore
//! the same ground again. One exception: where Φ falls along the plan (the execution entered
//! a later stage of the verb), one search is made from there, since its cap now reaches
//! farther into the stages ahead; the low-Φ node a cut-off plan ends at can be a dead end
//! that the goal's real path turns away from. If that search finds no goal either, its plan
//! is followed to its end without another.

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
    /// Φ of the node the last decision was made at.
    last_heuristic: u32,
    /// Whether this plan came from a search made where Φ fell, or continues one that did.
    searched_where_phi_fell: bool,
}

impl GardenPath {
    /// Forgets the last plan (a new execution begins).
    pub fn clear(&mut self) {
        *self = GardenPath::default();
    }
}

/// One decision of an execution: the rest of the last plan where the execution stands where
/// that plan said it would and the rest still holds in the model (it reaches the goal, or a
/// node of lower Φ than the root), else a new [`astar`] search. Where Φ fell since the last
/// decision, a plan not itself from a search made where Φ fell is searched again instead of
/// followed (module docs). `path` is updated for the next decision, which is expected after
/// the plan's first action with one step less left. A continued plan reports 0 expansions.
pub fn astar_continuing<M: Mdp>(
    model: &mut M,
    config: AstarConfig,
    path: &mut GardenPath,
) -> Result<Plan, M::Error> {
    let root = model.root();
    let root_heuristic = model.heuristic(root)?;
    let mut searched_where_phi_fell = false;
    let plan = match path.expected {
        Some(expected) if expected == (model.fingerprint(root)?, config.max_depth) => {
            let phi_fell = root_heuristic.is_some_and(|h| h < path.last_heuristic);
            if phi_fell && !path.searched_where_phi_fell {
                searched_where_phi_fell = true;
                astar(model, config)?
            } else {
                match follow(model, root, root_heuristic, &path.rest)? {
                    Some(plan) => {
                        searched_where_phi_fell = path.searched_where_phi_fell;
                        plan
                    }
                    None => astar(model, config)?,
                }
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
            path.last_heuristic = root_heuristic.unwrap_or(u32::MAX);
            path.searched_where_phi_fell = searched_where_phi_fell;
        }
    }
    Ok(plan)
}

/// `actions` from `root` (of Φ `root_heuristic`) in the model, as a plan: up to the goal where
/// they reach it, whole where they end at a lower Φ than the root's, else `None`.
fn follow<M: Mdp>(
    model: &mut M,
    root: M::Node,
    root_heuristic: Option<u32>,
    actions: &[u32],
) -> Result<Option<Plan>, M::Error> {
    let Some(h0) = root_heuristic else {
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
}

/// Searches from the model's root.
pub fn astar<M: Mdp>(model: &mut M, config: AstarConfig) -> Result<Plan, M::Error> {
    search(model, config, true)
}

/// A*, with `bounded` cutting nodes that cannot reach the goal in the depth left (the module
/// docs; unbounded only to test that the bound changes no plan that reaches the goal).
fn search<M: Mdp>(model: &mut M, config: AstarConfig, bounded: bool) -> Result<Plan, M::Error> {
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
    }];
    // Ordered by f, then h (deeper among equals), then insertion order.
    let mut open: BinaryHeap<Reverse<(u32, u32, usize)>> = BinaryHeap::new();
    open.push(Reverse((h0, h0, 0)));
    let mut seen: HashSet<u64> = HashSet::new();
    seen.insert(model.fingerprint(root)?);
    // The plan's end if no goal is found: the root is replaced by the first node generated,
    // a node out of reach in time by any that is not, then the lowest Φ, then the fewest steps.
    let mut best = 0usize;
    let mut best_rank = (false, h0, 0);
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
            });
            let j = nodes.len() - 1;
            if t.succeeded() {
                return Ok(Plan {
                    actions: plan_to(&nodes, j),
                    expanded,
                    reaches_goal: true,
                });
            }
            let out_of_reach = bounded && g + h > config.max_depth;
            let rank = (out_of_reach, h, g);
            if best == 0 || rank < best_rank {
                (best, best_rank) = (j, rank);
            }
            if !t.terminal && !out_of_reach {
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
        let mut model = Corridor { root: 0, goal: 20 };
        let mut path = GardenPath::default();
        let first = astar_continuing(&mut model, capped(4, 30), &mut path).unwrap();
        assert!(!first.reaches_goal);
        assert!(first.expanded > 0);
        assert_eq!(first.actions, vec![1; first.actions.len()]);
        // The execution took the first action and stands where the plan said, one stage on:
        // Φ fell, so it searches once from there.
        model.root = 1;
        let second = astar_continuing(&mut model, capped(4, 29), &mut path).unwrap();
        assert!(second.expanded > 0 && !second.reaches_goal);
        // That search found no goal: its plan is followed to its end, however Φ falls.
        for (k, x) in (2..=4).enumerate() {
            model.root = x;
            let next = astar_continuing(&mut model, capped(4, 28 - k as u32), &mut path).unwrap();
            assert_eq!(next.expanded, 0);
            assert_eq!(next.actions, second.actions[k + 1..].to_vec());
        }
        // Spent: a new search, whose plan is searched again where Φ first falls along it.
        model.root = 5;
        assert!(searched(&mut model, capped(4, 25), &mut path));
        model.root = 6;
        assert!(searched(&mut model, capped(4, 24), &mut path));
        model.root = 7;
        assert!(!searched(&mut model, capped(4, 23), &mut path));
        // Off the path (pushed back to 0), or with other steps left: a new search.
        model.root = 0;
        assert!(searched(&mut model, capped(4, 22), &mut path));
        model.root = 1;
        let mut elsewhere = GardenPath::default();
        astar_continuing(&mut model, capped(4, 29), &mut elsewhere).unwrap();
        model.root = 2;
        assert!(searched(&mut model, capped(4, 20), &mut elsewhere));
    }

    #[test]
    fn a_goal_out_of_reach_in_the_steps_left_is_not_searched_for() {
        // 50 cells to go with 30 steps left: every node is out of reach, the search expands
        // the root only and heads for the goal.
        let mut model = Corridor { root: 0, goal: 50 };
        let bounded = astar(&mut model, capped(10_000, 30)).unwrap();
        assert_eq!(
            (bounded.expanded, bounded.actions.as_slice()),
            (1, &[1][..])
        );
        let unbounded = search(&mut model, capped(10_000, 30), false).unwrap();
        assert!(unbounded.expanded >= 30);
        assert!(!bounded.reaches_goal && !unbounded.reaches_goal);
        // In reach: the same plan either way.
        let mut model = Corridor { root: 0, goal: 20 };
        assert_eq!(
            astar(&mut model, capped(10_000, 30)).unwrap(),
            search(&mut model, capped(10_000, 30), false).unwrap()
        );
    }

    /// A random graph: `actions` successors per node, the goal node 0, Φ the exact distance
    /// to it divided by `scale` (consistent for any scale; unreachable nodes far).
    #[derive(Debug, Clone)]
    struct Graph {
        next: Vec<Vec<usize>>,
        heuristic: Vec<u32>,
        root: usize,
    }

    impl Graph {
        fn new(next: Vec<Vec<usize>>, root: usize, scale: u32) -> Graph {
            let n = next.len();
            let mut distance = vec![u32::MAX; n];
            distance[0] = 0;
            // Bellman-Ford on unit edges: n rounds suffice.
            for _ in 0..n {
                for v in 0..n {
                    for &w in &next[v] {
                        if distance[w] != u32::MAX {
                            distance[v] = distance[v].min(distance[w] + 1);
                        }
                    }
                }
            }
            let heuristic = distance
                .iter()
                .map(|&d| if d == u32::MAX { 1_000 } else { d / scale })
                .collect();
            Graph {
                next,
                heuristic,
                root,
            }
        }
    }

    impl Mdp for Graph {
        type Node = usize;
        type Error = Infallible;
        fn root(&mut self) -> usize {
            self.root
        }
        fn action_count(&mut self) -> u32 {
            self.next[0].len() as u32
        }
        fn step(&mut self, x: usize, a: u32, _seed: u64) -> Result<Transition<usize>, Infallible> {
            let next = self.next[x][a as usize];
            Ok(Transition {
                next,
                reward: 0.0,
                terminal: next == 0,
                heuristic: Some(self.heuristic[next]),
            })
        }
        fn heuristic(&mut self, x: usize) -> Result<Option<u32>, Infallible> {
            Ok(Some(self.heuristic[x]))
        }
        fn fingerprint(&mut self, x: usize) -> Result<u64, Infallible> {
            Ok(x as u64)
        }
    }

    fn graphs() -> impl proptest::strategy::Strategy<Value = Graph> {
        use proptest::prelude::*;
        (2usize..40, 1usize..4).prop_flat_map(|(n, actions)| {
            (
                proptest::collection::vec(proptest::collection::vec(0..n, actions), n),
                1..n,
                1u32..4,
            )
                .prop_map(|(next, root, scale)| Graph::new(next, root, scale))
        })
    }

    proptest::proptest! {
        /// The depth bound changes no search that reaches the goal: the same plan, the same
        /// expansions.
        #[test]
        fn the_depth_bound_changes_no_plan_that_reaches_the_goal(
            mut graph in graphs(),
            cap in 1u64..200,
            depth in 1u32..12,
        ) {
            let config = capped(cap, depth);
            let unbounded = search(&mut graph, config, false).unwrap();
            let bounded = astar(&mut graph, config).unwrap();
            if unbounded.reaches_goal {
                proptest::prop_assert_eq!(&bounded, &unbounded);
            }
            proptest::prop_assert!(bounded.expanded <= unbounded.expanded);
            proptest::prop_assert_eq!(bounded.reaches_goal, unbounded.reaches_goal);
        }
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
