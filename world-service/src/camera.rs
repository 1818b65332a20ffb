//! The camera frame model: what a frame taken by a robot shows. The paper samples an image from a
//! pool chosen by (the robot's location, the people present there); this is that key. The Zenoh
//! shell turns it into a JPEG, the in-process experiment hands it to a `Perception` model.

use protocol::{LocationId, PersonId, RobotId, SimTime};

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameTruth {
    pub robot: RobotId,
    pub frame_id: u64,
    pub taken_at: SimTime,
    /// The robot's location when the frame was taken (None if it stands outside every polygon).
    pub location: Option<LocationId>,
    /// People present in that location, in a stable order.
    pub present: Vec<PersonId>,
}

/// When each robot's camera fires: once per period, robots spread evenly over the period so the
/// identification pipeline sees a steady load rather than bursts.
#[derive(Debug, Clone)]
pub struct CameraSchedule {
    period_ms: u64,
    next: Vec<SimTime>,
}

impl CameraSchedule {
    pub fn new(robots: usize, period_ms: u64) -> CameraSchedule {
        let period_ms = period_ms.max(1);
        let n = robots.max(1) as u64;
        CameraSchedule {
            period_ms,
            next: (0..robots as u64)
                .map(|i| SimTime(i * period_ms / n))
                .collect(),
        }
    }

    /// Whether robot `i` takes a frame at `now`, without advancing its schedule.
    pub fn is_due(&self, i: usize, now: SimTime) -> bool {
        self.next.get(i).is_some_and(|next| now >= *next)
    }

    /// Whether robot `i` takes a frame at `now`; advances its schedule past `now` if so.
    pub fn due(&mut self, i: usize, now: SimTime) -> bool {
        let Some(next) = self.next.get_mut(i) else {
            return false;
        };
        if now < *next {
            return false;
        }
        let missed = (now.0 - next.0) / self.period_ms + 1;
        *next = next.plus_ms(missed.saturating_mul(self.period_ms));
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_once_per_period_for_any_step() {
        for (period, dt) in [(1000, 100), (250, 100), (1000, 300)] {
            let mut s = CameraSchedule::new(3, period);
            let mut fired = [0u32; 3];
            let mut t = 0;
            while t < 60_000 {
                for (i, f) in fired.iter_mut().enumerate() {
                    let due = s.is_due(i, SimTime(t));
                    assert_eq!(s.due(i, SimTime(t)), due);
                    *f += u32::from(due);
                }
                t += dt;
            }
            let expected = 60_000 / period.max(dt);
            for f in fired {
                assert!(
                    (f as i64 - expected as i64).abs() <= 1,
                    "period {period} dt {dt}: {f}"
                );
            }
        }
    }
}
