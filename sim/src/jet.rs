//! Vectors carried with their first two time derivatives ("jets"), so that the
//! flatness map from acceleration and yaw to orientation keeps its angular rate
//! and angular acceleration analytic rather than differenced.

use nalgebra::Vector3;

/// A vector-valued function of time at one instant: value, first and second derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet3 {
    pub v: Vector3<f64>,
    pub d: Vector3<f64>,
    pub dd: Vector3<f64>,
}

impl Jet3 {
    pub fn new(v: Vector3<f64>, d: Vector3<f64>, dd: Vector3<f64>) -> Self {
        Jet3 { v, d, dd }
    }

    /// The product rule, twice: (a x b)'' = a'' x b + 2 a' x b' + a x b''.
    pub fn cross(&self, o: &Jet3) -> Jet3 {
        Jet3 {
            v: self.v.cross(&o.v),
            d: self.d.cross(&o.v) + self.v.cross(&o.d),
            dd: self.dd.cross(&o.v) + 2.0 * self.d.cross(&o.d) + self.v.cross(&o.dd),
        }
    }

    /// x / |x| with its derivatives; `None` when |x| is (numerically) zero.
    pub fn normalize(&self) -> Option<Jet3> {
        let s2 = self.v.norm_squared();
        if s2 < 1e-24 {
            return None;
        }
        let s = s2.sqrt();
        let xd = self.v.dot(&self.d);
        let s_d = xd / s;
        let s_dd = (self.d.norm_squared() + self.v.dot(&self.dd)) / s - xd * xd / (s2 * s);
        let v = self.v / s;
        let d = self.d / s - self.v * (s_d / s2);
        let dd = self.dd / s - self.d * (2.0 * s_d / s2) - self.v * (s_dd / s2) + self.v * (2.0 * s_d * s_d / (s2 * s));
        Some(Jet3 { v, d, dd })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A test curve with known derivatives: c(t) = [cos 2t + 2, t^3, sin t].
    fn curve(t: f64) -> Jet3 {
        Jet3::new(
            Vector3::new((2.0 * t).cos() + 2.0, t * t * t, t.sin()),
            Vector3::new(-2.0 * (2.0 * t).sin(), 3.0 * t * t, t.cos()),
            Vector3::new(-4.0 * (2.0 * t).cos(), 6.0 * t, -t.sin()),
        )
    }

    fn check_derivatives(f: impl Fn(f64) -> Jet3, t: f64) {
        let h = 1e-5;
        let (a, b, c) = (f(t - h), f(t), f(t + h));
        let d_num = (c.v - a.v) / (2.0 * h);
        let dd_num = (c.d - a.d) / (2.0 * h);
        assert!((d_num - b.d).norm() < 1e-7, "first derivative {d_num} vs {}", b.d);
        assert!((dd_num - b.dd).norm() < 1e-7, "second derivative {dd_num} vs {}", b.dd);
    }

    /// A second curve: g(t) = [t, 1 - t^2, 0.5].
    fn other(t: f64) -> Jet3 {
        Jet3::new(Vector3::new(t, 1.0 - t * t, 0.5), Vector3::new(1.0, -2.0 * t, 0.0), Vector3::new(0.0, -2.0, 0.0))
    }

    #[test]
    fn normalize_and_cross_match_numeric_derivatives() {
        for &t in &[-1.3, 0.0, 0.4, 2.2] {
            check_derivatives(|t| curve(t).normalize().unwrap(), t);
            check_derivatives(|t| curve(t).cross(&other(t)), t);
            check_derivatives(|t| curve(t).cross(&other(t)).normalize().unwrap(), t);
        }
    }

    #[test]
    fn zero_vector_does_not_normalize() {
        assert!(Jet3::new(Vector3::zeros(), Vector3::x(), Vector3::zeros()).normalize().is_none());
    }
}
