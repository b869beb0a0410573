//! The chi-squared distribution: CDF and quantiles, for gating and consistency tests.
//!
//! The regularised lower incomplete gamma function is evaluated by its series
//! for x < a + 1 and by its continued fraction otherwise (Numerical Recipes,
//! 3rd ed., section 6.2), both to double precision; quantiles invert the CDF by
//! bisection on a bracket followed by Newton steps.

use std::cell::RefCell;
use std::collections::HashMap;

fn ln_gamma(x: f64) -> f64 {
    // Lanczos approximation, g = 7, n = 9 (accurate to ~1e-15 for x > 0).
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised lower incomplete gamma P(a, x).
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        let mut ap = a;
        let mut sum = 1.0 / a;
        let mut del = sum;
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum.ln() - x + a * x.ln() - gln).exp().min(1.0)
    } else {
        // Lentz's method for the continued fraction of Q(a, x).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - gln).exp() * h
    }
}

/// P(X <= x) for X ~ chi-squared with `dof` degrees of freedom.
pub fn cdf(x: f64, dof: usize) -> f64 {
    gamma_p(dof as f64 / 2.0, x / 2.0)
}

/// The x with P(X <= x) = p, for 0 < p < 1 (0 and infinity at the ends).
pub fn quantile(p: f64, dof: usize) -> f64 {
    if p.is_nan() || p <= 0.0 || dof == 0 {
        return 0.0;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let k = dof as f64;
    let (mut lo, mut hi) = (0.0, k.max(1.0));
    while cdf(hi, dof) < p {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid, dof) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-13 * hi.max(1.0) {
            break;
        }
    }
    0.5 * (lo + hi)
}

thread_local! {
    static CACHE: RefCell<HashMap<(u64, usize), f64>> = RefCell::new(HashMap::new());
}

/// [`quantile`], memoised per thread: gating asks for the same few values at every update.
pub fn quantile_cached(p: f64, dof: usize) -> f64 {
    CACHE.with(|c| *c.borrow_mut().entry((p.to_bits(), dof)).or_insert_with(|| quantile(p, dof)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_tables() {
        // Reference values from standard chi-squared tables (e.g. scipy.stats.chi2.ppf).
        let cases = [
            (0.95, 1, 3.841_458_820_694_124),
            (0.95, 3, 7.814_727_903_251_178),
            (0.99, 2, 9.210_340_371_976_184),
            (0.025, 3, 0.215_795_282_623_967_6),
            (0.975, 3, 9.348_403_604_496_145),
            (0.99, 100, 135.806_723_4),
            (0.5, 1, 0.454_936_423_119_572_8),
        ];
        for (p, k, want) in cases {
            let got = quantile(p, k);
            assert!((got - want).abs() < 1e-7 * want.max(1.0), "p={p} k={k}: {got} vs {want}");
        }
    }

    #[test]
    fn cdf_is_inverse_of_quantile() {
        for k in [1, 2, 5, 21, 300] {
            for p in [0.001, 0.05, 0.5, 0.95, 0.9999] {
                assert!((cdf(quantile(p, k), k) - p).abs() < 1e-10);
            }
        }
    }
}
