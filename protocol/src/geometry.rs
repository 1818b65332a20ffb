//! Planar geometry for floor plans, collisions and ray casting.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

pub type P2 = Point2<f64>;

/// A wall or door segment from `a` to `b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub a: P2,
    pub b: P2,
}

impl Segment {
    pub fn new(a: P2, b: P2) -> Self {
        Segment { a, b }
    }

    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }

    /// Distance from `p` to the closest point of the segment.
    #[inline] // hot in the world's step and sensing, another crate
    pub fn distance_to(&self, p: &P2) -> f64 {
        let ab = self.b - self.a;
        let len2 = ab.norm_squared();
        if len2 == 0.0 {
            return (p - self.a).norm();
        }
        let t = ((p - self.a).dot(&ab) / len2).clamp(0.0, 1.0);
        (p - (self.a + ab * t)).norm()
    }

    /// Distance along the ray `origin + s * dir` (`dir` a unit vector) at which it hits the
    /// segment, if it does.
    pub fn ray_hit(&self, origin: &P2, dir: &Vector2<f64>) -> Option<f64> {
        let e = self.b - self.a;
        let denom = cross(dir, &e);
        if denom.abs() < 1e-12 {
            return None; // parallel: a grazing ray does not "see" a zero-thickness wall
        }
        let w = self.a - origin;
        let s = cross(&w, &e) / denom;
        let u = cross(&w, dir) / denom;
        (s >= 0.0 && (0.0..=1.0).contains(&u)).then_some(s)
    }

    pub fn midpoint(&self) -> P2 {
        Point2::from((self.a.coords + self.b.coords) * 0.5)
    }
}

fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Distance along a ray (unit `dir`) to a circle, if it hits it from outside.
#[inline] // hot in the world's step and sensing, another crate
pub fn ray_circle_hit(origin: &P2, dir: &Vector2<f64>, centre: &P2, radius: f64) -> Option<f64> {
    let oc = origin - centre;
    let b = oc.dot(dir);
    let c = oc.norm_squared() - radius * radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let s = -b - disc.sqrt();
    (s >= 0.0).then_some(s)
}

/// Even-odd point-in-polygon test. Points exactly on an edge may fall either way.
pub fn point_in_polygon(p: &P2, poly: &[P2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Distance from `p` to the boundary of `poly` (0 inside is not implied: callers check inside first).
pub fn distance_to_polygon_boundary(p: &P2, poly: &[P2]) -> f64 {
    polygon_edges(poly)
        .map(|e| e.distance_to(p))
        .fold(f64::INFINITY, f64::min)
}

/// Closed polygon edges, last vertex back to the first.
pub fn polygon_edges(poly: &[P2]) -> impl Iterator<Item = Segment> + '_ {
    (0..poly.len()).map(move |i| Segment::new(poly[i], poly[(i + 1) % poly.len()]))
}

/// Shoelace area (absolute).
pub fn polygon_area(poly: &[P2]) -> f64 {
    polygon_edges(poly)
        .map(|e| e.a.x * e.b.y - e.b.x * e.a.y)
        .sum::<f64>()
        .abs()
        * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> P2 {
        Point2::new(x, y)
    }

    #[test]
    fn segment_distance_and_ray() {
        let s = Segment::new(p(0.0, 0.0), p(2.0, 0.0));
        assert!((s.distance_to(&p(1.0, 1.0)) - 1.0).abs() < 1e-12);
        assert!((s.distance_to(&p(3.0, 0.0)) - 1.0).abs() < 1e-12);
        let hit = s.ray_hit(&p(1.0, 2.0), &Vector2::new(0.0, -1.0)).unwrap();
        assert!((hit - 2.0).abs() < 1e-12);
        assert!(s.ray_hit(&p(1.0, 2.0), &Vector2::new(0.0, 1.0)).is_none());
        assert!(s.ray_hit(&p(3.0, 2.0), &Vector2::new(0.0, -1.0)).is_none());
    }

    #[test]
    fn circle_and_polygon() {
        let d = ray_circle_hit(&p(0.0, 0.0), &Vector2::new(1.0, 0.0), &p(5.0, 0.0), 1.0).unwrap();
        assert!((d - 4.0).abs() < 1e-12);
        let sq = [p(0.0, 0.0), p(2.0, 0.0), p(2.0, 2.0), p(0.0, 2.0)];
        assert!(point_in_polygon(&p(1.0, 1.0), &sq));
        assert!(!point_in_polygon(&p(3.0, 1.0), &sq));
        assert!((polygon_area(&sq) - 4.0).abs() < 1e-12);
        assert!((distance_to_polygon_boundary(&p(1.0, 0.5), &sq) - 0.5).abs() < 1e-12);
    }
}
