//! Floor plans: locations (rooms and a corridor) as polygons, doors between them, and walls.
//!
//! They live in `protocol` because both sides need them: the world simulates the plan and the agent
//! looks up "which location am I in" from its own pose without depending on the simulator.
//!
//! A plan is data (`FloorPlanFile`, e.g. TOML). Walls are derived: every polygon edge is a wall
//! except where a door segment lies on it; extra walls (furniture, pillars) may be listed too.

use crate::buckets::{bounding_box, Aabb, StaticBuckets};
use crate::geometry::{
    distance_to_polygon_boundary, point_in_polygon, polygon_area, polygon_edges, Segment, P2,
};
use crate::ids::LocationId;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::sync::OnceLock;
use thiserror::Error;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LocationKind {
    Room,
    Corridor,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Location {
    pub id: LocationId,
    pub name: String,
    pub kind: LocationKind,
    pub polygon: Vec<P2>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Door {
    pub between: (LocationId, LocationId),
    pub segment: Segment,
}

/// The on-disk shape of a plan.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorPlanFile {
    pub name: String,
    pub locations: Vec<LocationFile>,
    #[serde(default)]
    pub doors: Vec<DoorFile>,
    #[serde(default)]
    pub walls: Vec<[[f64; 2]; 2]>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocationFile {
    pub name: String,
    pub kind: LocationKind,
    pub polygon: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorFile {
    pub between: [String; 2],
    pub segment: [[f64; 2]; 2],
}

#[derive(Debug, Error, PartialEq)]
pub enum FloorPlanError {
    #[error("floor plan has no locations")]
    Empty,
    #[error("floor plan has {0} locations; at most 65535 are supported")]
    TooMany(usize),
    #[error("location {0:?} appears twice")]
    DuplicateName(String),
    #[error("location {0:?} needs a polygon of at least 3 finite points with non-zero area")]
    BadPolygon(String),
    #[error("door between {0:?} and {1:?} names an unknown location")]
    UnknownDoorLocation(String, String),
    #[error("door between {0:?} and {1:?} does not lie on an edge of both locations")]
    DoorOffEdge(String, String),
    #[error("a wall or door coordinate is not finite")]
    NonFinite,
}

/// A validated plan with derived walls and adjacency. Treat it as frozen once made: lookups
/// build an index of its locations on first use (make a new plan with `from_file` to change it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorPlan {
    pub name: String,
    pub locations: Vec<Location>,
    pub doors: Vec<Door>,
    pub walls: Vec<Segment>,
    /// `adjacency[l]`: locations reachable from `l` through one door, ascending.
    pub adjacency: Vec<Vec<LocationId>>,
    /// Built on the first lookup; not on the wire.
    #[serde(skip)]
    index: LocationIndex,
}

/// Locations bucketed by their boxes grown by [`NEAR_MARGIN`]: `locate` and `locate_near` look
/// at the few locations around a point, not at every room of the floor.
#[derive(Default, Clone)]
struct LocationIndex(OnceLock<StaticBuckets>);

/// `locate_near` tolerances up to this use the index; larger ones scan every location.
const NEAR_MARGIN: f64 = 0.5;

impl PartialEq for LocationIndex {
    /// A cache: two plans are equal by their data, whether or not either has been looked into.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for LocationIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LocationIndex")
    }
}

const EPS: f64 = 1e-6;

fn pt(a: [f64; 2]) -> P2 {
    Point2::new(a[0], a[1])
}

impl FloorPlan {
    pub fn from_file(file: FloorPlanFile) -> Result<FloorPlan, FloorPlanError> {
        if file.locations.is_empty() {
            return Err(FloorPlanError::Empty);
        }
        if file.locations.len() > u16::MAX as usize {
            return Err(FloorPlanError::TooMany(file.locations.len()));
        }
        let mut names = HashSet::new();
        let mut locations = Vec::new();
        for (i, l) in file.locations.iter().enumerate() {
            if !names.insert(l.name.clone()) {
                return Err(FloorPlanError::DuplicateName(l.name.clone()));
            }
            let polygon: Vec<P2> = l.polygon.iter().copied().map(pt).collect();
            let finite = polygon.iter().all(|p| p.x.is_finite() && p.y.is_finite());
            if polygon.len() < 3 || !finite || polygon_area(&polygon) < EPS {
                return Err(FloorPlanError::BadPolygon(l.name.clone()));
            }
            locations.push(Location {
                id: LocationId(i as u16),
                name: l.name.clone(),
                kind: l.kind,
                polygon,
            });
        }
        let find = |n: &str| locations.iter().find(|l| l.name == n).map(|l| l.id);
        let mut doors = Vec::new();
        for d in &file.doors {
            let [na, nb] = &d.between;
            let (Some(a), Some(b)) = (find(na), find(nb)) else {
                return Err(FloorPlanError::UnknownDoorLocation(na.clone(), nb.clone()));
            };
            let segment = Segment::new(pt(d.segment[0]), pt(d.segment[1]));
            if !finite_seg(&segment) {
                return Err(FloorPlanError::NonFinite);
            }
            let on = |id: LocationId| {
                polygon_edges(&locations[id.0 as usize].polygon).any(|e| covers(&e, &segment))
            };
            if !on(a) || !on(b) {
                return Err(FloorPlanError::DoorOffEdge(na.clone(), nb.clone()));
            }
            doors.push(Door {
                between: (a, b),
                segment,
            });
        }
        let mut walls = derive_walls(&locations, &doors);
        for w in &file.walls {
            let s = Segment::new(pt(w[0]), pt(w[1]));
            if !finite_seg(&s) {
                return Err(FloorPlanError::NonFinite);
            }
            walls.push(s);
        }
        let mut adjacency = vec![Vec::new(); locations.len()];
        for d in &doors {
            let (a, b) = d.between;
            adjacency[a.0 as usize].push(b);
            adjacency[b.0 as usize].push(a);
        }
        for adj in &mut adjacency {
            adj.sort();
            adj.dedup();
        }
        Ok(FloorPlan {
            name: file.name,
            locations,
            doors,
            walls,
            adjacency,
            index: LocationIndex::default(),
        })
    }

    pub fn location(&self, id: LocationId) -> Option<&Location> {
        self.locations.get(id.0 as usize)
    }

    pub fn location_by_name(&self, name: &str) -> Option<&Location> {
        self.locations.iter().find(|l| l.name == name)
    }

    pub fn rooms(&self) -> impl Iterator<Item = &Location> {
        self.locations
            .iter()
            .filter(|l| l.kind == LocationKind::Room)
    }

    pub fn is_room(&self, id: LocationId) -> bool {
        self.location(id)
            .is_some_and(|l| l.kind == LocationKind::Room)
    }

    /// The location containing `p`, if any (first match on shared edges).
    pub fn locate(&self, p: &P2) -> Option<LocationId> {
        self.candidates(p)
            .iter()
            .map(|&i| &self.locations[i as usize])
            .find(|l| point_in_polygon(p, &l.polygon))
            .map(|l| l.id)
    }

    /// The location containing `p`, or else the one whose boundary is nearest to `p` within
    /// `tolerance` (a robot straddling a doorway is in one of the two rooms).
    pub fn locate_near(&self, p: &P2, tolerance: f64) -> Option<LocationId> {
        self.locate(p).or_else(|| {
            if tolerance <= NEAR_MARGIN {
                let near = self.candidates(p).iter();
                nearest_within(p, tolerance, near.map(|&i| &self.locations[i as usize]))
            } else {
                nearest_within(p, tolerance, self.locations.iter())
            }
        })
    }

    /// [`FloorPlan::locate`] by trying every location in turn: the reference the index is
    /// tested against, and the baseline of `swarm bench sim`.
    pub fn locate_linear(&self, p: &P2) -> Option<LocationId> {
        self.locations
            .iter()
            .find(|l| point_in_polygon(p, &l.polygon))
            .map(|l| l.id)
    }

    /// [`FloorPlan::locate_near`] by trying every location in turn.
    pub fn locate_near_linear(&self, p: &P2, tolerance: f64) -> Option<LocationId> {
        self.locate_linear(p)
            .or_else(|| nearest_within(p, tolerance, self.locations.iter()))
    }

    /// Ids of the locations whose box, grown by [`NEAR_MARGIN`], may hold `p`, ascending.
    fn candidates(&self, p: &P2) -> &[u32] {
        self.index
            .0
            .get_or_init(|| {
                let boxes: Vec<_> = self
                    .locations
                    .iter()
                    .map(|l| bounding_box(l.polygon.iter().copied(), NEAR_MARGIN))
                    .collect();
                // About one location per cell: a room's cells hold it and its neighbours.
                one_per_cell(&boxes)
            })
            .at(p)
    }

    /// Axis-aligned bounds `(min, max)` of all locations.
    pub fn bounds(&self) -> (P2, P2) {
        bounding_box(
            self.locations
                .iter()
                .flat_map(|l| l.polygon.iter().copied()),
            0.0,
        )
    }
}

/// The first of `locations` whose boundary is nearest to `p`, if within `tolerance`.
fn nearest_within<'a>(
    p: &P2,
    tolerance: f64,
    locations: impl Iterator<Item = &'a Location>,
) -> Option<LocationId> {
    locations
        .map(|l| (l.id, distance_to_polygon_boundary(p, &l.polygon)))
        .filter(|(_, d)| *d <= tolerance)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(id, _)| id)
}

fn finite_seg(s: &Segment) -> bool {
    [s.a.x, s.a.y, s.b.x, s.b.y].iter().all(|v| v.is_finite())
}

/// Whether `inner` lies on the line of `edge` and within its extent.
fn covers(edge: &Segment, inner: &Segment) -> bool {
    let tol = 1e-6;
    edge.distance_to(&inner.a) < tol && edge.distance_to(&inner.b) < tol
}

/// Walls = polygon edges minus the door gaps on them, with exact duplicates (edges shared by two
/// locations) removed.
fn derive_walls(locations: &[Location], doors: &[Door]) -> Vec<Segment> {
    let edges: Vec<Segment> = locations
        .iter()
        .flat_map(|l| polygon_edges(&l.polygon))
        .collect();
    let on_edge = doors_on_edges(&edges, doors);
    walls_from(&edges, doors, &on_edge)
}

/// For each edge, the doors on it, ascending: each door looked up among the edges whose box
/// holds its first end (a big floor has thousands of both).
fn doors_on_edges(edges: &[Segment], doors: &[Door]) -> Vec<Vec<usize>> {
    let mut on_edge = vec![Vec::new(); edges.len()];
    if edges.is_empty() || doors.is_empty() {
        return on_edge;
    }
    // Wider than `covers`' tolerance, so an end within it of an edge is inside the edge's box.
    let boxes: Vec<_> = edges
        .iter()
        .map(|e| bounding_box([e.a, e.b], 1e-5))
        .collect();
    let index = one_per_cell(&boxes);
    for (d, door) in doors.iter().enumerate() {
        for &e in index.at(&door.segment.a) {
            if covers(&edges[e as usize], &door.segment) {
                on_edge[e as usize].push(d);
            }
        }
    }
    on_edge
}

/// A bucket grid over `boxes` with cells (at least 0.5 m) sized for about one box each.
fn one_per_cell(boxes: &[Aabb]) -> StaticBuckets {
    let (lo, hi) = bounding_box(boxes.iter().flat_map(|&(a, b)| [a, b]), 0.0);
    let cell = ((hi.x - lo.x) * (hi.y - lo.y) / boxes.len().max(1) as f64)
        .sqrt()
        .max(0.5);
    StaticBuckets::new(lo, hi, cell, boxes)
}

/// The walls of `edges` with the gaps of the doors `on_edge` lists for each.
fn walls_from(edges: &[Segment], doors: &[Door], on_edge: &[Vec<usize>]) -> Vec<Segment> {
    let mut walls = Vec::new();
    let mut seen = HashSet::new();
    for (edge, on) in edges.iter().zip(on_edge) {
        let len = edge.length();
        if len < EPS {
            continue;
        }
        let dir = (edge.b - edge.a) / len;
        // Door intervals along this edge, in edge coordinates.
        let mut gaps: Vec<(f64, f64)> = on
            .iter()
            .map(|&d| {
                let d = &doors[d].segment;
                let t0 = (d.a - edge.a).dot(&dir);
                let t1 = (d.b - edge.a).dot(&dir);
                (t0.min(t1), t0.max(t1))
            })
            .collect();
        gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut start = 0.0;
        let mut pieces = Vec::new();
        for (g0, g1) in gaps {
            if g0 > start + EPS {
                pieces.push((start, g0));
            }
            start = start.max(g1);
        }
        if len > start + EPS {
            pieces.push((start, len));
        }
        for (t0, t1) in pieces {
            let s = Segment::new(edge.a + dir * t0, edge.a + dir * t1);
            if seen.insert(canonical(&s)) {
                walls.push(s);
            }
        }
    }
    walls
}

/// Endpoints rounded to 0.1 mm and ordered, so a shared edge seen from both sides dedups.
fn canonical(s: &Segment) -> [i64; 4] {
    let r = |v: f64| (v * 1e4).round() as i64;
    let (a, b) = ((r(s.a.x), r(s.a.y)), (r(s.b.x), r(s.b.y)));
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    [a.0, a.1, b.0, b.1]
}

#[cfg(test)]
#[path = "floorplan_tests.rs"]
mod tests;
