//! The one interpreter of the brain's actions, whatever the transport.
//!
//! A *body* is what carries the brain's decisions out: the in-process simulation, the Zenoh shell,
//! a ROS 2 robot. Each implements [`Body`]; a [`Driver`] feeds an event to the brain and hands
//! every action to the body in order. `Identify` is an action like the others: a body that can
//! name the people in a frame at once (a simulator with a perception model) answers it on the
//! spot and the answer reaches the brain before the next action; a body that must ask a face
//! service answers `None` and later feeds the reply as [`Event::Identified`].

use crate::brain::{Action, Brain, Event};
use protocol::{Belief, Gossip, PersonId, SimTime, Velocity};

pub trait Body {
    /// Send this velocity to the motors.
    fn drive(&mut self, velocity: Velocity);
    /// Broadcast to the robots in range.
    fn broadcast(&mut self, gossip: Gossip);
    /// The records table changed.
    fn belief(&mut self, belief: Belief);
    /// A gossip message was taken in (only with `note_gossip`): a body that keeps a history
    /// writes it down; others need not care.
    fn heard(&mut self, _note: protocol::GossipNote) {}
    /// Identify camera frame `frame_id`: the people in it if known now, else `None` (the answer,
    /// if any, comes later as [`Event::Identified`]).
    fn identify(&mut self, frame_id: u64) -> Option<Vec<PersonId>>;
}

/// Feeds events to a brain and its actions to a body, reusing one action buffer.
#[derive(Debug, Default)]
pub struct Driver {
    actions: Vec<Action>,
}

impl Driver {
    pub fn new() -> Driver {
        Driver::default()
    }

    /// Hand `event` to the brain at `now` and carry out what it decides.
    pub fn handle(&mut self, brain: &mut Brain, event: Event, now: SimTime, body: &mut dyn Body) {
        let mut actions = std::mem::take(&mut self.actions);
        brain.handle(event, now, &mut actions);
        carry_out(brain, now, body, &mut actions);
        self.actions = actions;
    }

    /// Carry out `actions` the brain already decided at `now` (draining them): for a
    /// simulation that lets brains decide on several threads and acts in a fixed order.
    pub fn carry_out(
        &mut self,
        brain: &mut Brain,
        now: SimTime,
        actions: &mut Vec<Action>,
        body: &mut dyn Body,
    ) {
        carry_out(brain, now, body, actions);
    }
}

fn carry_out(brain: &mut Brain, now: SimTime, body: &mut dyn Body, actions: &mut Vec<Action>) {
    for action in actions.drain(..) {
        match action {
            Action::Drive(v) => body.drive(v),
            Action::Broadcast(g) => body.broadcast(g),
            Action::BeliefChanged(b) => body.belief(b),
            Action::Heard(n) => body.heard(n),
            Action::Identify { frame_id } => {
                if let Some(people) = body.identify(frame_id) {
                    let mut answer = Vec::new();
                    brain.handle(Event::Identified { frame_id, people }, now, &mut answer);
                    carry_out(brain, now, body, &mut answer);
                }
            }
        }
    }
}
