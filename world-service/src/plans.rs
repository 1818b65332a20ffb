//! Floor plans as data files: the four built-in environments are TOML files compiled into the
//! binary; users can load their own with the same format (see `plans/A.toml`).

use protocol::{FloorPlan, FloorPlanFile};
use std::path::Path;

/// Names of the built-in environments: a corridor plus four of five rooms each (as in the paper).
pub const BUILTIN_ENVIRONMENTS: [&str; 4] = ["A", "B", "C", "D"];

const SOURCES: [(&str, &str); 4] = [
    ("A", include_str!("../plans/A.toml")),
    ("B", include_str!("../plans/B.toml")),
    ("C", include_str!("../plans/C.toml")),
    ("D", include_str!("../plans/D.toml")),
];

/// Parse and validate a plan in TOML.
pub fn parse_plan(text: &str) -> Result<FloorPlan, String> {
    let file: FloorPlanFile = toml::from_str(text).map_err(|e| format!("floor plan: {e}"))?;
    FloorPlan::from_file(file).map_err(|e| format!("floor plan: {e}"))
}

/// A built-in environment by name (`A`..`D`).
pub fn builtin_environment(name: &str) -> Result<FloorPlan, String> {
    let (_, text) = SOURCES
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            format!(
                "unknown environment {name:?}; built-in ones are {}",
                BUILTIN_ENVIRONMENTS.join(", ")
            )
        })?;
    parse_plan(text)
}

/// A plan from a TOML file.
pub fn load_plan_file(path: &Path) -> Result<FloorPlan, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read floor plan {}: {e}", path.display()))?;
    parse_plan(&text).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::LocationKind;
    use std::collections::HashSet;

    #[test]
    fn builtins_are_a_corridor_and_four_of_five_distinct_rooms() {
        let mut all_rooms = HashSet::new();
        let mut room_sets = HashSet::new();
        for env in BUILTIN_ENVIRONMENTS {
            let plan = builtin_environment(env).unwrap();
            let corridors = plan
                .locations
                .iter()
                .filter(|l| l.kind == LocationKind::Corridor)
                .count();
            assert_eq!(corridors, 1, "{env}");
            let mut rooms: Vec<_> = plan.rooms().map(|r| r.name.clone()).collect();
            assert_eq!(rooms.len(), 4, "{env}");
            rooms.sort();
            all_rooms.extend(rooms.iter().cloned());
            room_sets.insert(rooms);
            // Every room is reachable from the corridor through a door.
            let corridor = plan.location_by_name("corridor").unwrap().id;
            assert_eq!(plan.adjacency[corridor.0 as usize].len(), 4, "{env}");
        }
        assert_eq!(all_rooms.len(), 5);
        assert_eq!(room_sets.len(), 4);
        assert!(builtin_environment("Z").is_err());
    }

    #[test]
    fn bad_files_give_clear_errors() {
        let err = parse_plan("name = 3").unwrap_err();
        assert!(err.starts_with("floor plan:"), "{err}");
        let err = parse_plan("name = \"x\"\nlocations = []").unwrap_err();
        assert!(err.contains("no locations"), "{err}");
    }
}
