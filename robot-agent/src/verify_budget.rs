//! How many signatures a robot checks for each sender per simulated second. A signature check
//! costs ~44 us, so without a bound a flood of well-formed forgeries turns the check against the
//! checker (a red team took agents from 0.2 to 1.1 cores and below 0.8 commands per tick). What
//! is over budget is dropped unmerged, not lost: an honest sender repeats its whole table every
//! gossip period. Senders are whoever a message claims (gossip is not authenticated per sender),
//! so the swarm's known robots get a bucket each and every other claimed id shares one: the
//! checks per second are bounded by (robots + 1) x the budget, whatever the attacker claims.

use protocol::{RobotId, SimTime};
use std::collections::HashMap;

/// The bucket every sender the swarm does not know shares.
const STRANGERS: RobotId = RobotId(u32::MAX);

#[derive(Debug, Clone, Default)]
pub struct VerifyBudget {
    per_sender_per_s: u32,
    /// Per sender: the simulated second of its window, and the checks spent in it.
    spent: HashMap<RobotId, (u64, u32)>,
}

impl VerifyBudget {
    pub fn new(per_sender_per_s: u32) -> VerifyBudget {
        VerifyBudget {
            per_sender_per_s,
            spent: HashMap::new(),
        }
    }

    /// Spend one check on `sender`'s behalf at `now`; false when its budget for this second is
    /// gone. `known`: whether the sender is one of the swarm's robots.
    pub fn take(&mut self, sender: RobotId, known: bool, now: SimTime) -> bool {
        let who = if known { sender } else { STRANGERS };
        let second = now.0 / 1000;
        let (window, used) = self.spent.entry(who).or_insert((second, 0));
        if *window != second {
            (*window, *used) = (second, 0);
        }
        if *used >= self.per_sender_per_s {
            return false;
        }
        *used += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_sender_gets_its_budget_every_second_and_strangers_share_one() {
        let mut b = VerifyBudget::new(3);
        let t = SimTime(5_200);
        assert_eq!((0..5).filter(|_| b.take(RobotId(1), true, t)).count(), 3);
        // Another robot's budget is its own; strangers share one, whatever id they claim.
        assert!(b.take(RobotId(2), true, t));
        let strangers = (0..10)
            .filter(|i| b.take(RobotId(100 + i), false, t))
            .count();
        assert_eq!(strangers, 3);
        // The next simulated second refills it.
        assert!(b.take(RobotId(1), true, SimTime(6_000)));
    }
}
