//! The L_p trajectory distances of thesis eq. 3.1.

/// `sum_i |a_i - b_i|^p` (the L_p distance raised to `p`: same order).
#[inline]
pub(crate) fn lp_pow(a: &[f64], b: &[f64], p: f64) -> f64 {
    if p == 1.0 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
    } else if p == 2.0 {
        a.iter()
            .zip(b)
            .map(|(x, y)| {
                let d = x - y;
                d * d
            })
            .sum()
    } else {
        a.iter().zip(b).map(|(x, y)| (x - y).abs().powf(p)).sum()
    }
}

/// The L_p distance itself.
#[inline]
pub(crate) fn lp_dist(a: &[f64], b: &[f64], p: f64) -> f64 {
    let s = lp_pow(a, b, p);
    if p == 1.0 {
        s
    } else if p == 2.0 {
        s.sqrt()
    } else {
        s.powf(1.0 / p)
    }
}
