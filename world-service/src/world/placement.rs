//! Where the robots start: random free places of the floor, none touching a wall or another.

use super::{Body, WorldError, PLACEMENT_MARGIN};
use crate::grid::{Grid, WallIndex};
use crate::lidar::Heading;
use protocol::{FloorPlan, Pose, Velocity, P2};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Random sequential placement of discs jams near 55 % cover; past half the floor it would spin
/// for ages, so refuse at once.
pub(super) fn check_density(plan: &FloorPlan, robots: usize, r: f64) -> Result<(), WorldError> {
    let floor: f64 = plan
        .locations
        .iter()
        .map(|l| protocol::geometry::polygon_area(&l.polygon))
        .sum();
    let cover = robots as f64 * std::f64::consts::PI * (r + PLACEMENT_MARGIN).powi(2) / floor;
    if cover > 0.5 {
        return Err(WorldError::TooDense {
            wanted: robots,
            percent: 100.0 * cover,
            plan: plan.name.clone(),
        });
    }
    Ok(())
}

/// `robots` robots of radius `r` at random free places of the plan, facing random ways; their
/// positions, the last few of which `grid` has not taken yet.
pub(super) fn place_robots(
    plan: &FloorPlan,
    robots: usize,
    r: f64,
    touch_walls: &WallIndex,
    grid: &mut Grid,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Body>, Vec<P2>), WorldError> {
    let (lo, hi) = plan.bounds();
    let hits_wall = |p: &P2, radius: f64| {
        touch_walls
            .near(p)
            .iter()
            .any(|&w| plan.walls[w as usize].distance_to(p) < radius)
    };
    let mut bodies: Vec<Body> = Vec::with_capacity(robots);
    let mut positions: Vec<P2> = Vec::with_capacity(robots);
    // positions[..in_grid] are in the grid.
    let mut in_grid = 0;
    let mut attempts = 0usize;
    let max_attempts = 10_000 + robots * 1000;
    while bodies.len() < robots && attempts < max_attempts {
        attempts += 1;
        let p = P2::new(rng.gen_range(lo.x..hi.x), rng.gen_range(lo.y..hi.y));
        if plan.locate(&p).is_none() || hits_wall(&p, r + PLACEMENT_MARGIN) {
            continue;
        }
        let gap = 2.0 * r + PLACEMENT_MARGIN;
        let mut free = positions[in_grid..].iter().all(|q| (q - p).norm() >= gap);
        grid.for_each_near(&p, gap, |_, q| free &= (q - p).norm() >= gap);
        if !free {
            continue;
        }
        positions.push(p);
        // The last few placed are checked one by one; the grid takes them in batches.
        if positions.len() - in_grid >= 64 {
            grid.rebuild(positions.iter().copied());
            in_grid = positions.len();
        }
        let pose = Pose::new(
            p.x,
            p.y,
            rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
        );
        bodies.push(Body {
            pose,
            heading: Heading::of(pose.theta),
            cmd: Velocity::STOP,
            cmd_at: None,
            applied: Velocity::STOP,
            accel: 0.0,
            frames: 0,
            bumps: 0,
        });
    }
    if bodies.len() < robots {
        return Err(WorldError::NoRoom {
            wanted: robots,
            placed: bodies.len(),
            radius: r,
            plan: plan.name.clone(),
        });
    }
    Ok((bodies, positions))
}
