//! PI^BB, paper Algorithm 1, over any parameter vector.
//!
//! Each iteration samples K perturbations `eps_k ~ N(0, sigma^2 I)` (`sigma^2` is a
//! **variance**: the sampler draws with standard deviation `sqrt(sigma^2)`), evaluates the
//! K rollouts `theta + eps_k`, and moves `theta` by the probability-weighted average
//! `sum_k P_k eps_k` with `P_k = exp(h (R_k - min R) / (max R - min R)) / sum`, `h = 1 / lambda`
//! (returns are maximised, so the best rollout gets the largest weight). The variance then
//! decays: `sigma^2 <- gamma sigma^2`. If all K returns are equal there is nothing to learn
//! from the batch and the update is zero (not NaN).
//!
//! Randomness is a pure function of `(seed, iteration)`, so an iteration can be recomputed
//! after a resume, and rollouts can run on any number of threads with identical results.

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::CoreError;

/// Settings of PI^BB. Defaults are the paper's (sections V, VI-B).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PiBbSettings {
    /// K, rollouts per iteration (paper: 8).
    pub rollouts: usize,
    /// sigma^2, the exploration variance (paper: 0.015). A variance, not a deviation.
    pub exploration_variance: f64,
    /// gamma, the decay of the variance per iteration (paper: 0.995).
    pub decay: f64,
    /// h = 1 / lambda, the temperature of the rollout weighting (10).
    pub temperature: f64,
    /// The initial policy is drawn with this many times the exploration variance (paper: 2).
    pub initial_variance_factor: f64,
}

impl Default for PiBbSettings {
    fn default() -> Self {
        PiBbSettings {
            rollouts: 8,
            exploration_variance: 0.015,
            decay: 0.995,
            temperature: 10.0,
            initial_variance_factor: 2.0,
        }
    }
}

impl PiBbSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        let bad = |field: &str, reason: String| CoreError::InvalidSetting {
            field: format!("pibb.{field}"),
            reason,
        };
        if !(2..=10_000).contains(&self.rollouts) {
            return Err(bad(
                "rollouts",
                format!("{} must be in 2..=10000", self.rollouts),
            ));
        }
        // NaN fails too. 1e308 passed and failed later as "policy theta[0]: -inf".
        if !(self.exploration_variance > 0.0 && self.exploration_variance <= MAX_VARIANCE) {
            return Err(bad(
                "exploration_variance",
                format!(
                    "{} must be in (0, {MAX_VARIANCE}] (a variance; the paper's scale is 0.01)",
                    self.exploration_variance
                ),
            ));
        }
        if !(self.decay.is_finite() && self.decay > 0.0 && self.decay <= 1.0) {
            return Err(bad("decay", format!("{} must be in (0, 1]", self.decay)));
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0 && self.temperature <= 700.0) {
            return Err(bad(
                "temperature",
                format!("{} must be in (0, 700]", self.temperature),
            ));
        }
        if !(self.initial_variance_factor >= 0.0 && self.initial_variance() <= MAX_VARIANCE) {
            return Err(bad(
                "initial_variance_factor",
                format!(
                    "{} must be >= 0 and x exploration_variance {} at most {MAX_VARIANCE}",
                    self.initial_variance_factor, self.exploration_variance
                ),
            ));
        }
        Ok(())
    }

    /// Variance of the initial policy noise.
    pub fn initial_variance(&self) -> f64 {
        self.initial_variance_factor * self.exploration_variance
    }
}

/// The largest exploration (and initial) variance of the weights: a standard deviation of
/// 10 per weight, far past any use (the output map saturates); larger ones only overflow
/// theta later.
pub const MAX_VARIANCE: f64 = 100.0;

/// Mixes a seed with a path of integers (splitmix64), for independent, reproducible
/// random streams: `derive_seed(seed, &[iteration, rollout])`.
pub fn derive_seed(seed: u64, path: &[u64]) -> u64 {
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    path.iter().fold(mix(seed), |acc, &p| mix(acc ^ mix(p)))
}

/// The state of a PI^BB run: everything needed to continue it (serialisable).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PiBb {
    pub settings: PiBbSettings,
    /// Current policy parameters.
    pub theta: Vec<f64>,
    /// Current exploration variance.
    pub variance: f64,
    /// Completed iterations.
    pub iteration: u64,
    pub seed: u64,
}

/// What one update did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    pub mean_return: f64,
    pub best_return: f64,
    pub worst_return: f64,
    /// Index of the best rollout.
    pub best_rollout: usize,
    /// The weights P_k.
    pub probabilities: Vec<f64>,
    /// Variance used for this iteration's sampling.
    pub variance: f64,
}

impl PiBb {
    pub fn new(settings: PiBbSettings, theta: Vec<f64>, seed: u64) -> Result<PiBb, CoreError> {
        settings.validate()?;
        if let Some(i) = theta.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::InvalidPolicy {
                field: format!("theta[{i}]"),
                reason: format!("{} is not finite", theta[i]),
            });
        }
        Ok(PiBb {
            variance: settings.exploration_variance,
            settings,
            theta,
            iteration: 0,
            seed,
        })
    }

    /// The K perturbations of the current iteration (deterministic in seed and iteration).
    pub fn sample(&self) -> Vec<Vec<f64>> {
        let std = self.variance.sqrt();
        let mut rng =
            ChaCha8Rng::seed_from_u64(derive_seed(self.seed, &[0x5049_4242, self.iteration]));
        (0..self.settings.rollouts)
            .map(|_| {
                (0..self.theta.len())
                    .map(|_| {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        std * z
                    })
                    .collect()
            })
            .collect()
    }

    /// The K rollout parameter vectors `theta + eps_k`.
    pub fn rollouts(&self, eps: &[Vec<f64>]) -> Vec<Vec<f64>> {
        eps.iter()
            .map(|e| self.theta.iter().zip(e).map(|(t, e)| t + e).collect())
            .collect()
    }

    /// Algorithm 1's update from the returns of the rollouts `theta + eps[k]`.
    pub fn update(&mut self, eps: &[Vec<f64>], returns: &[f64]) -> Result<UpdateStats, CoreError> {
        if eps.len() != self.settings.rollouts || returns.len() != eps.len() {
            return Err(CoreError::InvalidSetting {
                field: "returns".into(),
                reason: format!(
                    "{} perturbations and {} returns for K = {}",
                    eps.len(),
                    returns.len(),
                    self.settings.rollouts
                ),
            });
        }
        if let Some(k) = returns.iter().position(|r| !r.is_finite()) {
            return Err(CoreError::InvalidSetting {
                field: format!("returns[{k}]"),
                reason: format!("{} is not finite", returns[k]),
            });
        }
        let probabilities = weights(returns, self.settings.temperature);
        for (i, t) in self.theta.iter_mut().enumerate() {
            *t += probabilities
                .iter()
                .zip(eps)
                .map(|(p, e)| p * e[i])
                .sum::<f64>();
        }
        let (best_rollout, &best_return) = returns
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("K >= 2");
        let stats = UpdateStats {
            mean_return: returns.iter().sum::<f64>() / returns.len() as f64,
            best_return,
            worst_return: returns.iter().copied().fold(f64::INFINITY, f64::min),
            best_rollout,
            probabilities,
            variance: self.variance,
        };
        self.variance *= self.settings.decay;
        self.iteration += 1;
        Ok(stats)
    }
}

/// P_k of Algorithm 1 for maximised returns; all zero when every return is equal.
pub fn weights(returns: &[f64], temperature: f64) -> Vec<f64> {
    let max = returns.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = returns.iter().copied().fold(f64::INFINITY, f64::min);
    let range = max - min;
    // Equal returns (range 0) or none at all: nothing to learn.
    if range.is_nan() || range <= 0.0 {
        return vec![0.0; returns.len()];
    }
    let s: Vec<f64> = returns
        .iter()
        .map(|r| (temperature * (r - min) / range).exp())
        .collect();
    let sum: f64 = s.iter().sum();
    s.iter().map(|v| v / sum).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 60-dimensional concave test function with its maximum 0 at `optimum`.
    fn sphere(theta: &[f64], optimum: &[f64]) -> f64 {
        -theta
            .iter()
            .zip(optimum)
            .map(|(t, o)| (t - o).powi(2))
            .sum::<f64>()
    }

    fn optimum() -> Vec<f64> {
        (0..60).map(|i| 0.5 * ((i as f64) * 0.7).sin()).collect()
    }

    fn run_pibb(seed: u64, iterations: usize) -> (PiBb, f64) {
        let opt = optimum();
        let mut p = PiBb::new(PiBbSettings::default(), vec![0.0; 60], seed).unwrap();
        for _ in 0..iterations {
            let eps = p.sample();
            let returns: Vec<f64> = p.rollouts(&eps).iter().map(|t| sphere(t, &opt)).collect();
            p.update(&eps, &returns).unwrap();
        }
        let d = sphere(&p.theta, &opt);
        (p, d)
    }

    #[test]
    fn converges_on_a_60_dimensional_sphere() {
        // Start: squared distance 7.3. Tolerance: squared distance below 0.05 (RMS error
        // 0.03 per parameter) after 1000 iterations (8000 evaluations). Measured on seeds
        // 0-3: 0.53-0.64 after 350 iterations, 0.08-0.11 after 700, 0.018-0.028 after 1000.
        let start = sphere(&[0.0; 60], &optimum());
        let (_, end) = run_pibb(1, 1000);
        assert!(start < -7.0, "{start}");
        assert!(end > -0.05, "PI^BB reached {end} from {start}");
    }

    #[test]
    fn beats_random_search_at_equal_evaluations() {
        let opt = optimum();
        let evals = 350 * 8;
        let (_, pibb) = run_pibb(2, 350);
        // Random search: Gaussian samples around the start with the initial variance,
        // keeping the best.
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let std = (2.0f64 * 0.015).sqrt();
        let best = (0..evals)
            .map(|_| {
                let t: Vec<f64> = (0..60)
                    .map(|_| {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        std * z
                    })
                    .collect();
                sphere(&t, &opt)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(pibb > best + 1.0, "PI^BB {pibb} vs random search {best}");
    }

    #[test]
    fn same_seed_same_result_other_seed_other_result() {
        let (a, _) = run_pibb(5, 30);
        let (b, _) = run_pibb(5, 30);
        let (c, _) = run_pibb(6, 30);
        assert_eq!(a, b);
        assert_ne!(a.theta, c.theta);
    }

    #[test]
    fn equal_returns_give_a_zero_update() {
        let mut p = PiBb::new(PiBbSettings::default(), vec![0.3; 10], 0).unwrap();
        let eps = p.sample();
        let stats = p.update(&eps, &[1.5; 8]).unwrap();
        assert_eq!(p.theta, vec![0.3; 10]);
        assert_eq!(stats.probabilities, vec![0.0; 8]);
        assert!((p.variance - 0.015 * 0.995).abs() < 1e-15);
    }

    #[test]
    fn the_best_rollout_gets_the_most_weight_and_weights_sum_to_one() {
        let w = weights(&[0.0, 1.0, 0.5, -2.0], 10.0);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(w[1] > w[2] && w[2] > w[0] && w[0] > w[3]);
        // h = 10: best vs worst is e^10.
        assert!((w[1] / w[3] - 10f64.exp()).abs() / 10f64.exp() < 1e-9);
    }

    #[test]
    fn sampler_uses_the_variance_not_the_deviation() {
        let p = PiBb::new(PiBbSettings::default(), vec![0.0; 5000], 9).unwrap();
        let eps = p.sample();
        let all: Vec<f64> = eps.into_iter().flatten().collect();
        let var = all.iter().map(|e| e * e).sum::<f64>() / all.len() as f64;
        assert!((var - 0.015).abs() < 0.0005, "sample variance {var}");
    }

    #[test]
    fn bad_returns_are_refused_without_change() {
        let mut p = PiBb::new(PiBbSettings::default(), vec![0.0; 3], 0).unwrap();
        let before = p.clone();
        let eps = p.sample();
        let mut r = [0.0; 8];
        r[2] = f64::NAN;
        assert!(
            p.update(&eps, &r)
                .unwrap_err()
                .to_string()
                .contains("returns[2]")
        );
        assert!(p.update(&eps, &r[..7]).is_err());
        assert_eq!(p, before);
    }
}
