//! Floor plans as data files: the four built-in environments are TOML files compiled into the
//! binary; users can load their own with the same format (see `plans/A.toml`). Parsing is pure;
//! reading a file is the caller's business.

use crate::floorplan::{DoorFile, FloorPlan, FloorPlanFile, LocationKind};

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
    FloorPlan::from_file(parse_plan_file(text)?).map_err(|e| format!("floor plan: {e}"))
}

/// Parse a plan file without validating it.
pub fn parse_plan_file(text: &str) -> Result<FloorPlanFile, String> {
    toml::from_str(text).map_err(|e| format!("floor plan: {e}"))
}

/// A built-in environment by name (`A`..`D`).
pub fn builtin_environment(name: &str) -> Result<FloorPlan, String> {
    parse_plan(builtin_source(name)?)
}

/// `copies` copies of a plan side by side along +x, each corridor joined to the next by a door
/// as wide as the corridor: a larger office at the same density, for benchmarks of big swarms.
/// The plan must have exactly one corridor that spans its full width.
pub fn tiled(file: &FloorPlanFile, copies: usize) -> Result<FloorPlanFile, String> {
    let xs = || {
        file.locations
            .iter()
            .flat_map(|l| l.polygon.iter().map(|p| p[0]))
    };
    let (x0, x1) = (
        xs().fold(f64::INFINITY, f64::min),
        xs().fold(f64::NEG_INFINITY, f64::max),
    );
    let corridors: Vec<_> = file
        .locations
        .iter()
        .filter(|l| l.kind == LocationKind::Corridor)
        .collect();
    let [corridor] = corridors[..] else {
        return Err(format!(
            "tiling needs exactly one corridor, plan {:?} has {}",
            file.name,
            corridors.len()
        ));
    };
    let cx = |f: fn(f64, f64) -> f64, init| corridor.polygon.iter().map(|p| p[0]).fold(init, f);
    let cy = |f: fn(f64, f64) -> f64, init| corridor.polygon.iter().map(|p| p[1]).fold(init, f);
    let (y0, y1) = (cy(f64::min, f64::INFINITY), cy(f64::max, f64::NEG_INFINITY));
    if cx(f64::min, f64::INFINITY) > x0 + 1e-9 || cx(f64::max, f64::NEG_INFINITY) < x1 - 1e-9 {
        return Err(format!(
            "tiling needs the corridor of {:?} to span the plan's width",
            file.name
        ));
    }
    let width = x1 - x0;
    let name = |n: &str, k: usize| {
        if k == 0 {
            n.to_string()
        } else {
            format!("{n}#{k}")
        }
    };
    let shift = |p: [f64; 2], k: usize| [p[0] + width * k as f64, p[1]];
    let mut out = FloorPlanFile {
        name: format!("{}x{copies}", file.name),
        locations: Vec::new(),
        doors: Vec::new(),
        walls: Vec::new(),
    };
    for k in 0..copies.max(1) {
        for l in &file.locations {
            let mut l = l.clone();
            l.name = name(&l.name, k);
            l.polygon = l.polygon.iter().map(|p| shift(*p, k)).collect();
            out.locations.push(l);
        }
        for d in &file.doors {
            let mut d = d.clone();
            d.between = [name(&d.between[0], k), name(&d.between[1], k)];
            d.segment = [shift(d.segment[0], k), shift(d.segment[1], k)];
            out.doors.push(d);
        }
        out.walls
            .extend(file.walls.iter().map(|w| [shift(w[0], k), shift(w[1], k)]));
        if k > 0 {
            let x = x0 + width * k as f64;
            out.doors.push(DoorFile {
                between: [name(&corridor.name, k - 1), name(&corridor.name, k)],
                segment: [[x, y0], [x, y1]],
            });
        }
    }
    Ok(out)
}

/// The TOML text of a built-in environment.
pub fn builtin_source(name: &str) -> Result<&'static str, String> {
    let (_, text) = SOURCES
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            format!(
                "unknown environment {name:?}; built-in ones are {}",
                BUILTIN_ENVIRONMENTS.join(", ")
            )
        })?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;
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
    fn tiling_joins_corridors_and_keeps_every_room() {
        let file = parse_plan_file(builtin_source("A").unwrap()).unwrap();
        let plan = FloorPlan::from_file(tiled(&file, 3).unwrap()).unwrap();
        assert_eq!(plan.locations.len(), 15);
        assert_eq!(plan.rooms().count(), 12);
        let c1 = plan.location_by_name("corridor#1").unwrap().id;
        // corridor#1 reaches its four rooms and both neighbouring corridors.
        assert_eq!(plan.adjacency[c1.0 as usize].len(), 6);
        // No wall closes the corridor between copies.
        let x = 10.0;
        assert!(!plan.walls.iter().any(|w| (w.a.x - x).abs() < 1e-9
            && (w.b.x - x).abs() < 1e-9
            && w.a.y.min(w.b.y) < 1.0
            && w.a.y.max(w.b.y) > 1.0));
    }

    #[test]
    fn indexed_lookups_agree_with_trying_every_location() {
        for env in BUILTIN_ENVIRONMENTS {
            let file = parse_plan_file(builtin_source(env).unwrap()).unwrap();
            let plan = FloorPlan::from_file(tiled(&file, 7).unwrap()).unwrap();
            let (lo, hi) = plan.bounds();
            // A lattice finer than any wall thickness, beyond the plan's edges too.
            for i in 0..=700 {
                for j in 0..=60 {
                    let p = crate::P2::new(
                        lo.x - 1.0 + (hi.x - lo.x + 2.0) * i as f64 / 700.0,
                        lo.y - 1.0 + (hi.y - lo.y + 2.0) * j as f64 / 60.0,
                    );
                    assert_eq!(plan.locate(&p), plan.locate_linear(&p), "{env} {p:?}");
                    for tol in [0.1, 0.2, 0.5, 2.0] {
                        let (a, b) = (plan.locate_near(&p, tol), plan.locate_near_linear(&p, tol));
                        assert_eq!(a, b, "{env} {p:?} {tol}");
                    }
                }
            }
        }
    }

    #[test]
    fn bad_files_give_clear_errors() {
        let err = parse_plan("name = 3").unwrap_err();
        assert!(err.starts_with("floor plan:"), "{err}");
        let err = parse_plan("name = \"x\"\nlocations = []").unwrap_err();
        assert!(err.contains("no locations"), "{err}");
    }
}
