//! Sample statistics of a metric over the seeds of a group: mean, sample standard deviation
//! and the half-width of the 95 % confidence interval of the mean, t₀.₉₇₅(n − 1) s / √n
//! (Student's t; the seeds are independent draws of the imperfection).

/// Statistics of the finite values of a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Number of finite values.
    pub n: usize,
    /// Mean (None without values).
    pub mean: Option<f64>,
    /// Sample standard deviation, n − 1 in the denominator (None below 2 values).
    pub std: Option<f64>,
    /// Half-width of the 95 % confidence interval of the mean (None below 2 values).
    pub ci95: Option<f64>,
}

/// t₀.₉₇₅ for 1 … 30 degrees of freedom (two-sided 95 %).
const T975: [f64; 30] = [
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157, 2.228139, 2.200985,
    2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922, 2.093024, 2.085963, 2.079614, 2.073873,
    2.068658, 2.063899, 2.059539, 2.055529, 2.051831, 2.048407, 2.045230, 2.042272,
];

/// The 0.975 quantile of Student's t with `dof` ≥ 1 degrees of freedom: tabulated to 30, then
/// the Cornish–Fisher expansion about the normal quantile (error below 1e-6 there).
pub fn student_t_975(dof: usize) -> f64 {
    if dof == 0 {
        return f64::INFINITY;
    }
    if dof <= T975.len() {
        return T975[dof - 1];
    }
    cornish_fisher_975(dof as f64)
}

/// t₀.₉₇₅(v) from the first three terms of the Cornish–Fisher expansion in 1/v.
fn cornish_fisher_975(v: f64) -> f64 {
    let z: f64 = 1.959963984540054;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * v)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v * v * v)
}

/// Statistics of the finite values among `values`.
pub fn sample(values: impl IntoIterator<Item = f64>) -> Sample {
    let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n == 0 {
        return Sample { n, mean: None, std: None, ci95: None };
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return Sample { n, mean: Some(mean), std: None, ci95: None };
    }
    let std = (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt();
    Sample { n, mean: Some(mean), std: Some(std), ci95: Some(student_t_975(n - 1) * std / (n as f64).sqrt()) }
}

/// The median of the finite values (the mean of the middle two for an even count); None for
/// none.
pub fn median(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_expansion_continues_the_table() {
        // t₀.₉₇₅(30) = 2.042272 (tables); the expansion at 30 must agree to 1e-5, and approach
        // the normal quantile.
        let e = cornish_fisher_975(30.0);
        assert!((e - 2.042272).abs() < 1e-5, "{e}");
        // t₀.₉₇₅(40) = 2.021075, t₀.₉₇₅(120) = 1.979930 (tables).
        assert!((student_t_975(40) - 2.021075).abs() < 2e-6, "{}", student_t_975(40));
        assert!((student_t_975(120) - 1.979930).abs() < 2e-6);
    }

    #[test]
    fn a_sample_gives_its_mean_spread_and_interval() {
        // 1, 2, 3, 4: mean 2.5, s = √(5/3), CI = t(3) s / 2.
        let s = sample([1.0, 2.0, f64::NAN, 3.0, 4.0]);
        assert_eq!(s.n, 4);
        assert_eq!(s.mean, Some(2.5));
        let sd = (5.0f64 / 3.0).sqrt();
        assert!((s.std.unwrap() - sd).abs() < 1e-15);
        assert!((s.ci95.unwrap() - 3.182446 * sd / 2.0).abs() < 1e-12);
        assert_eq!(sample([7.0]).ci95, None);
        assert_eq!(sample([]).mean, None);
    }

    #[test]
    fn the_median_is_the_middle_finite_value() {
        assert_eq!(median([3.0, f64::NAN, 1.0, 2.0]), Some(2.0));
        assert_eq!(median([4.0, 1.0, f64::INFINITY, 3.0, 2.0]), Some(2.5));
        assert_eq!(median([f64::NAN]), None);
    }
}
