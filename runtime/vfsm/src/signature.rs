//! The `signature` learner, after the original implementation's second learner (Kerr's CAVE
//! signatures, as the authors' March 2011 experiments used it).
//!
//! Where the core-path learner (Algorithm 1) keeps each example's relational states whole, this
//! one keeps only what the examples of a label share:
//!
//! 1. Each trace becomes the *intervals* of its propositions: the maximal runs of steps in which
//!    a proposition holds (`[start, end)` over the compressed trace).
//! 2. Each pair of intervals that are at most [`WINDOW`] steps apart becomes an *Allen relation*
//!    symbol, `(p relation q)`; a trace is the sequence of its symbols in a fixed order
//!    ([`symbols`]).
//! 3. The traces of one label are aligned into a *signature* one after the other: a weighted
//!    global alignment that maximises the weight of the signature's symbols it matches (a match
//!    gains the symbol's weight, leaving a signature symbol unmatched loses it, a new symbol
//!    costs nothing). Matched symbols gain one in weight; new ones enter with weight 1. The
//!    signature remembers, for each example, its own intervals at each position.
//! 4. *Pruning*: with `n` examples, only the symbols of weight above `⌊threshold·n⌋` survive (the
//!    original's rule: strictly above the floor).
//! 5. Each example becomes a *chain* of bit patterns: at each step of its span, the set of
//!    propositions one of its surviving intervals holds; repeats are dropped.
//! 6. The machine is the pattern graph of the chains ([`Machine::from_pattern_chains`]): one
//!    stage per distinct pattern, an edge for each pattern that follows another in some chain,
//!    and each chain's last pattern leading to acceptance (violation for the negative
//!    examples).
//!
//! Every order the learner uses (of intervals, of symbols, of the machine's edges) comes from
//! the examples and from a *rank* of the propositions (their order by name, in a verb model),
//! never from how the propositions happen to be numbered: a model saved and loaded again, whose
//! table numbers them in another order, rebuilds the same machine.
//!
//! The propositions that vary between demonstrations (where a bystander stands, the bearings the
//! agent passes through) do not survive pruning, which is how this learner generalises where
//! the core-path learner keeps every demonstration as a path of its own. The threshold 0 keeps
//! every symbol.

use crate::bitset::BitSet;
use crate::machine::Machine;
use crate::trace::Trace;
use std::collections::BTreeSet;

/// The original's default pruning threshold.
pub const DEFAULT_THRESHOLD: f64 = 0.8;

/// Intervals further apart than this (in steps) are not related (the original's `WINDOW`).
pub const WINDOW: i64 = 5;

/// A maximal run of steps in which a proposition holds: `[start, end)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Interval {
    /// The proposition.
    pub prop: u32,
    /// Its first step.
    pub start: u32,
    /// One past its last step.
    pub end: u32,
}

/// The Allen relations between two intervals ordered earliest-finishing first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Allen {
    /// Same start, same end.
    Equals,
    /// Same start; the first ends first.
    Starts,
    /// Same end; the first starts first.
    Finishes,
    /// The first ends before the second starts.
    Before,
    /// The first ends where the second starts.
    Meets,
    /// The first starts first and ends inside the second.
    Overlaps,
    /// The first lies inside the second.
    During,
}

/// One symbol of a trace: two propositions in an Allen relation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Symbol {
    /// The proposition of the interval that finishes first.
    pub first: u32,
    /// Their relation.
    pub relation: Allen,
    /// The other proposition.
    pub second: u32,
}

/// A symbol with the two intervals it relates in its trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Occurrence {
    symbol: Symbol,
    intervals: (Interval, Interval),
}

/// A proposition's place in the order that breaks ties (in a verb model: its name's order).
pub type Rank<'a> = &'a dyn Fn(u32) -> u32;

/// Ranks propositions by their numbers.
pub fn by_number(prop: u32) -> u32 {
    prop
}

/// The intervals of a trace, earliest finishing first (ties: earlier start, lower rank).
pub fn intervals(trace: &[BitSet], rank: Rank<'_>) -> Vec<Interval> {
    let mut open: std::collections::BTreeMap<u32, u32> = std::collections::BTreeMap::new();
    let mut out = Vec::new();
    for (t, state) in trace.iter().enumerate() {
        let t = t as u32;
        open.retain(|&prop, &mut start| {
            let holds = state.contains(prop);
            if !holds {
                out.push(Interval {
                    prop,
                    start,
                    end: t,
                });
            }
            holds
        });
        for prop in state.iter() {
            open.entry(prop).or_insert(t);
        }
    }
    let end = trace.len() as u32;
    out.extend(
        open.into_iter()
            .map(|(prop, start)| Interval { prop, start, end }),
    );
    out.sort_by_key(|i| (i.end, i.start, rank(i.prop)));
    out
}

/// The relation of `a` to `b`, where `a` finishes no later than `b`; `None` when they are more
/// than [`WINDOW`] steps apart.
fn relation(a: &Interval, b: &Interval) -> Option<Allen> {
    if i64::from(b.start) - i64::from(a.end) >= WINDOW {
        return None;
    }
    Some(if a.start == b.start && a.end == b.end {
        Allen::Equals
    } else if a.start == b.start {
        Allen::Starts
    } else if a.start > b.start {
        Allen::During
    } else if a.end < b.start {
        Allen::Before
    } else if a.end == b.start {
        Allen::Meets
    } else if a.end < b.end {
        Allen::Overlaps
    } else {
        Allen::Finishes
    })
}

/// A trace's symbols in the original's order: by the later end of the pair, then the earlier
/// start, then the first interval's end, the second's start, and the propositions' ranks.
pub fn symbols(trace: &[BitSet], rank: Rank<'_>) -> Vec<Symbol> {
    occurrences(trace, rank)
        .into_iter()
        .map(|o| o.symbol)
        .collect()
}

fn occurrences(trace: &[BitSet], rank: Rank<'_>) -> Vec<Occurrence> {
    let ivs = intervals(trace, rank);
    let mut out = Vec::new();
    for (i, a) in ivs.iter().enumerate() {
        for b in &ivs[i + 1..] {
            if let Some(relation) = relation(a, b) {
                out.push(Occurrence {
                    symbol: Symbol {
                        first: a.prop,
                        relation,
                        second: b.prop,
                    },
                    intervals: (*a, *b),
                });
            }
        }
    }
    out.sort_by_key(|o| {
        let (a, b) = o.intervals;
        (
            a.end.max(b.end),
            a.start.min(b.start),
            a.end,
            b.start,
            rank(a.prop),
            rank(b.prop),
        )
    });
    out
}

/// The signature of the examples of one label, with each example's intervals at each of its
/// positions.
#[derive(Clone, Debug, Default)]
pub struct Signature {
    /// The symbols and their weights (how many examples matched each).
    symbols: Vec<(Symbol, u32)>,
    /// Per example, per position: its two intervals there, if it has that symbol.
    rows: Vec<Vec<Option<(Interval, Interval)>>>,
    /// Per example: its length (compressed steps) and its last state.
    ends: Vec<(u32, BitSet)>,
}

/// One step of an alignment of the signature (`a`) with a new trace (`b`).
#[derive(Clone, Copy)]
enum Step {
    Match(usize, usize),
    Insert(usize),
    Delete(usize),
}

impl Signature {
    /// The signature of `traces`, aligned in order.
    pub fn of(traces: &[Trace], rank: Rank<'_>) -> Signature {
        let mut s = Signature::default();
        for t in traces {
            s.add(t.states(), rank);
        }
        s
    }

    /// How many examples it holds.
    pub fn examples(&self) -> usize {
        self.rows.len()
    }

    /// The symbols and their weights.
    pub fn symbols(&self) -> &[(Symbol, u32)] {
        &self.symbols
    }

    /// Aligns one more example into the signature.
    pub fn add(&mut self, trace: &[BitSet], rank: Rank<'_>) {
        let seq = occurrences(trace, rank);
        let steps = self.align(&seq);
        let mut symbols = Vec::with_capacity(steps.len());
        let mut rows: Vec<Vec<Option<(Interval, Interval)>>> =
            vec![Vec::with_capacity(steps.len()); self.rows.len() + 1];
        let new = self.rows.len();
        for step in steps {
            match step {
                Step::Match(i, j) => {
                    symbols.push((self.symbols[i].0, self.symbols[i].1 + 1));
                    for (r, row) in self.rows.iter().enumerate() {
                        rows[r].push(row[i]);
                    }
                    rows[new].push(Some(seq[j].intervals));
                }
                Step::Delete(i) => {
                    symbols.push(self.symbols[i]);
                    for (r, row) in self.rows.iter().enumerate() {
                        rows[r].push(row[i]);
                    }
                    rows[new].push(None);
                }
                Step::Insert(j) => {
                    symbols.push((seq[j].symbol, 1));
                    for row in rows.iter_mut().take(new) {
                        row.push(None);
                    }
                    rows[new].push(Some(seq[j].intervals));
                }
            }
        }
        self.symbols = symbols;
        self.rows = rows;
        self.ends.push((
            trace.len() as u32,
            trace.last().cloned().unwrap_or_default(),
        ));
    }

    /// The propositions every example ends in (none without examples).
    pub fn goal(&self) -> BitSet {
        let mut ends = self.ends.iter().map(|(_, last)| last);
        let Some(first) = ends.next() else {
            return BitSet::default();
        };
        let mut goal = first.clone();
        for last in ends {
            goal = BitSet::from_indices(goal.iter().filter(|&p| last.contains(p)));
        }
        goal
    }

    /// The best alignment of the signature with `seq`, in order: a match gains the signature
    /// symbol's weight, an unmatched signature symbol loses it, an unmatched new symbol is free.
    /// Ties prefer a match, then an insertion (the original's order).
    fn align(&self, seq: &[Occurrence]) -> Vec<Step> {
        let (n, m) = (self.symbols.len(), seq.len());
        let w = |i: usize| i64::from(self.symbols[i].1);
        // score[i][j]: the best score of the first i signature symbols against the first j.
        let mut score = vec![vec![0i64; m + 1]; n + 1];
        for i in 1..=n {
            score[i][0] = score[i - 1][0] - w(i - 1);
            for j in 1..=m {
                let matched = (self.symbols[i - 1].0 == seq[j - 1].symbol)
                    .then(|| score[i - 1][j - 1] + w(i - 1));
                let insert = score[i][j - 1];
                let delete = score[i - 1][j] - w(i - 1);
                score[i][j] = matched.unwrap_or(i64::MIN).max(insert).max(delete);
            }
        }
        let mut steps = Vec::with_capacity(n + m);
        let (mut i, mut j) = (n, m);
        while i > 0 || j > 0 {
            if i > 0
                && j > 0
                && self.symbols[i - 1].0 == seq[j - 1].symbol
                && score[i][j] == score[i - 1][j - 1] + w(i - 1)
            {
                steps.push(Step::Match(i - 1, j - 1));
                i -= 1;
                j -= 1;
            } else if j > 0 && score[i][j] == score[i][j - 1] {
                steps.push(Step::Insert(j - 1));
                j -= 1;
            } else {
                steps.push(Step::Delete(i - 1));
                i -= 1;
            }
        }
        steps.reverse();
        steps
    }

    /// The weight a symbol must exceed to survive pruning at `threshold`: `⌊threshold·n⌋`.
    pub fn floor(&self, threshold: f64) -> u32 {
        let floor = (threshold * self.examples() as f64).floor();
        if floor.is_finite() && floor > 0.0 {
            floor as u32
        } else {
            0
        }
    }

    /// The positions that survive pruning at `threshold`: weight above `⌊threshold·n⌋`.
    pub fn surviving(&self, threshold: f64) -> Vec<usize> {
        self.surviving_above(self.floor(threshold))
    }

    fn surviving_above(&self, min: u32) -> Vec<usize> {
        (0..self.symbols.len())
            .filter(|&i| self.symbols[i].1 > min)
            .collect()
    }

    /// Each example's chain of bit patterns over its surviving intervals (an example with none
    /// gives no chain).
    pub fn chains(&self, threshold: f64) -> Vec<Vec<BitSet>> {
        self.chains_above(self.floor(threshold))
    }

    /// The chains of the examples with the symbols of weight above `min`; where none survives
    /// `min`, the highest lower floor that leaves one (see [`machine`]).
    pub fn chains_at_least_one(&self, threshold: f64) -> Vec<Vec<BitSet>> {
        let mut min = self.floor(threshold);
        loop {
            let chains = self.chains_above(min);
            if !chains.is_empty() || min == 0 {
                return chains;
            }
            min -= 1;
        }
    }

    fn chains_above(&self, min: u32) -> Vec<Vec<BitSet>> {
        let keep = self.surviving_above(min);
        let goal = self.goal();
        self.rows
            .iter()
            .zip(&self.ends)
            .filter_map(|(row, (len, _))| {
                let mut ivs: BTreeSet<Interval> = keep
                    .iter()
                    .filter_map(|&p| row[p])
                    .flat_map(|(a, b)| [a, b])
                    .collect();
                let start = ivs.iter().map(|i| i.start).min()?;
                let end = ivs.iter().map(|i| i.end).max()?;
                // A chain that reaches its example's end ends in what every example ends in:
                // the goal's propositions relate differently to what comes before them from
                // one example to the next (`At` meets `InFrontOf` in one, finishes
                // `DistanceDecreased` in another), so no symbol of theirs may survive pruning,
                // and the machine would accept before the goal is reached.
                if end == *len {
                    ivs.extend(goal.iter().map(|prop| Interval {
                        prop,
                        start: len - 1,
                        end: *len,
                    }));
                }
                let mut chain: Vec<BitSet> = Vec::new();
                for t in start..end {
                    let pattern = BitSet::from_indices(
                        ivs.iter()
                            .filter(|i| i.start <= t && t < i.end)
                            .map(|i| i.prop),
                    );
                    if chain.last() != Some(&pattern) {
                        chain.push(pattern);
                    }
                }
                Some(chain)
            })
            .collect()
    }
}

/// The machine the signature learner builds from the examples of each label.
///
/// Where pruning leaves no positive chain at all (a few examples that share no symbol in every
/// one of them: with 4 examples the floor is 3, so a symbol must be in all 4), the original
/// built a machine with no path to success, and the agent stood still. Ours lowers the floor
/// one example at a time until a chain survives: the most specific machine the examples give.
pub fn machine(positive: &[Trace], negative: &[Trace], threshold: f64, rank: Rank<'_>) -> Machine {
    let pos = Signature::of(positive, rank).chains_at_least_one(threshold);
    let neg = Signature::of(negative, rank).chains(threshold);
    Machine::from_pattern_chains(pos.iter().map(Vec::as_slice), neg.iter().map(Vec::as_slice))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(ix: &[u32]) -> BitSet {
        BitSet::from_indices(ix.iter().copied())
    }

    #[test]
    fn intervals_are_the_runs_of_each_proposition() {
        let t = [s(&[0, 1]), s(&[0]), s(&[2]), s(&[0, 2])];
        assert_eq!(
            intervals(&t, &by_number),
            vec![
                Interval {
                    prop: 1,
                    start: 0,
                    end: 1
                },
                Interval {
                    prop: 0,
                    start: 0,
                    end: 2
                },
                Interval {
                    prop: 2,
                    start: 2,
                    end: 4
                },
                Interval {
                    prop: 0,
                    start: 3,
                    end: 4
                },
            ]
        );
    }

    #[test]
    fn relations_follow_the_original() {
        let iv = |start, end| Interval {
            prop: 0,
            start,
            end,
        };
        assert_eq!(relation(&iv(0, 2), &iv(0, 2)), Some(Allen::Equals));
        assert_eq!(relation(&iv(0, 1), &iv(0, 2)), Some(Allen::Starts));
        assert_eq!(relation(&iv(1, 2), &iv(0, 2)), Some(Allen::During));
        assert_eq!(relation(&iv(0, 1), &iv(2, 3)), Some(Allen::Before));
        assert_eq!(relation(&iv(0, 1), &iv(1, 3)), Some(Allen::Meets));
        assert_eq!(relation(&iv(0, 2), &iv(1, 3)), Some(Allen::Overlaps));
        assert_eq!(relation(&iv(0, 3), &iv(1, 3)), Some(Allen::Finishes));
        assert_eq!(relation(&iv(0, 1), &iv(6, 7)), None);
    }

    #[test]
    fn what_the_examples_share_survives_and_the_rest_is_pruned() {
        // Props 0 then 1 in every example; prop 2 (a bystander's bearing) in one only.
        let traces: Vec<Trace> = (0..5)
            .map(|k| {
                let extra = if k == 0 { vec![2] } else { vec![] };
                let mut first = vec![0];
                first.extend(&extra);
                Trace::new([s(&first), s(&[1])])
            })
            .collect();
        let sig = Signature::of(&traces, &by_number);
        assert_eq!(sig.examples(), 5);
        let chains = sig.chains(DEFAULT_THRESHOLD);
        assert_eq!(chains.len(), 5);
        for c in &chains {
            assert_eq!(c, &vec![s(&[0]), s(&[1])]);
        }
        // Threshold 0 keeps the bystander in the example that had it.
        assert_eq!(sig.chains(0.0)[0], vec![s(&[0, 2]), s(&[1])]);
    }

    #[test]
    fn where_pruning_leaves_nothing_the_floor_is_lowered_until_a_chain_survives() {
        // Four examples; 0 then 1 in three of them, 3 then 1 in the fourth: no symbol is in all
        // four, and the floor of 4 examples at 0.8 is 3.
        let traces: Vec<Trace> = (0..4)
            .map(|k| Trace::new([s(&[if k == 3 { 3 } else { 0 }]), s(&[1])]))
            .collect();
        let sig = Signature::of(&traces, &by_number);
        assert!(sig.chains(DEFAULT_THRESHOLD).is_empty());
        let chains = sig.chains_at_least_one(DEFAULT_THRESHOLD);
        assert_eq!(chains.len(), 3, "the three that share (0 meets 1)");
        assert!(chains.iter().all(|c| c == &vec![s(&[0]), s(&[1])]));
        let m = machine(&traces, &[], DEFAULT_THRESHOLD, &by_number);
        assert!(m.state_count() > 3, "a machine with a path to success");
    }

    #[test]
    fn chains_end_in_what_every_example_ends_in() {
        // Thirteen traces of `go` in 3D (0 = At, 2/3 = DistanceConstant/Decreased, 4-6 = the
        // bearings): every one ends in At, but At relates differently to what comes before it
        // (it finishes a run of DistanceDecreased in ten, equals one in three), so no symbol
        // with At is in more than ⌊0.8 · 13⌋ = 10 of them.
        let examples: [&[&[u32]]; 13] = [
            &[&[5], &[2, 5], &[2, 4], &[0, 3, 4]],
            &[&[6], &[2, 6], &[2, 4], &[0, 3, 6]],
            &[&[4], &[3, 4], &[2, 4], &[0, 3, 4]],
            &[&[6], &[2, 6], &[3, 6], &[2, 4], &[3, 4], &[0, 3, 6]],
            &[
                &[6],
                &[2, 6],
                &[3, 6],
                &[2, 4],
                &[3, 4],
                &[3, 4],
                &[0, 3, 6],
            ],
            &[
                &[6],
                &[2, 6],
                &[3, 6],
                &[2, 4],
                &[3, 4],
                &[3, 4],
                &[0, 3, 6],
            ],
            &[
                &[4],
                &[2, 6],
                &[3, 6],
                &[2, 6],
                &[3, 6],
                &[3, 6],
                &[2, 6],
                &[3, 6],
                &[2, 4],
                &[3, 4],
                &[0, 3, 6],
            ],
            &[&[4], &[3, 4], &[3, 4], &[3, 4], &[0, 3, 4]],
            &[&[5], &[2, 5], &[2, 4], &[3, 4], &[3, 4], &[0, 3, 4]],
            &[&[5], &[2, 5], &[3, 5], &[2, 4], &[3, 4], &[0, 3, 5]],
            &[&[5], &[2, 5], &[2, 4], &[3, 4], &[0, 3, 4]],
            &[&[5], &[2, 5], &[3, 5], &[2, 4], &[0, 3, 5]],
            &[
                &[1],
                &[1, 2],
                &[2, 5],
                &[2, 4],
                &[3, 5],
                &[2, 4],
                &[3, 4],
                &[0, 3, 5],
            ],
        ];
        let traces: Vec<Trace> = examples
            .iter()
            .map(|e| Trace::new(e.iter().map(|p| s(p))))
            .collect();
        const ALL: f64 = DEFAULT_THRESHOLD;
        let sig = Signature::of(&traces, &by_number);

        assert_eq!(sig.goal(), s(&[0, 3]));
        let surviving = sig.surviving(ALL);
        assert!(!surviving.is_empty());
        assert!(surviving.iter().all(|&i| {
            let sym = sig.symbols()[i].0;
            sym.first != 0 && sym.second != 0
        }));
        let chains = sig.chains(ALL);
        assert!(!chains.is_empty());
        for c in &chains {
            assert!(c.last().unwrap().contains(0), "{c:?}");
        }
        // Closing in without arriving is not a success.
        let m = machine(&traces, &[], ALL, &by_number);
        let short = [s(&[6]), s(&[2, 6]), s(&[3, 6]), s(&[2, 4]), s(&[3, 4])];
        assert_ne!(
            m.run(short.iter(), crate::MatchMode::AllMatching),
            crate::Outcome::Success
        );
        for c in &chains {
            assert_eq!(
                m.run(c.iter(), crate::MatchMode::AllMatching),
                crate::Outcome::Success
            );
        }
    }
}
