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

/// [`lp_pow`] if it is at most `bound`, else `None`, summing the same terms
/// in the same order (so the value, when given, is the same bits) and
/// stopping once the partial sum exceeds `bound`: every term is
/// non-negative, so the sum can only grow.
#[inline]
pub(crate) fn lp_pow_within(a: &[f64], b: &[f64], p: f64, bound: f64) -> Option<f64> {
    lp_pow_or_over(a, b, p, bound).ok()
}

/// [`lp_pow_within`], giving when it stops the partial sum that passed
/// `bound` (`Err`): a lower bound of the whole sum, as every term is
/// non-negative.
#[inline]
pub(crate) fn lp_pow_or_over(a: &[f64], b: &[f64], p: f64, bound: f64) -> Result<f64, f64> {
    /// Terms summed between two looks at the bound.
    const STRETCH: usize = 8;
    let term = |x: f64, y: f64| {
        let d = (x - y).abs();
        if p == 1.0 {
            d
        } else if p == 2.0 {
            d * d
        } else {
            d.powf(p)
        }
    };
    let mut sum = 0.0;
    for (a, b) in a.chunks(STRETCH).zip(b.chunks(STRETCH)) {
        for (&x, &y) in a.iter().zip(b) {
            sum += term(x, y);
        }
        if sum > bound {
            return Err(sum);
        }
    }
    Ok(sum)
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
