//! The `face-service serve` process's command line as a typed value: what the binary parses, and
//! what `swarm` builds to start one (`swarm_args::to_args`). Pure: clap and serde only.

use crate::MatchMode;
use serde::Serialize;
use std::path::PathBuf;
pub use swarm_args::{SwarmArgs, ZenohArgs};

/// `face-service serve`'s flags.
#[derive(Debug, Clone, PartialEq, clap::Args, Serialize)]
pub struct ServeArgs {
    #[command(flatten)]
    #[serde(flatten)]
    pub zenoh: ZenohArgs,
    #[command(flatten)]
    #[serde(flatten)]
    pub run: SwarmArgs,
    /// People to enrol, `<person>/*.jpg` (default: the generated image pool's gallery).
    #[arg(long)]
    pub gallery: Option<PathBuf>,
    #[command(flatten)]
    #[serde(flatten)]
    pub matching: MatchArgs,
    #[command(flatten)]
    #[serde(flatten)]
    pub batch: BatchArgs,
    /// Print the service's statistics as one JSON line on stdout when stopping.
    #[arg(long = "stats-json")]
    pub stats_json: bool,
}

#[derive(Debug, Clone, PartialEq, clap::Args, Serialize)]
pub struct MatchArgs {
    /// Descriptor distance above which a face is "unknown".
    #[arg(long, default_value_t = 0.55)]
    pub threshold: f32,
    /// What a face's distance to a person is measured against.
    #[arg(long, value_enum, default_value_t = MatchMode::Nearest)]
    pub match_mode: MatchMode,
    /// Intra-op threads per model.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Another ONNX descriptor model instead of the converted FaceRecognitionNet (a FaceNet
    /// export, say); describe it with --embedder-config.
    #[arg(long)]
    pub embedder_model: Option<PathBuf>,
    /// JSON of the descriptor model's input: {"input": "...", "output": "...", "input_size": 160,
    /// "layout": "nchw"|"nhwc", "mean": [r,g,b], "divisor": [r,g,b], "eyes": [[x,y],[x,y]]}
    /// (eye centres as fractions of the chip side).
    #[arg(long)]
    pub embedder_config: Option<PathBuf>,
}

#[derive(Debug, Clone, PartialEq, clap::Args, Serialize)]
pub struct BatchArgs {
    /// A batch closes at this many requests...
    #[arg(long, default_value_t = 4)]
    pub max_batch: usize,
    /// ...or this long after its first request, whichever comes first.
    #[arg(long, default_value_t = 10)]
    pub max_wait_ms: u64,
    /// Requests waiting beyond this are refused at once (the agents back off).
    #[arg(long, default_value_t = 256)]
    pub queue: usize,
    /// ...and those of one robot beyond this (robots are served in turn, so one flooding the
    /// service cannot starve the others).
    #[arg(long = "queue-per-robot", default_value_t = 8)]
    pub queue_per_robot: usize,
    /// Worker threads, each with its own models, taking turns to gather batches (0 = one per
    /// core). Intra-op threads are split among them.
    #[arg(long, default_value_t = 0)]
    pub workers: usize,
}

impl BatchArgs {
    pub fn workers(&self) -> usize {
        match self.workers {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
    }

    #[cfg(feature = "runtime")]
    pub fn config(&self) -> crate::batcher::BatchConfig {
        use crate::batcher::BatchConfig;
        use std::time::Duration;
        BatchConfig {
            max_batch: self.max_batch.max(1),
            max_wait: Duration::from_millis(self.max_wait_ms),
            queue: self.queue.max(1),
            per_robot: self.queue_per_robot.max(1),
            workers: self.workers(),
        }
    }
}

impl ServeArgs {
    /// The face service of run `run`, connecting to `endpoint`, every other flag at its default.
    pub fn for_run(run: SwarmArgs, endpoint: &str) -> ServeArgs {
        let mut s: ServeArgs = swarm_args::defaults().expect("every serve flag has a default");
        s.run = run;
        s.zenoh.connect = vec![endpoint.to_string()];
        s
    }

    /// The command line that starts this service: `serve` and its flags.
    pub fn to_args(&self) -> anyhow::Result<Vec<String>> {
        let mut v = vec!["serve".to_string()];
        v.extend(swarm_args::to_args(self)?);
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn flags_round_trip() {
        swarm_args::round_trip::check::<super::ServeArgs>(500, 13).unwrap();
    }
}
