//! The merge rule is a semilattice join: whatever order, grouping or duplication of records a robot
//! hears, it ends with the same table.

use proptest::prelude::*;
use protocol::{LocationId, Record, RecordTable, RobotId, SimTime};

fn record() -> impl Strategy<Value = Record> {
    // Few persons, times and robots so that collisions and ties are common.
    (0..4u8, 0..3u16, 0..20u64, 0..4u32).prop_map(|(p, l, t, r)| Record {
        person: format!("p{p}").as_str().into(),
        location: LocationId(l),
        seen_at: SimTime(t * 1000),
        seen_by: RobotId(r),
        signature: None,
    })
}

fn table() -> impl Strategy<Value = RecordTable> {
    prop::collection::vec(record(), 0..12).prop_map(|v| v.into_iter().collect())
}

fn join(a: &RecordTable, b: &RecordTable) -> RecordTable {
    let mut out = a.clone();
    out.merge_table(b);
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn commutative(a in table(), b in table()) {
        prop_assert_eq!(join(&a, &b), join(&b, &a));
    }

    #[test]
    fn associative(a in table(), b in table(), c in table()) {
        prop_assert_eq!(join(&join(&a, &b), &c), join(&a, &join(&b, &c)));
    }

    #[test]
    fn idempotent(a in table(), b in table()) {
        prop_assert_eq!(join(&a, &a), a.clone());
        let ab = join(&a, &b);
        prop_assert_eq!(join(&ab, &b), ab);
    }

    #[test]
    fn order_of_delivery_does_not_matter(mut recs in prop::collection::vec(record(), 0..30), seed in any::<u64>()) {
        let forward: RecordTable = recs.iter().cloned().collect();
        // A deterministic shuffle with duplicates.
        let n = recs.len();
        if n > 1 {
            for i in 0..n {
                let j = (seed.wrapping_mul(i as u64 + 7) as usize) % n;
                recs.swap(i, j);
            }
            let dup = recs[0].clone();
            recs.push(dup);
        }
        let shuffled: RecordTable = recs.into_iter().collect();
        prop_assert_eq!(forward, shuffled);
    }

    #[test]
    fn merged_record_is_the_freshest_seen(recs in prop::collection::vec(record(), 1..30)) {
        let t: RecordTable = recs.iter().cloned().collect();
        for held in t.iter() {
            let best = recs.iter().filter(|r| r.person == held.person)
                .max_by(|a, b| a.freshness_cmp(b)).unwrap();
            prop_assert_eq!(held, best);
        }
    }
}
