//! What a brain is configured with: its walk, radio, gossip, the checks every record passes,
//! and how it stamps its own sightings.

use crate::walk::WalkConfig;
use protocol::{PersonId, SightingKeys, SightingSigner};
use std::sync::Arc;

#[derive(Debug, Clone, PartialEq)]
pub struct BrainConfig {
    pub walk: WalkConfig,
    /// Radio range, m (paper: 2.5 m). Gossip from senders farther than this is dropped.
    pub range: f64,
    /// Gossip period, ms (*: 1 s; the paper's robots send "all [their] data" to robots in range).
    pub gossip_period_ms: u64,
    /// Records stamped more than this after our clock are refused (*: 2 s of clock skew).
    pub future_tolerance_ms: u64,
    /// Frames awaiting identification beyond this are forgotten, oldest first (*: 8).
    pub max_pending_frames: usize,
    /// Bounds against hostile or broken peers. One cap for the table and for a gossip message, so
    /// a robot's own gossip is never too big for its peers to accept (*: far above an office's
    /// population); bytes of a person's name.
    pub max_persons: usize,
    pub max_person_name: usize,
    /// The people this run tracks (the world's, or the face gallery's on real robots): records
    /// of anybody else are refused. None: any name (within the bounds).
    pub roster: Option<Arc<Vec<PersonId>>>,
    /// In a secure swarm: this robot signs its sightings, and merges only records whose
    /// signature verifies against their observer's key. None: unsigned (loopback, in-process).
    pub signer: Option<Arc<SightingSigner>>,
    pub sighting_keys: Option<Arc<SightingKeys>>,
    /// With sighting keys: signatures checked per sender per simulated second at most (*: 64,
    /// far above an honest sender's new records: its table's changes since its last gossip).
    pub verify_budget: u32,
    /// Sabotage, for the flood attack's failure test: check every record's signature, with no
    /// budget and no "one record per person per message" (*: false).
    pub verify_all: bool,
    /// Say each gossip message taken in (`Action::Heard`: its sender, a digest, what was
    /// refused), for the history the chaos checker reads; off, the brain spends nothing on it.
    pub note_gossip: bool,
    /// Merge what gossip brings (off only as the chaos checker's own sabotage: the robot takes
    /// gossip in and keeps none of it).
    pub merge_gossip: bool,
    /// Gossip the whole table (off only as the chaos checker's own sabotage: the robot tells
    /// its own sightings alone, relaying nothing it heard).
    pub relay_gossip: bool,
    /// How the robot stamps its own sightings (*: hybrid).
    pub clock_rule: ClockRule,
}

/// How a robot stamps its own sightings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClockRule {
    /// A hybrid logical clock: the photo's time, or 1 ms after the freshest record the robot
    /// held when it took the photo, whichever is later. A sighting made after learning of a
    /// record then always supersedes it, however far behind this robot's clock is; the future
    /// tolerance bounds how far ahead any stamp can pull it.
    #[default]
    Hybrid,
    /// The photo's time alone: a robot whose clock is behind loses its own fresher sightings to
    /// records it already held (kept to measure what the hybrid rule prevents).
    Physical,
}

impl Default for BrainConfig {
    fn default() -> Self {
        BrainConfig {
            walk: WalkConfig::default(),
            range: 2.5,
            gossip_period_ms: 1000,
            future_tolerance_ms: 2000,
            max_pending_frames: 8,
            max_persons: 256,
            max_person_name: 64,
            roster: None,
            signer: None,
            sighting_keys: None,
            verify_budget: 64,
            verify_all: false,
            note_gossip: false,
            merge_gossip: true,
            relay_gossip: true,
            clock_rule: ClockRule::Hybrid,
        }
    }
}
