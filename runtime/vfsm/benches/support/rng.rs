//! SplitMix64: deterministic benchmark data without a dependency (shared by the benches of
//! `enact-vfsm` and `enact-host`).

use enact_vfsm::BitSet;

/// A SplitMix64 stream.
pub struct Rng(pub u64);

impl Rng {
    /// The next draw.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A state of `size` draws among `props` propositions (fewer when draws repeat).
    #[allow(dead_code)]
    pub fn state(&mut self, size: usize, props: u32) -> BitSet {
        (0..size)
            .map(|_| (self.next() % u64::from(props)) as u32)
            .collect()
    }
}
