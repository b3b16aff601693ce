#![doc = include_str!("../README.md")]

/// The `q`-quantile of `values`: the sample at index `round((n - 1) q)` of the sorted
/// values, `q` clamped to 0..=1; NaN when there are none.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    quantile_of_sorted(&sorted, q)
}

/// [`quantile`] of values already sorted ascending (several quantiles of one sort).
pub fn quantile_of_sorted(sorted: &[f64], q: f64) -> f64 {
    let Some(last) = sorted.len().checked_sub(1) else {
        return f64::NAN;
    };
    let q = if q.is_nan() { 0.5 } else { q.clamp(0.0, 1.0) };
    sorted[((last as f64 * q).round() as usize).min(last)]
}

/// The median of `values` ([`quantile`] 0.5: the upper median for an even count); NaN
/// when there are none.
pub fn median(values: &[f64]) -> f64 {
    quantile(values, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_of_an_even_count_is_the_upper_middle_sample() {
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 3.0);
        assert_eq!(median(&[2.0]), 2.0);
    }

    #[test]
    fn quantiles_are_measured_samples_at_the_rounded_rank() {
        let v: Vec<f64> = (1..=101).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.99), 100.0);
        assert_eq!(quantile(&v, 0.9), 91.0);
        assert_eq!(quantile(&v, 1.0), 101.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
    }

    #[test]
    fn out_of_range_q_is_clamped_and_no_values_give_nan() {
        let v = [3.0, 1.0, 2.0];
        assert_eq!(quantile(&v, 7.0), 3.0);
        assert_eq!(quantile(&v, -1.0), 1.0);
        assert_eq!(quantile(&v, f64::NAN), 2.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn nan_samples_sort_last() {
        assert_eq!(quantile(&[f64::NAN, 1.0, 2.0], 0.0), 1.0);
        assert!(quantile(&[f64::NAN, 1.0, 2.0], 1.0).is_nan());
    }
}
