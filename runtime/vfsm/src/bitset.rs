//! Sets of small indices as canonical bitsets: relational states (sets of interned propositions)
//! and sets of machine states.
//!
//! A relational state is a set of proposition indices. Containment (`⊆`) and edge matching are
//! the hot operations of learning and tracking, so they are word operations here. The set keeps
//! no trailing zero words: equality and hashing then ignore how far the vocabulary has grown,
//! which a length-carrying bitset (whose `Eq` compares capacities) would not.

use smallvec::SmallVec;
use std::fmt;

/// Words kept inline before spilling to the heap: 128 propositions without allocation.
type Words = SmallVec<[u64; 2]>;

/// A set of proposition indices, stored as a canonical bitset.
#[derive(Clone, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BitSet {
    words: Words,
}

impl BitSet {
    /// The empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// A set holding exactly the given indices.
    pub fn from_indices<I: IntoIterator<Item = u32>>(indices: I) -> Self {
        let mut set = Self::new();
        for index in indices {
            set.insert(index);
        }
        set
    }

    /// A set from its 64-bit words (bit `i % 64` of word `i / 64`), as it crosses the plugin
    /// boundary; trailing zero words are dropped.
    #[inline]
    pub fn from_words(words: &[u64]) -> Self {
        let len = words
            .iter()
            .rposition(|&w| w != 0)
            .map_or(0, |last| last + 1);
        BitSet {
            words: inline_or_copied(&words[..len]),
        }
    }

    /// The members of the set of `words` (as in [`from_words`](Self::from_words)) below `end`:
    /// for callers whose numbering has indices the receiver never declared.
    pub fn from_words_below(words: &[u64], end: usize) -> Self {
        let kept: SmallVec<[u64; 4]> = words_below(words, end).collect();
        Self::from_words(&kept)
    }

    /// The 64-bit words, without trailing zero words.
    pub fn words(&self) -> &[u64] {
        &self.words
    }

    /// Adds `index`; returns whether it was absent.
    pub fn insert(&mut self, index: u32) -> bool {
        let (word, bit) = (index as usize / 64, index % 64);
        if self.words.len() <= word {
            self.words.resize(word + 1, 0);
        }
        let mask = 1u64 << bit;
        let absent = self.words[word] & mask == 0;
        self.words[word] |= mask;
        absent
    }

    /// Removes `index`; returns whether it was present.
    pub fn remove(&mut self, index: u32) -> bool {
        let (word, bit) = (index as usize / 64, index % 64);
        let Some(slot) = self.words.get_mut(word) else {
            return false;
        };
        let mask = 1u64 << bit;
        let present = *slot & mask != 0;
        *slot &= !mask;
        self.trim();
        present
    }

    /// Whether `index` is in the set.
    pub fn contains(&self, index: u32) -> bool {
        self.words
            .get(index as usize / 64)
            .is_some_and(|w| w & (1u64 << (index % 64)) != 0)
    }

    /// Whether every member of `self` is in `other`.
    #[inline]
    pub fn is_subset(&self, other: &BitSet) -> bool {
        // Canonical form: a longer `self` has a set bit beyond `other`'s last word.
        self.words.len() <= other.words.len()
            && self
                .words
                .iter()
                .zip(other.words.iter())
                .all(|(a, b)| a & !b == 0)
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether the set has no members.
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// The members in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.words.iter().enumerate().flat_map(|(i, &word)| {
            let mut rest = word;
            std::iter::from_fn(move || {
                if rest == 0 {
                    return None;
                }
                let bit = rest.trailing_zeros();
                rest &= rest - 1;
                Some(i as u32 * 64 + bit)
            })
        })
    }

    /// The union of two sets.
    pub fn union(&self, other: &BitSet) -> BitSet {
        let (long, short) = if self.words.len() >= other.words.len() {
            (self, other)
        } else {
            (other, self)
        };
        let mut words = long.words.clone();
        for (w, s) in words.iter_mut().zip(short.words.iter()) {
            *w |= s;
        }
        BitSet { words }
    }

    /// Maps each member through `f` (used when re-interning under a renaming).
    pub fn map(&self, mut f: impl FnMut(u32) -> u32) -> BitSet {
        BitSet::from_indices(self.iter().map(&mut f))
    }

    fn trim(&mut self) {
        while self.words.last() == Some(&0) {
            self.words.pop();
        }
    }
}

/// The words, stored inline without a copy loop when they fit. Sets of up to 128 propositions
/// are built once per observation; inside wasm a general slice copy is a call to the engine's
/// `memory.copy`, which costs more than the whole set.
#[inline]
fn inline_or_copied(words: &[u64]) -> Words {
    match *words {
        [] => Words::new(),
        [a] => Words::from_buf_and_len([a, 0], 1),
        [a, b] => Words::from_buf([a, b]),
        _ => Words::from_slice(words),
    }
}

impl fmt::Debug for BitSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set().entries(self.iter()).finish()
    }
}

impl FromIterator<u32> for BitSet {
    fn from_iter<T: IntoIterator<Item = u32>>(iter: T) -> Self {
        Self::from_indices(iter)
    }
}

/// The bits of word `i` (indices `64 i..64 i + 64`) below index `end`.
#[inline(always)]
pub(crate) fn word_below(end: usize, i: usize) -> u64 {
    match end.saturating_sub(i * 64) {
        0 => 0,
        k if k >= 64 => u64::MAX,
        k => (1 << k) - 1,
    }
}

/// The words of `words` with the bits from index `end` on cleared.
#[inline(always)]
pub(crate) fn words_below(words: &[u64], end: usize) -> impl Iterator<Item = u64> + '_ {
    words
        .iter()
        .enumerate()
        .map(move |(i, &w)| w & word_below(end, i))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equality_ignores_capacity() {
        let mut a = BitSet::from_indices([3, 200]);
        a.remove(200);
        assert_eq!(a, BitSet::from_indices([3]));
    }

    #[test]
    fn only_the_members_below_the_end_are_kept() {
        let words = [0b1011, 1 << 1 | 1 << 40, 1];
        let below = |end| {
            BitSet::from_words_below(&words, end)
                .iter()
                .collect::<Vec<_>>()
        };
        assert_eq!(below(0), Vec::<u32>::new());
        assert_eq!(below(2), vec![0, 1]);
        assert_eq!(below(64), vec![0, 1, 3]);
        assert_eq!(below(66), vec![0, 1, 3, 65]);
        assert_eq!(below(129), vec![0, 1, 3, 65, 104, 128]);
        assert_eq!(below(usize::MAX), below(129));
        assert_eq!(BitSet::from_words_below(&words, 66).words().len(), 2);
    }

    #[test]
    fn subset_across_lengths() {
        let small = BitSet::from_indices([1, 2]);
        let big = BitSet::from_indices([1, 2, 130]);
        assert!(small.is_subset(&big));
        assert!(!big.is_subset(&small));
        assert!(BitSet::new().is_subset(&small));
        assert_eq!(big.iter().collect::<Vec<_>>(), vec![1, 2, 130]);
    }
}
