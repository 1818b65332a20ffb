//! Differential-drive (unicycle) kinematics with collisions against walls and other robots.

use protocol::{Pose, Velocity};

/// Limit a command to what the motors can do; non-finite commands are a stop.
pub fn clamp_velocity(v: Velocity, max_linear: f64, max_angular: f64) -> Velocity {
    if !v.is_finite() {
        return Velocity::STOP;
    }
    Velocity {
        linear: v.linear.clamp(-max_linear, max_linear),
        angular: v.angular.clamp(-max_angular, max_angular),
    }
}

/// Integrate one step of `dt` seconds with the midpoint heading.
pub fn integrate(pose: &Pose, v: Velocity, dt: f64) -> Pose {
    let mid = pose.theta + 0.5 * v.angular * dt;
    Pose {
        x: pose.x + v.linear * dt * mid.cos(),
        y: pose.y + v.linear * dt * mid.sin(),
        theta: wrap_angle(pose.theta + v.angular * dt),
    }
}

/// Angle in (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    if a > -std::f64::consts::PI && a <= std::f64::consts::PI {
        return a; // what the remainder below would give, without libm's fmod
    }
    let mut a = a % std::f64::consts::TAU;
    if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    } else if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn straight_and_turning() {
        let p = integrate(
            &Pose::new(0.0, 0.0, 0.0),
            Velocity {
                linear: 1.0,
                angular: 0.0,
            },
            0.5,
        );
        assert!((p.x - 0.5).abs() < 1e-12 && p.y.abs() < 1e-12);
        let p = integrate(
            &Pose::new(0.0, 0.0, 0.0),
            Velocity {
                linear: 0.0,
                angular: PI,
            },
            1.0,
        );
        assert!((p.theta.abs() - PI).abs() < 1e-12);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn clamps_and_stops_on_nan() {
        let v = clamp_velocity(
            Velocity {
                linear: 5.0,
                angular: -9.0,
            },
            0.2,
            1.0,
        );
        assert_eq!(
            v,
            Velocity {
                linear: 0.2,
                angular: -1.0
            }
        );
        let v = clamp_velocity(
            Velocity {
                linear: f64::NAN,
                angular: 0.0,
            },
            0.2,
            1.0,
        );
        assert_eq!(v, Velocity::STOP);
    }
}
