//! Exact Pareto fronts (docs/model.md §17), every objective minimised.
//!
//! Design a dominates design b when a is no worse on every objective and
//! better on one — or, for equal objective vectors, when a has the smaller
//! `design_id` (ties go to the first design). The front is the set of
//! designs no other design dominates; it is returned sorted by `design_id`.
//! Objective values compare exactly; a missing or NaN value counts as +∞
//! (see [`objective_key`]).
//!
//! Two objectives: sort by (f₁, f₂, id) and sweep, keeping the designs whose
//! f₂ beats every earlier one — O(N log N). More objectives: the same
//! lexicographic sort (a dominating design always sorts first) and a filter
//! of each design against the front so far — O(N·F) for a front of F.
//! [`FrontBuilder`] keeps a running front over a stream in bounded memory by
//! filtering its buffer whenever it has doubled.

use std::cmp::Ordering;

/// A design with objectives to minimise.
pub trait Candidate {
    /// The design's id (unique within a grid).
    fn design_id(&self) -> u64;
    /// Its objective values (as [`objective_key`]s: no NaN, no −0).
    fn objectives(&self) -> &[f64];
}

/// The comparison key of an objective value: NaN and missing values become
/// +∞ and −0 becomes +0, so that the total order and `<=` agree.
pub fn objective_key(value: Option<f64>) -> f64 {
    match value {
        Some(v) if !v.is_nan() => v + 0.0,
        _ => f64::INFINITY,
    }
}

/// Whether `a` dominates `b` (the definition in the module docs).
pub fn dominates<T: Candidate>(a: &T, b: &T) -> bool {
    let (fa, fb) = (a.objectives(), b.objectives());
    if fa.iter().zip(fb).any(|(x, y)| x > y) {
        return false;
    }
    fa.iter().zip(fb).any(|(x, y)| x < y) || a.design_id() < b.design_id()
}

fn lexicographic<T: Candidate>(a: &T, b: &T) -> Ordering {
    a.objectives()
        .iter()
        .zip(b.objectives())
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or(Ordering::Equal)
        .then(a.design_id().cmp(&b.design_id()))
}

/// The non-dominated designs of `items`, sorted by `design_id`.
pub fn front<T: Candidate>(mut items: Vec<T>) -> Vec<T> {
    items.sort_by(lexicographic);
    let mut kept = if items.first().is_some_and(|c| c.objectives().len() == 2) {
        sweep_two(items)
    } else {
        filter_sorted(items)
    };
    kept.sort_by_key(|c| c.design_id());
    kept
}

/// Two objectives, sorted lexicographically: a design is on the front when
/// its f₂ is below every earlier design's.
fn sweep_two<T: Candidate>(items: Vec<T>) -> Vec<T> {
    let mut best_f2: Option<f64> = None;
    items
        .into_iter()
        .filter(|c| {
            let f2 = c.objectives()[1];
            let kept = best_f2.is_none_or(|best| f2 < best);
            if kept {
                best_f2 = Some(f2);
            }
            kept
        })
        .collect()
}

/// Any number of objectives, sorted lexicographically: only an earlier
/// design can dominate a later one.
fn filter_sorted<T: Candidate>(items: Vec<T>) -> Vec<T> {
    let mut kept: Vec<T> = Vec::new();
    for item in items {
        if !kept.iter().any(|f| dominates(f, &item)) {
            kept.push(item);
        }
    }
    kept
}

/// A running Pareto front over a stream of designs, in memory bounded by
/// about twice the front (plus a small buffer).
#[derive(Debug, Clone)]
pub struct FrontBuilder<T> {
    items: Vec<T>,
    filtered: usize,
}

/// Designs buffered before the first filtering.
const MIN_BUFFER: usize = 256;

impl<T: Candidate> Default for FrontBuilder<T> {
    fn default() -> Self {
        FrontBuilder {
            items: Vec::new(),
            filtered: 0,
        }
    }
}

impl<T: Candidate> FrontBuilder<T> {
    /// Adds a design.
    pub fn push(&mut self, item: T) {
        self.items.push(item);
        if self.items.len() >= 2 * self.filtered + MIN_BUFFER {
            self.compact();
        }
    }

    /// Adds every design of another builder.
    pub fn merge(mut self, other: FrontBuilder<T>) -> Self {
        self.items.extend(other.items);
        self.compact();
        self
    }

    /// The front, sorted by `design_id`.
    pub fn finish(self) -> Vec<T> {
        front(self.items)
    }

    fn compact(&mut self) {
        self.items = front(std::mem::take(&mut self.items));
        self.filtered = self.items.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[derive(Debug, Clone, PartialEq)]
    struct P(u64, Vec<f64>);

    impl Candidate for P {
        fn design_id(&self) -> u64 {
            self.0
        }
        fn objectives(&self) -> &[f64] {
            &self.1
        }
    }

    /// The O(N²) definition.
    fn brute(items: &[P]) -> Vec<P> {
        let mut kept: Vec<P> = items
            .iter()
            .filter(|b| !items.iter().any(|a| a.0 != b.0 && dominates(a, *b)))
            .cloned()
            .collect();
        kept.sort_by_key(|p| p.0);
        kept
    }

    /// Designs with small integer objectives (many ties) or infinities.
    fn designs(k: usize) -> impl Strategy<Value = Vec<P>> {
        let value = prop_oneof![8 => (0..6i32).prop_map(f64::from), 1 => Just(f64::INFINITY)];
        proptest::collection::vec(proptest::collection::vec(value, k), 0..80).prop_map(|rows| {
            rows.into_iter()
                .enumerate()
                .map(|(i, f)| P((i as u64 * 7919) % 1000, f))
                .collect::<Vec<_>>()
        })
    }

    fn unique_ids(mut items: Vec<P>) -> Vec<P> {
        items.sort_by_key(|p| p.0);
        items.dedup_by_key(|p| p.0);
        items
    }

    proptest! {
        #[test]
        fn two_objectives_match_the_definition(items in designs(2)) {
            let items = unique_ids(items);
            prop_assert_eq!(front(items.clone()), brute(&items));
        }

        #[test]
        fn k_objectives_match_the_definition(k in 1usize..5, seed in designs(4)) {
            let items: Vec<P> = unique_ids(seed)
                .into_iter()
                .map(|P(id, f)| P(id, f[..k].to_vec()))
                .collect();
            let front = front(items.clone());
            prop_assert_eq!(&front, &brute(&items));
            for b in &items {
                let on_front = front.iter().any(|f| f.0 == b.0);
                let dominated = front.iter().any(|f| dominates(f, b));
                prop_assert!(on_front != dominated, "{:?}", b);
            }
        }

        #[test]
        fn the_builder_matches_one_batch(items in designs(3), split in 0usize..80) {
            let items = unique_ids(items);
            let split = split.min(items.len());
            let mut a = FrontBuilder::default();
            let mut b = FrontBuilder::default();
            items[..split].iter().cloned().for_each(|p| a.push(p));
            items[split..].iter().cloned().for_each(|p| b.push(p));
            prop_assert_eq!(a.merge(b).finish(), brute(&items));
        }
    }

    #[test]
    fn the_builder_compacts_a_long_stream_exactly() {
        // A deterministic pseudo-random stream, long enough to filter often.
        let mut state = 12345u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            f64::from((state >> 40) as u32 % 200)
        };
        let items: Vec<P> = (0..3000)
            .map(|id| P(id, vec![next(), next(), next()]))
            .collect();
        let mut builder = FrontBuilder::default();
        items.iter().cloned().for_each(|p| builder.push(p));
        assert_eq!(builder.finish(), brute(&items));
    }

    #[test]
    fn ties_go_to_the_smaller_design_id() {
        let items = vec![
            P(5, vec![1.0, 1.0]),
            P(2, vec![1.0, 1.0]),
            P(9, vec![0.0, 3.0]),
        ];
        assert_eq!(
            front(items),
            vec![P(2, vec![1.0, 1.0]), P(9, vec![0.0, 3.0])]
        );
        assert_eq!(objective_key(Some(-0.0)).to_bits(), 0.0f64.to_bits());
        assert_eq!(objective_key(None), f64::INFINITY);
        assert_eq!(objective_key(Some(f64::NAN)), f64::INFINITY);
    }
}
