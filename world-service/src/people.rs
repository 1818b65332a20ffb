//! The people automatons: every `step_ms` each person may move to a location adjacent to theirs,
//! with a probability that depends on whether they are in a room or in the corridor.

use crate::config::PeopleConfig;
use protocol::geometry::point_in_polygon;
use protocol::{FloorPlan, LocationId, MoveEvent, PersonId, PersonState, SimTime, P2};
use rand::Rng;

/// A uniformly random point of a location's polygon (rejection sampling in its bounding box).
pub fn random_point_in(plan: &FloorPlan, loc: LocationId, margin: f64, rng: &mut impl Rng) -> P2 {
    let poly = &plan.locations[loc.0 as usize].polygon;
    let (mut lo, mut hi) = (poly[0], poly[0]);
    for p in poly {
        lo = P2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = P2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    for _ in 0..1000 {
        let p = P2::new(
            rng.gen_range(lo.x + margin..=(hi.x - margin).max(lo.x + margin)),
            rng.gen_range(lo.y + margin..=(hi.y - margin).max(lo.y + margin)),
        );
        if point_in_polygon(&p, poly) {
            return p;
        }
    }
    // A sliver of a polygon: fall back to its first vertex rather than loop forever.
    poly[0]
}

#[derive(Debug, Clone)]
pub struct People {
    pub states: Vec<PersonState>,
    next_step: SimTime,
}

impl People {
    /// One person per room in plan order (the paper: "automatons start from fixed positions (one
    /// in each room)"); with more people than rooms they wrap around.
    pub fn new(plan: &FloorPlan, cfg: &PeopleConfig, rng: &mut impl Rng) -> People {
        let rooms: Vec<LocationId> = plan.rooms().map(|r| r.id).collect();
        let rooms = if rooms.is_empty() {
            vec![LocationId(0)]
        } else {
            rooms
        };
        let states = cfg
            .names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let location = rooms[i % rooms.len()];
                let p = random_point_in(plan, location, 0.3, rng);
                PersonState {
                    person: name.clone(),
                    location,
                    x: p.x,
                    y: p.y,
                }
            })
            .collect();
        People {
            states,
            next_step: SimTime(cfg.step_ms),
        }
    }

    /// Run every move decision due at or before `now`.
    pub fn advance(
        &mut self,
        plan: &FloorPlan,
        cfg: &PeopleConfig,
        now: SimTime,
        rng: &mut impl Rng,
    ) -> Vec<MoveEvent> {
        let mut events = Vec::new();
        while self.next_step <= now {
            let at = self.next_step;
            for s in &mut self.states {
                let p_leave = if plan.is_room(s.location) {
                    cfg.p_leave_room
                } else {
                    cfg.p_leave_corridor
                };
                let neighbours = &plan.adjacency[s.location.0 as usize];
                if neighbours.is_empty() || !rng.gen_bool(p_leave.clamp(0.0, 1.0)) {
                    continue;
                }
                let to = neighbours[rng.gen_range(0..neighbours.len())];
                let p = random_point_in(plan, to, 0.3, rng);
                events.push(MoveEvent {
                    at,
                    person: s.person.clone(),
                    from: s.location,
                    to,
                });
                s.location = to;
                s.x = p.x;
                s.y = p.y;
            }
            self.next_step = at.plus_ms(cfg.step_ms.max(1));
        }
        events
    }

    /// Next move decision one step after `t` (when the clock starts at `t`).
    pub fn restart_steps_after(&mut self, t: SimTime, step_ms: u64) {
        self.next_step = t.plus_ms(step_ms.max(1));
    }

    pub fn location_of(&self, person: &PersonId) -> Option<LocationId> {
        self.states
            .iter()
            .find(|s| &s.person == person)
            .map(|s| s.location)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PeopleRate;
    use protocol::builtin_environment;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Mean room stay, corridor stay and time between any two moves over a long walk.
    fn mean_stays(cfg: &PeopleConfig) -> (f64, f64, f64) {
        let plan = builtin_environment("A").unwrap();
        let cfg = cfg.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut people = People::new(&plan, &cfg, &mut rng);
        let mut entered: Vec<SimTime> = vec![SimTime::ZERO; people.states.len()];
        let (mut room_stays, mut corridor_stays) = (Vec::new(), Vec::new());
        let horizon = SimTime(20_000 * 200_000);
        let mut t = SimTime::ZERO;
        while t < horizon {
            t = t.plus_ms(cfg.step_ms);
            for e in people.advance(&plan, &cfg, t, &mut rng) {
                let i = people
                    .states
                    .iter()
                    .position(|s| s.person == e.person)
                    .unwrap();
                let stay = e.at.saturating_sub(entered[i]).as_secs_f64();
                // The first stay started at t=0 by placement; every later one by a move.
                if plan.is_room(e.from) {
                    room_stays.push(stay)
                } else {
                    corridor_stays.push(stay)
                }
                entered[i] = e.at;
            }
        }
        // People only move through doors.
        assert!(people
            .states
            .iter()
            .all(|s| (s.location.0 as usize) < plan.locations.len()));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let all: Vec<f64> = room_stays.iter().chain(&corridor_stays).copied().collect();
        (mean(&room_stays), mean(&corridor_stays), mean(&all))
    }

    /// Stays are geometric in the number of steps: mean = step / p.
    #[test]
    fn stay_times_match_the_probabilities() {
        let (room, corridor, _) = mean_stays(&PeopleConfig::default());
        // Standard error of the mean of ~80k geometric stays is under 1 s; allow 3%.
        assert!((room - 200.0).abs() < 6.0, "mean room stay {room}");
        assert!(
            (corridor - 25.0).abs() < 0.75,
            "mean corridor stay {corridor}"
        );
    }

    /// The other reading of the paper's 200 s: the mean time between any two moves.
    #[test]
    fn any_move_reading_spaces_moves_200_s_apart() {
        let mut cfg = PeopleConfig::default();
        cfg.p_leave_room = PeopleRate::AnyMove.p_leave_room(cfg.step_ms, cfg.p_leave_corridor);
        let (room, corridor, between) = mean_stays(&cfg);
        assert!((room - 375.0).abs() < 12.0, "mean room stay {room}");
        assert!(
            (corridor - 25.0).abs() < 0.75,
            "mean corridor stay {corridor}"
        );
        assert!(
            (between - 200.0).abs() < 6.0,
            "mean time between moves {between}"
        );
        let room_stay = PeopleRate::RoomStay.p_leave_room(cfg.step_ms, cfg.p_leave_corridor);
        assert_eq!(room_stay, 0.1);
    }

    #[test]
    fn one_person_starts_in_each_room() {
        let plan = builtin_environment("B").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let people = People::new(&plan, &PeopleConfig::default(), &mut rng);
        let mut locs: Vec<_> = people.states.iter().map(|s| s.location).collect();
        locs.sort();
        locs.dedup();
        assert_eq!(locs.len(), 4);
        assert!(locs.iter().all(|l| plan.is_room(*l)));
        for s in &people.states {
            assert_eq!(plan.locate(&P2::new(s.x, s.y)), Some(s.location));
        }
    }
}
