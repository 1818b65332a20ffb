//! The batcher's queue: one bounded FIFO per robot, served round-robin. A robot that floods the
//! service fills only its own queue and is refused, while every other robot's next frame waits
//! behind at most one frame of each other robot, not behind the flood.

use std::collections::{HashMap, VecDeque};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

pub struct FairQueue<T> {
    inner: Mutex<Inner<T>>,
    ready: Condvar,
}

struct Inner<T> {
    queues: HashMap<u32, VecDeque<T>>,
    /// Senders with something queued, in the order they are served.
    turn: VecDeque<u32>,
    len: usize,
    per_sender: usize,
    total: usize,
    closed: bool,
}

/// Why an item was not queued.
#[derive(Debug, PartialEq, Eq)]
pub enum Refused {
    /// This sender already has its share queued.
    SenderFull,
    /// Everything is full.
    Full,
    Closed,
}

impl<T> FairQueue<T> {
    pub fn new(per_sender: usize, total: usize) -> FairQueue<T> {
        FairQueue {
            inner: Mutex::new(Inner {
                queues: HashMap::new(),
                turn: VecDeque::new(),
                len: 0,
                per_sender: per_sender.max(1),
                total: total.max(1),
                closed: false,
            }),
            ready: Condvar::new(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner<T>> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn push(&self, sender: u32, item: T) -> Result<(), (Refused, T)> {
        let mut q = self.lock();
        if q.closed {
            return Err((Refused::Closed, item));
        }
        if q.len >= q.total {
            return Err((Refused::Full, item));
        }
        let per_sender = q.per_sender;
        let mine = q.queues.entry(sender).or_default();
        if mine.len() >= per_sender {
            return Err((Refused::SenderFull, item));
        }
        mine.push_back(item);
        if mine.len() == 1 {
            q.turn.push_back(sender);
        }
        q.len += 1;
        drop(q);
        self.ready.notify_one();
        Ok(())
    }

    /// The next item, round-robin over senders: waits until one is queued, `deadline` passes
    /// (None) or the queue is closed and empty (None).
    pub fn pop(&self, deadline: Option<Instant>) -> Option<T> {
        let mut q = self.lock();
        loop {
            if let Some(sender) = q.turn.pop_front() {
                let mine = q
                    .queues
                    .get_mut(&sender)
                    .expect("a sender in turn has a queue");
                let item = mine.pop_front().expect("a sender in turn has an item");
                if mine.is_empty() {
                    q.queues.remove(&sender);
                } else {
                    q.turn.push_back(sender);
                }
                q.len -= 1;
                return Some(item);
            }
            if q.closed {
                return None;
            }
            q = match deadline {
                None => self.ready.wait(q).unwrap_or_else(|p| p.into_inner()),
                Some(d) => {
                    let left = d.saturating_duration_since(Instant::now());
                    if left == Duration::ZERO {
                        return None;
                    }
                    self.ready
                        .wait_timeout(q, left)
                        .unwrap_or_else(|p| p.into_inner())
                        .0
                }
            };
        }
    }

    /// No more pushes; `pop` drains what is queued, then returns None.
    pub fn close(&self) {
        self.lock().closed = true;
        self.ready.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flooding_sender_fills_only_its_own_share_and_others_are_served_in_turn() {
        let q = FairQueue::new(3, 100);
        for i in 0..10 {
            let r = q.push(7, ("flood", i));
            assert_eq!(r.is_ok(), i < 3, "the flooder gets 3 places");
        }
        q.push(1, ("robot-1", 0)).unwrap();
        q.push(2, ("robot-2", 0)).unwrap();
        let order: Vec<_> = (0..5).map(|_| q.pop(None).unwrap().0).collect();
        assert_eq!(order, ["flood", "robot-1", "robot-2", "flood", "flood"]);
        assert_eq!(q.pop(Some(Instant::now())), None);
    }

    #[test]
    fn the_total_bounds_many_senders_and_close_drains() {
        let q = FairQueue::new(2, 3);
        for s in 0..3 {
            q.push(s, s).unwrap();
        }
        assert_eq!(q.push(9, 9), Err((Refused::Full, 9)));
        q.close();
        assert_eq!(q.push(1, 1), Err((Refused::Closed, 1)));
        assert_eq!(
            (0..4).map(|_| q.pop(None)).collect::<Vec<_>>(),
            [Some(0), Some(1), Some(2), None]
        );
    }
}
