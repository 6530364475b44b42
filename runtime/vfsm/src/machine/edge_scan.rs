//! The general layout: edge labels in one flat array of fixed width, tested in blocks with
//! vector operations.

use super::*;

/// The edges laid out for the tracking loop: one flat array of fixed-width labels per machine.
///
/// Tracking spends most of its time testing edge labels against the observation. With each label
/// a `SmallVec` behind a `Vec` per state, every test branches on inline-or-heap and chases a
/// pointer; compiled to wasm by Cranelift, that loop ran 2.5× slower than native. Fixed-width
/// labels in one array are tested a block at a time with vector operations.
#[derive(Clone, Debug, Default)]
pub(super) struct EdgeScan {
    /// The edges of state `s` are `start[s]..start[s + 1]`.
    pub(super) start: Vec<u32>,
    /// Words per label: 1, 2, 4, or the longest label's width beyond that (then the arrays are
    /// empty).
    pub(super) width: usize,
    /// `width` words per edge, zero-padded.
    pub(super) labels: Vec<u64>,
    /// The target of each edge; [`PADDING`] for the filler edges.
    pub(super) targets: Vec<StateId>,
    /// How many states one step can put at most, from one active state (it stays, and follows
    /// each of its edges) and from all of them.
    pub(super) most_per_state: usize,
    pub(super) most_in_all: usize,
}

/// The target of the filler edges that round each state's edge list up to a whole number of
/// blocks of 4: never pushed. Their labels are all ones, so they rarely even match (only an
/// observation holding every proposition of the label's words), and a match is dropped when its
/// target is pushed. A few dead edges cost less than the scalar loop over the last 1–3 edges
/// that they replace: inside wasm every loop iteration pays a deadline check.
pub(super) const PADDING: StateId = StateId::MAX;

impl EdgeScan {
    pub(super) fn new(edges: &[Vec<(BitSet, StateId)>]) -> EdgeScan {
        let widest = edges
            .iter()
            .flatten()
            .map(|(label, _)| label.words().len())
            .max()
            .unwrap_or(0);
        let most_per_state = 1 + edges.iter().map(Vec::len).max().unwrap_or(0);
        let most_in_all = edges.len() + edges.iter().map(Vec::len).sum::<usize>();
        let width = match widest {
            0 | 1 => 1,
            2 => 2,
            3 | 4 => 4,
            n => n,
        };
        if width > 4 {
            // Wider labels take the general path, which reads the machine's own edges.
            return EdgeScan {
                width,
                most_per_state,
                most_in_all,
                ..EdgeScan::default()
            };
        }
        let count = edges.iter().map(Vec::len).sum::<usize>();
        let mut scan = EdgeScan {
            start: Vec::with_capacity(edges.len() + 1),
            width,
            labels: Vec::with_capacity(count * width),
            targets: Vec::with_capacity(count),
            most_per_state,
            most_in_all,
        };
        scan.start.push(0);
        for out in edges {
            for (label, to) in out {
                let words = label.words();
                scan.labels.extend_from_slice(words);
                scan.labels
                    .extend(std::iter::repeat_n(0, width - words.len()));
                scan.targets.push(*to);
            }
            let filler = out.len().next_multiple_of(4) - out.len();
            scan.labels
                .extend(std::iter::repeat_n(u64::MAX, filler * width));
            scan.targets.extend(std::iter::repeat_n(PADDING, filler));
            scan.start.push(scan.targets.len() as u32);
        }
        scan
    }

    /// The labels (`N` words each, `N` being the scan's width) and targets of the edges of
    /// `state`, with the filler edges: a multiple of 4.
    #[inline(always)]
    pub(super) fn edges<const N: usize>(&self, state: StateId) -> (&[u64], &[StateId]) {
        // Indexed, not `get`: the active states and the ranges are the machine's own, and the
        // checks compile to one comparison each, where `get` adds selects.
        let s = state as usize;
        let (lo, hi) = (self.start[s] as usize, self.start[s + 1] as usize);
        (&self.labels[lo * N..hi * N], &self.targets[lo..hi])
    }
}

/// The targets of the matching edges with the largest label ([`MatchMode::MostSpecific`]).
#[inline(never)]
pub(super) fn push_most_specific(
    out: &[(BitSet, StateId)],
    observed: &[u64],
    next: &mut impl Successors,
) {
    let best = out
        .iter()
        .filter(|(l, _)| contained(l, observed))
        .map(|(l, _)| l.len())
        .max();
    if let Some(best) = best {
        for (label, to) in out {
            if label.len() == best && contained(label, observed) {
                next.put(*to);
            }
        }
    }
}

/// Calls `hit(j, target)` for every edge `j` whose label (exactly `N` words: 1, 2 or 4) lies
/// inside `seen`, in order; the edges come in whole blocks of 4 (with filler, see [`PADDING`]).
///
/// Edges are tested a block at a time without a branch, two words per 128-bit operation (SSE2
/// natively, simd128 in wasm), giving a bitmask of matches; only the (rare) matches branch. The
/// per-iteration overhead a wasm engine adds to each loop (the deadline check, the address
/// arithmetic) is then paid per block, not per edge. Blocks of 16 or 8 cover long edge lists
/// (a start state may have hundreds), then one block of 8 and one of 4 the rest.
#[inline(always)]
pub(super) fn for_each_hit<const N: usize>(
    labels: &[u64],
    targets: &[StateId],
    seen: &[u64; N],
    mut hit: impl FnMut(usize, StateId),
) {
    // Most states have a few edges (a trie's inner states one or two, accepting states none):
    // the loop over blocks is set up only when there are some. One-word labels go 16 at a
    // time (8 vectors, which fit the registers with room to spare), wider ones 8.
    let mut done = 0;
    if N == 1 && targets.len() >= 16 {
        done = scan_blocks::<N, 16>(labels, targets, seen, &mut hit);
    } else if N > 1 && targets.len() >= 8 {
        done = scan_blocks::<N, 8>(labels, targets, seen, &mut hit);
    }
    if N == 1 && targets.len() >= done + 8 {
        scan_block::<N, 8>(labels, targets, done, seen, &mut hit);
        done += 8;
    }
    if targets.len() >= done + 4 {
        scan_block::<N, 4>(labels, targets, done, seen, &mut hit);
    }
}

/// Tests the block of `B` edges from edge `from`.
#[inline(always)]
pub(super) fn scan_block<const N: usize, const B: usize>(
    labels: &[u64],
    targets: &[StateId],
    from: usize,
    seen: &[u64; N],
    hit: &mut impl FnMut(usize, StateId),
) {
    if let (Some(block), Some(Ok(to))) = (
        labels.get(from * N..(from + B) * N),
        targets.get(from..from + B).map(<&[StateId; B]>::try_from),
    ) {
        report_hits(block_hits::<N, B>(block, seen), from, to, hit);
    }
}

/// Tests the edges in whole blocks of `B`; returns the first edge not tested.
#[inline(always)]
pub(super) fn scan_blocks<const N: usize, const B: usize>(
    labels: &[u64],
    targets: &[StateId],
    seen: &[u64; N],
    hit: &mut impl FnMut(usize, StateId),
) -> usize {
    let blocks = labels.chunks_exact(N * B).zip(targets.chunks_exact(B));
    let mut tested = 0;
    for (labels, targets) in blocks {
        if let Ok(targets) = <&[StateId; B]>::try_from(targets) {
            report_hits(block_hits::<N, B>(labels, seen), tested, targets, hit);
        }
        tested += B;
    }
    tested
}

/// Calls `hit(from + j, targets[j])` for every bit `j` of `hits` (`B` bits at most), except
/// for the filler.
#[inline(always)]
pub(super) fn report_hits<const B: usize>(
    mut hits: u32,
    from: usize,
    targets: &[StateId; B],
    hit: &mut impl FnMut(usize, StateId),
) {
    while hits != 0 {
        let j = hits.trailing_zeros() as usize % B;
        if targets[j] != PADDING {
            hit(from + j, targets[j]);
        }
        hits &= hits - 1;
    }
}

/// Whether `label` lies inside the set of the words `observed` (trailing zero words allowed).
#[inline(always)]
pub(super) fn contained(label: &BitSet, observed: &[u64]) -> bool {
    // A label has no trailing zero words, so a longer label has a member beyond `observed`.
    label.words().len() <= observed.len() && inside(label.words(), observed)
}

/// Whether `label` (its words) lies inside `seen`.
#[inline(always)]
pub(super) fn inside(label: &[u64], seen: &[u64]) -> bool {
    label.iter().zip(seen).all(|(l, s)| l & !s == 0)
}

/// Bit `j` set iff label `j` of the block (`B` labels of `N` words each) lies inside `seen`.
///
/// Each label's words are masked with the words outside `seen`, then the vectors are narrowed
/// with saturation (which keeps a pair of bytes zero or non-zero, as one byte) until each label
/// is one byte, so that one comparison with zero and one bitmask give the hits of the block.
/// For 8 one-word labels: 4 masks, 4 narrowings, one comparison and one bitmask, against 4
/// comparisons and bitmasks and the scalar code to gather them.
#[inline(always)]
pub(super) fn block_hits<const N: usize, const B: usize>(labels: &[u64], seen: &[u64; N]) -> u32 {
    let pair = |i: usize| u64x2::new([labels[i], labels[i + 1]]);
    let bytes = |v: u64x2| -> i8x16 { cast(v) };
    let narrow = |a: i8x16, b: i8x16| {
        let (a, b): (i16x8, i16x8) = (cast(a), cast(b));
        i8x16::from_i16x16_saturate(cast([a, b]))
    };
    // One vector per two labels (one word each) or per label (wider), zero iff inside.
    let mut vectors = [i8x16::ZERO; B];
    let count = if N == 1 { B / 2 } else { B };
    match N {
        1 => {
            let outside = u64x2::splat(!seen[0]);
            for (k, v) in vectors.iter_mut().enumerate().take(count) {
                *v = bytes(pair(2 * k) & outside);
            }
        }
        2 => {
            let outside = u64x2::new([!seen[0], !seen[1 % N]]);
            for (j, v) in vectors.iter_mut().enumerate() {
                *v = bytes(pair(2 * j) & outside);
            }
        }
        _ => {
            let low = u64x2::new([!seen[0], !seen[1 % N]]);
            let high = u64x2::new([!seen[2 % N], !seen[3 % N]]);
            for (j, v) in vectors.iter_mut().enumerate() {
                *v = bytes((pair(4 * j) & low) | (pair(4 * j + 2) & high));
            }
        }
    }
    // Pairwise into one vector, then that one with itself, until a label is one byte.
    let (mut count, mut per_label) = (count, if N == 1 { 8 } else { 16 });
    while count > 1 {
        for k in 0..count / 2 {
            vectors[k] = narrow(vectors[2 * k], vectors[2 * k + 1]);
        }
        (count, per_label) = (count / 2, per_label / 2);
    }
    let mut last = vectors[0];
    while per_label > 1 {
        last = narrow(last, last);
        per_label /= 2;
    }
    last.simd_eq(i8x16::ZERO).to_bitmask() & ((1 << B) - 1)
}
