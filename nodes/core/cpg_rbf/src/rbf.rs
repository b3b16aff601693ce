//! The RBF layer, paper eq. (3)-(4): H two-dimensional Gaussian kernels on the CPG outputs.
//!
//! Centres are the converged CPG outputs at H equally spaced times over one period,
//! measured from the CPG itself (never hard-coded). Eq. (4) spaces them by `T / (H - 1)`
//! from `t = 0` to `t = T`, which puts the first and the last kernel on the same point of
//! the closed cycle (two identical kernels, two redundant weights). We space them by
//! `T / H` instead: `mu_h = o((h - 1) T / H)`, H distinct kernels equally spaced in phase.

use crate::cpg::LimitCycle;

/// H Gaussian kernels with a common variance sigma^2.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfLayer {
    centres: Vec<[f64; 2]>,
    /// 1 / sigma^2.
    inv_variance: f64,
    /// Times of the centres after the cycle's phase-0 crossing, updates.
    centre_times_updates: Vec<f64>,
}

impl RbfLayer {
    /// Kernels centred on `kernels` equally spaced points of one period of `cycle`.
    pub fn from_cycle(cycle: &LimitCycle, kernels: usize, variance: f64) -> RbfLayer {
        let centre_times_updates: Vec<f64> = (0..kernels)
            .map(|h| h as f64 * cycle.period_updates / kernels as f64)
            .collect();
        RbfLayer {
            centres: centre_times_updates.iter().map(|&t| cycle.at(t)).collect(),
            inv_variance: 1.0 / variance,
            centre_times_updates,
        }
    }

    pub fn len(&self) -> usize {
        self.centres.len()
    }

    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    pub fn centres(&self) -> &[[f64; 2]] {
        &self.centres
    }

    /// Time of each centre after the cycle's phase-0 crossing, updates.
    pub fn centre_times_updates(&self) -> &[f64] {
        &self.centre_times_updates
    }

    /// Eq. (3): the response of every kernel to the CPG outputs `o`, written to `out`.
    pub fn activate(&self, o: [f64; 2], out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.centres.len());
        for (r, mu) in out.iter_mut().zip(&self.centres) {
            let d2 = (o[0] - mu[0]).powi(2) + (o[1] - mu[1]).powi(2);
            *r = (-d2 * self.inv_variance).exp();
        }
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::cpg::{So2Cpg, output_phase_rad};

    fn paper_layer() -> (LimitCycle, RbfLayer) {
        let cycle = LimitCycle::measure(1.01, 0.01 * PI);
        let layer = RbfLayer::from_cycle(&cycle, 20, 0.04);
        (cycle, layer)
    }

    #[test]
    fn centres_are_equally_spaced_in_phase_on_the_cycle() {
        let (cycle, layer) = paper_layer();
        assert_eq!(layer.len(), 20);
        // Equally spaced in time over one period ...
        for (h, t) in layer.centre_times_updates().iter().enumerate() {
            assert!((t - h as f64 * cycle.period_updates / 20.0).abs() < 1e-9);
        }
        // ... which is equally spaced in angle up to the tanh's small non-uniformity of
        // the angular speed along the cycle.
        let phases: Vec<f64> = layer
            .centres()
            .iter()
            .map(|&c| output_phase_rad(c))
            .collect();
        for (h, phase) in phases.iter().enumerate() {
            let expected = 2.0 * PI * h as f64 / 20.0;
            let d = (phase - expected + PI).rem_euclid(2.0 * PI) - PI;
            assert!(d.abs() < 0.08, "kernel {h}: phase {phase} vs {expected}");
            let r = (layer.centres()[h][0].powi(2) + layer.centres()[h][1].powi(2)).sqrt();
            assert!(
                (r - cycle.amplitude).abs() < 0.01,
                "kernel {h} off the cycle: radius {r}"
            );
        }
    }

    #[test]
    fn each_kernel_peaks_at_its_centre_time() {
        let (cycle, layer) = paper_layer();
        let mut cpg = So2Cpg::new(1.01, 0.01 * PI);
        cpg.run(LimitCycle::PRERUN_UPDATES);
        // Advance to just after a phase-0 crossing; time is then counted from there.
        let mut prev = cpg.outputs();
        let start = loop {
            let o = cpg.step();
            if prev[1] > 0.0 && o[1] <= 0.0 && o[0] > 0.0 {
                break prev[1] / (prev[1] - o[1]) - 1.0; // crossing time relative to now
            }
            prev = o;
        };
        let n = cycle.period_updates.ceil() as usize + 1;
        let mut act = vec![0.0; 20];
        let mut peak_time = vec![(f64::MIN, 0.0); 20];
        for i in 0..n {
            let o = if i == 0 { cpg.outputs() } else { cpg.step() };
            layer.activate(o, &mut act);
            for (h, &a) in act.iter().enumerate() {
                if a > peak_time[h].0 {
                    peak_time[h] = (a, i as f64 - start);
                }
            }
        }
        for (h, &(peak, t)) in peak_time.iter().enumerate() {
            let expected = layer.centre_times_updates()[h];
            let d = (t - expected + cycle.period_updates / 2.0).rem_euclid(cycle.period_updates)
                - cycle.period_updates / 2.0;
            assert!(
                d.abs() <= 1.0,
                "kernel {h} peaks at {t}, centre time {expected}"
            );
            assert!(peak > 0.99, "kernel {h} peak {peak}");
        }
    }
}
