//! The paper's claims can fail: on the built-in probe points each claim fails at one and holds
//! at another, and a deliberately wrong model meets at most two.

use deploy::report::claim_probes::PROBES;
use deploy::report::claims::SPECS;
use std::collections::BTreeMap;

mod common;
use common::{swarm, TempDir};

/// `id -> met` of every claim at a probe point.
fn claims_at(name: &str, flags: &[&str]) -> BTreeMap<String, bool> {
    let d = TempDir::new(&format!("probe-{name}"));
    let mut args = vec!["experiment", "--seed=1", "--out", d.path()];
    args.extend_from_slice(flags);
    let o = swarm(&args);
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.0.join("summary.json")).unwrap()).unwrap();
    summary["paper_claims"]["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["id"].as_str().unwrap().to_string(),
                c["met"].as_bool().unwrap(),
            )
        })
        .collect()
}

#[test]
fn every_claim_fails_somewhere_and_holds_somewhere() {
    let at: Vec<(&str, BTreeMap<String, bool>)> = PROBES
        .iter()
        .map(|(name, flags)| (*name, claims_at(name, flags)))
        .collect();
    for spec in SPECS {
        let verdicts: Vec<(&str, bool)> = at
            .iter()
            .filter_map(|(name, claims)| claims.get(spec.id).map(|m| (*name, *m)))
            .collect();
        assert!(
            verdicts.iter().any(|(_, met)| *met),
            "{}: met at no probe point {verdicts:?}",
            spec.id
        );
        assert!(
            verdicts.iter().any(|(_, met)| !*met),
            "{}: fails at no probe point {verdicts:?}: it is not a check",
            spec.id
        );
    }
    let wrong = &at.iter().find(|(n, _)| *n == "wrong").unwrap().1;
    let met = wrong.values().filter(|m| **m).count();
    assert!(met <= 2, "the wrong model meets {met} claims: {wrong:?}");
    let paper = &at.iter().find(|(n, _)| *n == "paper").unwrap().1;
    assert_eq!(
        paper.len(),
        SPECS.len(),
        "every claim applies to the paper's grid"
    );
}
