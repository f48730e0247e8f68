use super::*;
use crate::check::units::Dim;

#[test]
fn ranges_and_lists_parse_to_si() {
    let a = Axis::parse("t=0.2mm..0.4mm:5").unwrap();
    assert_eq!(a.name, "t");
    assert_eq!(a.dim, Dim::LENGTH);
    let want = [0.2e-3, 0.25e-3, 0.3e-3, 0.35e-3, 0.4e-3];
    assert_eq!(a.values.len(), 5);
    // the values print as written: 0.0003, not 0.00030000000000000003
    for (v, w) in a.values.iter().zip(want) {
        assert_eq!(format!("{v:?}"), format!("{w:?}"));
    }
    let b = Axis::parse("F=1N,2 N,-3e-1N").unwrap();
    assert_eq!(b.values, vec![1.0, 2.0, -0.3]);
    assert_eq!(b.dim, Dim::FORCE);
    let c = Axis::parse("n=3").unwrap();
    assert_eq!((c.values, c.dim), (vec![3.0], Dim::DIMENSIONLESS));
    for bad in [
        "t",
        "t=1mm..2mm",
        "t=1mm..2N:3",
        "t=1mm,2N",
        "t=1mm..2mm:0",
        "2t=1",
        "t=abc",
    ] {
        assert!(Axis::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn grid_numbers_from_one_with_the_first_axis_slowest() {
    let a = Axis::parse("a=1,2").unwrap();
    let b = Axis::parse("b=10,20,30").unwrap();
    let g = grid(&[a, b]);
    assert_eq!(g.len(), 6);
    let pairs: Vec<(usize, f64, f64)> = g
        .iter()
        .map(|c| (c.number, c.sets[0].si, c.sets[1].si))
        .collect();
    assert_eq!(pairs[0], (1, 1.0, 10.0));
    assert_eq!(pairs[2], (3, 1.0, 30.0));
    assert_eq!(pairs[3], (4, 2.0, 10.0));
    assert_eq!(grid(&[]).len(), 1);
}

#[test]
fn shards_partition_the_cases() {
    let n = 3;
    let shards: Vec<Shard> = (1..=n)
        .map(|k| Shard::parse(&format!("{k}/{n}")).unwrap())
        .collect();
    for case in 1..=10 {
        assert_eq!(
            shards.iter().filter(|s| s.holds(case)).count(),
            1,
            "case {case}"
        );
    }
    assert!(shards[0].holds(1) && shards[0].holds(4) && shards[0].holds(7));
    assert!(shards[1].holds(2) && !shards[1].holds(1));
    for bad in ["0/3", "4/3", "1/0", "1", "a/b"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn runner_keeps_order_and_survives_a_panicking_case() {
    let items: Vec<u64> = (0..20).collect();
    let mut seen = 0;
    let out = run_concurrently(
        &items,
        3,
        |&x| {
            assert!(x != 7, "case 7 panics on purpose");
            x * x
        },
        |_, _| seen += 1,
    );
    assert_eq!(seen, 20);
    assert!(out[7].is_none());
    for (i, r) in out.iter().enumerate().filter(|(i, _)| *i != 7) {
        assert_eq!(*r, Some((i * i) as u64));
    }
}
