//! The tracker: a machine followed through a trace one observation at a time.

use super::*;

/// Follows a trace through a machine one observation at a time, ignoring an observation equal
/// to the previous one (traces are compressed).
#[derive(Clone, Debug)]
pub struct Tracker<'m> {
    machine: &'m Machine,
    /// A compact machine's layout (in the all-matching mode): the active states are then the
    /// bits of `bits`, and the buffers below stay empty.
    compact: Option<&'m Compact>,
    bits: u64,
    /// The active states are `active[..filled]`; both buffers keep their largest length, so
    /// that a step writes into room already there.
    active: Vec<StateId>,
    filled: usize,
    scratch: Vec<StateId>,
    mode: MatchMode,
    last: Previous,
    /// Propositions from this index on are cleared from every observation.
    keep: usize,
    /// An observation's words once cleared, when that changes them.
    kept: Vec<u64>,
}

/// The previous observation's words, to ignore a repeat: up to 4 words kept inline and copied
/// and compared without a loop (inside wasm a copy of unknown length is a call to the engine's
/// `memory.copy`, and each loop iteration pays a deadline check), longer ones on the heap.
#[derive(Clone, Debug, Default)]
pub(super) enum Previous {
    #[default]
    None,
    Short([u64; 4]),
    Long(Vec<u64>),
}

impl Previous {
    /// Whether `words` (trailing zero words allowed) are the previous observation's.
    #[inline(always)]
    pub(super) fn is(&self, words: &[u64]) -> bool {
        match self {
            Previous::None => false,
            Previous::Short(own) if words.len() <= 4 => {
                (0..4).all(|i| own[i] == words.get(i).copied().unwrap_or(0))
            }
            Previous::Short(own) => same_words(own, words),
            Previous::Long(own) => same_words(own, words),
        }
    }

    /// Remembers `words` as the previous observation.
    #[inline(always)]
    pub(super) fn set(&mut self, words: &[u64]) {
        if words.len() <= 4 {
            *self = Previous::Short(std::array::from_fn(|i| words.get(i).copied().unwrap_or(0)));
        } else {
            self.set_long(words);
        }
    }

    #[inline(never)]
    pub(super) fn set_long(&mut self, words: &[u64]) {
        match self {
            Previous::Long(own) => {
                own.clear();
                own.extend_from_slice(words);
            }
            _ => *self = Previous::Long(words.to_vec()),
        }
    }
}

/// Whether two lists of words are the same set (trailing zero words allowed in either).
pub(super) fn same_words(a: &[u64], b: &[u64]) -> bool {
    let (short, long) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    short.iter().zip(long).all(|(x, y)| x == y) && long[short.len()..].iter().all(|&w| w == 0)
}

impl<'m> Tracker<'m> {
    /// A tracker at the machine's initial active set.
    pub fn start(machine: &'m Machine, mode: MatchMode) -> Self {
        let initial = machine.initial();
        let compact = machine
            .compact
            .as_ref()
            .filter(|_| mode == MatchMode::AllMatching);
        let active = if compact.is_some() {
            Vec::new()
        } else {
            initial.to_vec()
        };
        Tracker {
            machine,
            compact,
            bits: to_bits(&initial),
            filled: active.len(),
            active,
            scratch: Vec::new(),
            mode,
            last: Previous::None,
            keep: usize::MAX,
            kept: Vec::new(),
        }
    }

    /// Observes one relational state.
    pub fn advance(&mut self, observed: &BitSet) -> Outcome {
        self.observe(observed);
        self.outcome()
    }

    /// Observes one relational state without computing the outcome (for callers that need
    /// only the last one).
    #[inline(always)]
    pub fn observe(&mut self, observed: &BitSet) {
        self.observe_words(observed.words());
    }

    /// Observes the relational state whose 64-bit words are `words` (trailing zero words
    /// allowed): what [`observe`](Self::observe) does, without building the set first. For
    /// callers that receive states packed as words, such as a plugin's tracking call.
    #[inline(always)]
    pub fn observe_words(&mut self, words: &[u64]) {
        if self.keep < words.len().saturating_mul(64) {
            let mut kept = std::mem::take(&mut self.kept);
            kept.clear();
            kept.extend(words_below(words, self.keep));
            self.observe_kept(&kept);
            self.kept = kept;
        } else {
            self.observe_kept(words);
        }
    }

    /// Drops the propositions from index `propositions` on from every observation: for callers
    /// whose numbering has propositions the verb never declared (a plugin's host), which a
    /// step must not tell apart from the observation without them.
    pub fn ignoring_from(mut self, propositions: usize) -> Self {
        self.keep = propositions;
        self
    }

    /// Observes each `stride`-word chunk of `packed` in turn (the last may be shorter), as
    /// [`observe_words`](Self::observe_words) does: for callers that receive a whole trace
    /// packed as words, such as a plugin's tracking call.
    pub fn observe_stream(&mut self, packed: &[u64], stride: usize) {
        match self.compact {
            // One word per observation is the usual case, compiled apart: no other words to
            // compare and mask.
            Some(compact) if stride == 1 => {
                self.observe_stream_compact::<1>(compact, packed.iter().map(std::slice::from_ref))
            }
            Some(compact) if stride <= 4 => {
                self.observe_stream_compact::<4>(compact, packed.chunks(stride))
            }
            _ if stride > 0 => packed
                .chunks(stride)
                .for_each(|words| self.observe_words(words)),
            _ => {}
        }
    }

    /// [`observe_stream`](Self::observe_stream) on a compact machine, observations of up to `W`
    /// words, compiled apart for a tiny machine.
    pub(super) fn observe_stream_compact<'a, const W: usize>(
        &mut self,
        compact: &Compact,
        observations: impl IntoIterator<Item = &'a [u64]>,
    ) {
        if compact.tiny() {
            self.observe_stream_sized::<W, true>(compact, observations)
        } else {
            self.observe_stream_sized::<W, false>(compact, observations)
        }
    }

    /// [`observe_stream_compact`](Self::observe_stream_compact): the active set, the previous
    /// observation and the mask stay in locals (inside wasm the tracker is in linear memory,
    /// so each field would be a load and a store).
    #[inline(never)]
    pub(super) fn observe_stream_sized<'a, const W: usize, const TINY: bool>(
        &mut self,
        compact: &Compact,
        observations: impl IntoIterator<Item = &'a [u64]>,
    ) {
        let keep: [u64; W] = std::array::from_fn(|i| word_below(self.keep, i));
        let (mut seen_before, mut previous) = match &self.last {
            Previous::None => (false, [0; W]),
            // Up to `W` words, or else unlike every observation of this stream.
            Previous::Short(words) if words[W..].iter().any(|&w| w != 0) => (false, [0; W]),
            Previous::Short(words) => (true, std::array::from_fn(|i| words[i])),
            Previous::Long(words) if words.iter().skip(W).any(|&w| w != 0) => (false, [0; W]),
            Previous::Long(words) => (
                true,
                std::array::from_fn(|i| words.get(i).copied().unwrap_or(0)),
            ),
        };
        let mut bits = self.bits;
        for words in observations {
            let now: [u64; W] =
                std::array::from_fn(|i| words.get(i).copied().unwrap_or(0) & keep[i]);
            // Word by word, not `now == previous`: that compares the arrays in memory, and
            // natively the vector loads then wait on the four stores just made.
            let change = (0..W).fold(0, |change, i| change | (now[i] ^ previous[i]));
            if !seen_before || change != 0 {
                bits = compact.step_sized::<TINY>(bits, now[0]);
            }
            (seen_before, previous) = (true, now);
        }
        self.bits = bits;
        if seen_before {
            self.last = Previous::Short(std::array::from_fn(|i| {
                previous.get(i).copied().unwrap_or(0)
            }));
        }
    }

    /// Observes words already cleared of the ignored propositions.
    #[inline(always)]
    pub(super) fn observe_kept(&mut self, words: &[u64]) {
        if !self.last.is(words) {
            if let Some(compact) = self.compact {
                self.bits = compact.step(self.bits, words.first().copied().unwrap_or(0));
            } else {
                let active = self.active.get(..self.filled).unwrap_or(&[]);
                self.filled =
                    self.machine
                        .step_into_room(active, words, self.mode, &mut self.scratch);
                std::mem::swap(&mut self.active, &mut self.scratch);
            }
            self.last.set(words);
        }
    }

    /// The outcome so far.
    pub fn outcome(&self) -> Outcome {
        self.machine.outcome(&self.active())
    }

    /// The heuristic Φ of the current active set.
    pub fn heuristic(&self) -> Heuristic {
        self.machine.heuristic(&self.active())
    }

    /// The active states, sorted.
    pub fn active(&self) -> ActiveSet {
        if self.compact.is_some() {
            let mut active = ActiveSet::new();
            from_bits(self.bits, &mut active);
            active
        } else {
            self.active.get(..self.filled).unwrap_or(&[]).into()
        }
    }
}
