//! The enrolled people: descriptors per person, and nearest-neighbour matching with a threshold
//! for "unknown".

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum MatchMode {
    /// Distance to the nearest enrolled image of each person.
    Nearest,
    /// Distance to each person's mean descriptor.
    Mean,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Person {
    pub name: String,
    pub descriptors: Vec<Vec<f32>>,
    pub mean: Vec<f32>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Gallery {
    pub people: Vec<Person>,
    pub threshold: f32,
    pub mode: MatchMode,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Match {
    /// None when even the nearest person is beyond the threshold.
    pub person: Option<String>,
    /// Distance to the nearest person (whether or not accepted).
    pub distance: f32,
    pub nearest: Option<String>,
}

impl Gallery {
    pub fn new(threshold: f32, mode: MatchMode) -> Gallery {
        Gallery {
            people: Vec::new(),
            threshold,
            mode,
        }
    }

    pub fn enrol(&mut self, name: &str, descriptor: Vec<f32>) {
        let idx = match self.people.iter().position(|p| p.name == name) {
            Some(i) => i,
            None => {
                self.people.push(Person {
                    name: name.to_string(),
                    descriptors: Vec::new(),
                    mean: Vec::new(),
                });
                self.people.len() - 1
            }
        };
        let p = &mut self.people[idx];
        p.descriptors.push(descriptor);
        let dim = p.descriptors[0].len();
        let n = p.descriptors.len() as f32;
        p.mean = (0..dim)
            .map(|k| p.descriptors.iter().map(|d| d[k]).sum::<f32>() / n)
            .collect();
    }

    pub fn names(&self) -> Vec<String> {
        self.people.iter().map(|p| p.name.clone()).collect()
    }

    /// How far the runner-up is behind the person named for `descriptor` (infinite when
    /// nobody is named: then only the threshold decides).
    pub fn runner_up_gap(&self, descriptor: &[f32]) -> f32 {
        let mut d: Vec<f32> = self
            .people
            .iter()
            .map(|p| self.distance_to(p, descriptor))
            .collect();
        d.sort_by(f32::total_cmp);
        match d.as_slice() {
            [d1, d2, ..] if *d1 <= self.threshold => d2 - d1,
            _ => f32::INFINITY,
        }
    }

    fn distance_to(&self, p: &Person, descriptor: &[f32]) -> f32 {
        match self.mode {
            MatchMode::Mean => distance(&p.mean, descriptor),
            MatchMode::Nearest => p
                .descriptors
                .iter()
                .map(|e| distance(e, descriptor))
                .fold(f32::INFINITY, f32::min),
        }
    }

    pub fn identify(&self, descriptor: &[f32]) -> Match {
        let mut best: Option<(f32, &str)> = None;
        for p in &self.people {
            let d = self.distance_to(p, descriptor);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, &p.name));
            }
        }
        match best {
            Some((d, name)) => Match {
                person: (d <= self.threshold).then(|| name.to_string()),
                distance: d,
                nearest: Some(name.to_string()),
            },
            None => Match {
                person: None,
                distance: f32::INFINITY,
                nearest: None,
            },
        }
    }
}

pub fn distance(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f32>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_within_threshold_else_unknown() {
        let mut g = Gallery::new(0.5, MatchMode::Nearest);
        g.enrol("a", vec![0.0, 0.0]);
        g.enrol("a", vec![0.0, 1.0]);
        g.enrol("b", vec![3.0, 0.0]);
        assert_eq!(g.identify(&[0.1, 0.9]).person.as_deref(), Some("a"));
        assert_eq!(g.identify(&[2.8, 0.1]).person.as_deref(), Some("b"));
        let far = g.identify(&[10.0, 10.0]);
        assert_eq!(far.person, None);
        assert_eq!(far.nearest.as_deref(), Some("b"));
        let mut m = g.clone();
        m.mode = MatchMode::Mean;
        // The mean of "a" is (0, 0.5): (0, 1.0) is 0.5 away, still accepted.
        assert_eq!(m.identify(&[0.0, 1.0]).person.as_deref(), Some("a"));
    }

    #[test]
    fn the_runner_up_gap_counts_only_when_someone_is_named() {
        let mut g = Gallery::new(0.5, MatchMode::Nearest);
        g.enrol("a", vec![0.0, 0.0]);
        g.enrol("b", vec![1.0, 0.0]);
        assert!((g.runner_up_gap(&[0.4, 0.0]) - 0.2).abs() < 1e-6);
        // Between them, both 0.5 away: a tie.
        assert!(g.runner_up_gap(&[0.5, 0.0]) < 1e-6);
        // Nobody named.
        assert_eq!(g.runner_up_gap(&[0.5, 2.0]), f32::INFINITY);
        assert_eq!(
            Gallery::new(0.5, MatchMode::Mean).runner_up_gap(&[0.0]),
            f32::INFINITY
        );
    }
}
