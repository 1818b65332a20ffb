use super::*;

/// The doors found on each edge through the index are those found trying every door, and
/// so are the walls, on 7 copies of every built-in environment side by side.
#[test]
fn indexed_doors_give_the_walls_of_trying_every_door() {
    for name in crate::plans::BUILTIN_ENVIRONMENTS {
        let file =
            crate::plans::parse_plan_file(crate::plans::builtin_source(name).unwrap()).unwrap();
        let plan = FloorPlan::from_file(crate::plans::tiled(&file, 7).unwrap()).unwrap();
        let edges: Vec<Segment> = plan
            .locations
            .iter()
            .flat_map(|l| polygon_edges(&l.polygon))
            .collect();
        let every: Vec<Vec<usize>> = edges
            .iter()
            .map(|e| {
                (0..plan.doors.len())
                    .filter(|&d| covers(e, &plan.doors[d].segment))
                    .collect()
            })
            .collect();
        let indexed = doors_on_edges(&edges, &plan.doors);
        assert_eq!(indexed, every, "{name}");
        assert!(
            every.iter().filter(|d| !d.is_empty()).count() >= plan.doors.len(),
            "{name}"
        );
        assert_eq!(
            walls_from(&edges, &plan.doors, &indexed),
            walls_from(&edges, &plan.doors, &every),
            "{name}"
        );
    }
}

fn two_rooms() -> FloorPlanFile {
    FloorPlanFile {
        name: "t".into(),
        locations: vec![
            LocationFile {
                name: "corridor".into(),
                kind: LocationKind::Corridor,
                polygon: vec![[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]],
            },
            LocationFile {
                name: "room".into(),
                kind: LocationKind::Room,
                polygon: vec![[0.0, 2.0], [4.0, 2.0], [4.0, 5.0], [0.0, 5.0]],
            },
        ],
        doors: vec![DoorFile {
            between: ["corridor".into(), "room".into()],
            segment: [[1.5, 2.0], [2.5, 2.0]],
        }],
        walls: vec![],
    }
}

#[test]
fn walls_leave_a_gap_at_the_door_and_dedupe_shared_edges() {
    let plan = FloorPlan::from_file(two_rooms()).unwrap();
    let on_shared: Vec<_> = plan
        .walls
        .iter()
        .filter(|w| (w.a.y - 2.0).abs() < 1e-9 && (w.b.y - 2.0).abs() < 1e-9)
        .collect();
    assert_eq!(
        on_shared.len(),
        2,
        "shared edge minus the door = two pieces, once each"
    );
    let total: f64 = on_shared.iter().map(|w| w.length()).sum();
    assert!((total - 3.0).abs() < 1e-9);
    assert_eq!(plan.walls.len(), 2 + 3 + 3);
    assert_eq!(plan.adjacency[0], vec![LocationId(1)]);
}

#[test]
fn lookup_and_validation() {
    let plan = FloorPlan::from_file(two_rooms()).unwrap();
    assert_eq!(plan.locate(&Point2::new(1.0, 1.0)), Some(LocationId(0)));
    assert_eq!(plan.locate(&Point2::new(1.0, 3.0)), Some(LocationId(1)));
    assert_eq!(plan.locate(&Point2::new(9.0, 3.0)), None);
    assert_eq!(
        plan.locate_near(&Point2::new(4.05, 3.0), 0.1),
        Some(LocationId(1))
    );

    let mut bad = two_rooms();
    bad.doors[0].segment = [[1.5, 2.5], [2.5, 2.5]];
    assert!(matches!(
        FloorPlan::from_file(bad),
        Err(FloorPlanError::DoorOffEdge(..))
    ));
    let mut bad = two_rooms();
    bad.locations[1].name = "corridor".into();
    assert!(matches!(
        FloorPlan::from_file(bad),
        Err(FloorPlanError::DuplicateName(_))
    ));
    let mut bad = two_rooms();
    bad.locations[1].polygon = vec![[0.0, 0.0], [1.0, f64::NAN], [2.0, 2.0]];
    assert!(matches!(
        FloorPlan::from_file(bad),
        Err(FloorPlanError::BadPolygon(_))
    ));
}
