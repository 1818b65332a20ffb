//! Two events a reviewer found credited from a person's later return to the same room (under
//! `--no-cutoff`, with what was the `calibrated` preset, seed 1): a robot can only photograph who
//! is there, so neither may count any more, while the return itself is its own event.

use deploy::report::claim_probes::PROBES;

mod common;
use common::{swarm, TempDir};

/// `(t_detect, t_25)` of `person`'s event at `t_event` in `location`, for (env, robots, run).
fn event(csv: &str, key: &str, person: &str, location: &str, t_event: &str) -> (String, String) {
    let row = csv
        .lines()
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|f| f[..3].join(",") == key && f[4] == person && f[5] == location && f[6] == t_event)
        .unwrap_or_else(|| panic!("no event {key} {person} {location} {t_event} in\n{csv}"));
    (row[7].to_string(), row[8].to_string())
}

#[test]
fn a_return_to_the_same_room_does_not_complete_the_earlier_event() {
    let d = TempDir::new("metric-return");
    // What the `calibrated` preset was when the reviewer found them.
    let (_, old_calibrated) = PROBES.iter().find(|(n, _)| *n == "wide-doors").unwrap();
    let mut args = vec![
        "experiment",
        "--robots=4,8",
        "--runs=3",
        "--seed=1",
        "--out",
        d.path(),
    ];
    args.extend_from_slice(old_calibrated);
    let o = swarm(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(d.0.join("events.csv")).unwrap();
    // Bob enters the open space at 160 s, leaves unseen, and comes back at 240 s; the sighting
    // at 274 s was credited to the 160 s event (+114 s) before the fix.
    let none = (String::new(), String::new());
    assert_eq!(event(&csv, "C,4,1", "bob", "openspace", "160.0"), none);
    assert_eq!(
        event(&csv, "C,4,1", "bob", "openspace", "240.0"),
        ("34.0".into(), "34.0".into())
    );
    // Alice's two office events were both "detected" at 578.9 s, from a third stay.
    assert_eq!(event(&csv, "A,8,2", "alice", "office", "80.0"), none);
    assert_eq!(event(&csv, "A,8,2", "alice", "office", "260.0"), none);
}
