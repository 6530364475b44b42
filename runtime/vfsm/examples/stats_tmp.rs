use enact_vfsm::{BitSet, ExampleSets, Label, Machine, MatchMode, Trace, Tracker};
const PROPS: u32 = 64;
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn state(&mut self, size: usize) -> BitSet {
        (0..size)
            .map(|_| (self.next() % u64::from(PROPS)) as u32)
            .collect()
    }
}
fn main() {
    let mut rng = Rng(7);
    let mut sets = ExampleSets::new();
    while sets.positive.len() < 110 {
        sets.update(Trace::new((0..10).map(|_| rng.state(4))), Label::Success);
    }
    let obs: Vec<BitSet> = sets
        .positive
        .iter()
        .flat_map(|t| t.states().to_vec())
        .map(|s| s.union(&rng.state(2)))
        .collect();
    let m = Machine::from_core_paths(
        sets.positive.iter().map(Trace::states),
        sets.negative.iter().map(Trace::states),
    );
    let mut t = Tracker::start(&m, MatchMode::AllMatching);
    let mut hist = std::collections::BTreeMap::new();
    let (mut act, mut steps, mut pushed, mut sorted) = (0, 0, 0, 0);
    for o in &obs {
        let before = t.active().to_vec();
        for &s in &before {
            *hist.entry(m.edges_from(s).len()).or_insert(0) += 1;
            pushed += m
                .edges_from(s)
                .iter()
                .filter(|(l, _)| l.is_subset(o))
                .count();
        }
        act += before.len();
        steps += 1;
        let mut raw: Vec<u32> = Vec::new();
        for &s in &before {
            if s == 0 || m.states()[s as usize].kind != enact_vfsm::StateKind::Stage {
                raw.push(s)
            }
            raw.extend(
                m.edges_from(s)
                    .iter()
                    .filter(|(l, _)| l.is_subset(o))
                    .map(|e| e.1),
            );
        }
        if raw.is_sorted() {
            sorted += 1
        }
        t.observe(o);
    }
    println!(
        "sorted {sorted} states {} avg active {:.2} avg pushes {:.2} hist {:?}",
        m.state_count(),
        act as f64 / steps as f64,
        pushed as f64 / steps as f64,
        hist
    );
}
