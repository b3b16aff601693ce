//! The SO(2) oscillator CPG, paper eq. (1)-(2).
//!
//! Two tanh neurons with the weight matrix `alpha [[cos phi, sin phi], [-sin phi, cos phi]]`.
//! Each update rotates the output vector by about `-phi` (clockwise in the (o0, o1) plane),
//! so `o1` leads `o0` by a quarter period. We define the CPG phase as
//! `psi = atan2(-o1, o0)`, which grows from 0 to 2 pi over one period.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::error::CoreError;
use crate::output::OutputMap;

/// Start state of the authors' implementation.
pub const START_STATE: [f64; 2] = [0.2012, 0.0];

/// Settings of the CPG-RBF network. Defaults are the paper's (section III).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSettings {
    /// Amplitude / nonlinearity of the SO(2) oscillator (paper: 1.01).
    pub alpha: f64,
    /// Frequency parameter phi (rad per update; paper: 0.01 pi, about 0.30 Hz at 60 Hz).
    pub phi_rad: f64,
    /// CPG update (control) rate, Hz.
    pub rate_hz: f64,
    /// H, the number of RBF kernels (paper: 20).
    pub rbf_kernels: usize,
    /// sigma^2 of the kernels (paper: 0.04).
    pub rbf_variance: f64,
    /// How motor-neuron outputs become joint targets (missing: the paper's clamp).
    #[serde(default)]
    pub output: OutputMap,
}

impl Default for NetworkSettings {
    fn default() -> Self {
        NetworkSettings {
            alpha: 1.01,
            phi_rad: 0.01 * PI,
            rate_hz: 60.0,
            rbf_kernels: 20,
            rbf_variance: 0.04,
            output: OutputMap::Clamp,
        }
    }
}

impl NetworkSettings {
    /// Range of H accepted.
    pub const KERNELS_RANGE: std::ops::RangeInclusive<usize> = 2..=200;
    /// Range of sigma^2 accepted.
    pub const VARIANCE_RANGE: std::ops::RangeInclusive<f64> = 1e-4..=10.0;

    /// Checks every field; the error names the field (prefixed by `network.`).
    pub fn validate(&self) -> Result<(), CoreError> {
        let bad = |field: &str, reason: String| CoreError::InvalidSetting {
            field: format!("network.{field}"),
            reason,
        };
        if !(self.alpha.is_finite() && self.alpha > 1.0 && self.alpha <= 2.0) {
            return Err(bad(
                "alpha",
                format!(
                    "{} must be in (1, 2]: at or below 1 the CPG does not oscillate",
                    self.alpha
                ),
            ));
        }
        if !(self.phi_rad.is_finite() && self.phi_rad > 0.0 && self.phi_rad < PI) {
            return Err(bad(
                "phi_rad",
                format!("{} must be in (0, pi)", self.phi_rad),
            ));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 10_000.0) {
            return Err(bad(
                "rate_hz",
                format!("{} must be in (0, 10000]", self.rate_hz),
            ));
        }
        if !Self::KERNELS_RANGE.contains(&self.rbf_kernels) {
            return Err(bad(
                "rbf_kernels",
                format!("{} must be in {:?}", self.rbf_kernels, Self::KERNELS_RANGE),
            ));
        }
        if !(self.rbf_variance.is_finite() && Self::VARIANCE_RANGE.contains(&self.rbf_variance)) {
            return Err(bad(
                "rbf_variance",
                format!(
                    "{} must be in {:?}",
                    self.rbf_variance,
                    Self::VARIANCE_RANGE
                ),
            ));
        }
        self.output.validate()
    }
}

/// The SO(2) oscillator.
#[derive(Debug, Clone, PartialEq)]
pub struct So2Cpg {
    alpha: f64,
    phi_rad: f64,
    /// alpha cos phi, alpha sin phi.
    w_cos: f64,
    w_sin: f64,
    outputs: [f64; 2],
}

impl So2Cpg {
    /// A CPG at [`START_STATE`].
    pub fn new(alpha: f64, phi_rad: f64) -> Self {
        let mut cpg = So2Cpg {
            alpha,
            phi_rad,
            w_cos: 0.0,
            w_sin: 0.0,
            outputs: START_STATE,
        };
        cpg.set_phi(phi_rad);
        cpg
    }

    pub fn from_settings(s: &NetworkSettings) -> Self {
        So2Cpg::new(s.alpha, s.phi_rad)
    }

    /// One update of eq. (1); returns the new outputs (o0, o1).
    pub fn step(&mut self) -> [f64; 2] {
        let [o0, o1] = self.outputs;
        self.outputs = [
            (self.w_cos * o0 + self.w_sin * o1).tanh(),
            (-self.w_sin * o0 + self.w_cos * o1).tanh(),
        ];
        self.outputs
    }

    /// Runs `updates` updates (pre-run to the limit cycle).
    pub fn run(&mut self, updates: usize) {
        for _ in 0..updates {
            self.step();
        }
    }

    pub fn outputs(&self) -> [f64; 2] {
        self.outputs
    }

    pub fn set_outputs(&mut self, outputs: [f64; 2]) {
        self.outputs = outputs;
    }

    /// Phase psi = atan2(-o1, o0) in [0, 2 pi).
    pub fn phase_rad(&self) -> f64 {
        output_phase_rad(self.outputs)
    }

    pub fn phi_rad(&self) -> f64 {
        self.phi_rad
    }

    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Changes the frequency parameter. Only the weights change: the outputs carry on from
    /// where they are, so there is no jump (frequency modulation).
    pub fn set_phi(&mut self, phi_rad: f64) {
        self.phi_rad = phi_rad;
        self.w_cos = self.alpha * phi_rad.cos();
        self.w_sin = self.alpha * phi_rad.sin();
    }
}

/// Phase of a CPG output vector, atan2(-o1, o0) in [0, 2 pi).
pub fn output_phase_rad(o: [f64; 2]) -> f64 {
    (-o[1]).atan2(o[0]).rem_euclid(2.0 * PI)
}

/// One period of the converged limit cycle, sampled at every update, starting at phase 0.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycle {
    /// Period in updates (fractional).
    pub period_updates: f64,
    /// Peak |o0| on the cycle.
    pub amplitude: f64,
    /// Outputs at times 0, 1, 2, ... updates after the phase-0 crossing (at least
    /// `ceil(period) + 1` samples), with `start_fraction` the sub-update time of the crossing.
    samples: Vec<[f64; 2]>,
    start_fraction: f64,
}

impl LimitCycle {
    /// Updates spent reaching the limit cycle from [`START_STATE`] before measuring.
    pub const PRERUN_UPDATES: usize = 2000;
    /// Periods averaged for the period estimate.
    pub const MEASURED_PERIODS: usize = 8;

    /// Measures the converged cycle of a CPG with these settings.
    pub fn measure(alpha: f64, phi_rad: f64) -> LimitCycle {
        let mut cpg = So2Cpg::new(alpha, phi_rad);
        cpg.run(Self::PRERUN_UPDATES);
        // Phase-0 crossings: psi = atan2(-o1, o0) wraps from 2 pi to 0 where o0 > 0 and
        // o1 crosses zero downwards.
        let mut crossings: Vec<f64> = Vec::new();
        let mut samples: Vec<[f64; 2]> = Vec::new();
        let mut prev = cpg.outputs();
        let mut t = 0usize;
        let max_updates = (Self::MEASURED_PERIODS as f64 + 2.0) * (4.0 * PI / phi_rad);
        while crossings.len() <= Self::MEASURED_PERIODS && (t as f64) < max_updates {
            let o = cpg.step();
            t += 1;
            if prev[1] > 0.0 && o[1] <= 0.0 && o[0] > 0.0 {
                let frac = prev[1] / (prev[1] - o[1]); // of the step from t-1 to t
                crossings.push((t - 1) as f64 + frac);
                if crossings.len() == 1 {
                    samples.push(prev);
                }
            }
            if !crossings.is_empty() {
                samples.push(o);
            }
            prev = o;
        }
        let n = crossings.len();
        let period_updates = (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
        let start_fraction = crossings[0] - crossings[0].floor();
        // `samples[0]` is the output at floor(crossing); keep ceil(period) + 2 samples.
        samples.truncate(period_updates.ceil() as usize + 3);
        let amplitude = samples.iter().map(|o| o[0].abs()).fold(0.0, f64::max);
        LimitCycle {
            period_updates,
            amplitude,
            samples,
            start_fraction,
        }
    }

    /// Outputs at `time_updates` after the phase-0 crossing (linear interpolation),
    /// `0 <= time_updates <= period_updates`.
    pub fn at(&self, time_updates: f64) -> [f64; 2] {
        let t = time_updates + self.start_fraction;
        let i = (t.floor() as usize).min(self.samples.len() - 2);
        let f = t - i as f64;
        let (a, b) = (self.samples[i], self.samples[i + 1]);
        [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
    }

    /// Frequency (Hz) at an update rate.
    pub fn frequency_hz(&self, rate_hz: f64) -> f64 {
        rate_hz / self.period_updates
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_period_is_202_updates_and_030_hz() {
        let c = LimitCycle::measure(1.01, 0.01 * PI);
        assert!(
            (c.period_updates - 202.0).abs() / 202.0 < 0.01,
            "period {} updates, paper ~202",
            c.period_updates
        );
        assert!(
            c.period_updates > 200.0,
            "tanh makes it longer than 2 pi / phi = 200"
        );
        let f = c.frequency_hz(60.0);
        assert!((f - 0.30).abs() < 0.005, "frequency {f} Hz, paper ~0.30 Hz");
    }

    #[test]
    fn paper_amplitude_is_about_0198_and_stable_over_10000_updates() {
        let mut cpg = So2Cpg::new(1.01, 0.01 * PI);
        cpg.run(LimitCycle::PRERUN_UPDATES);
        let window_peak =
            |cpg: &mut So2Cpg| (0..400).map(|_| cpg.step()[0].abs()).fold(0.0, f64::max);
        let first = window_peak(&mut cpg);
        assert!(
            (first - 0.198).abs() < 0.003,
            "amplitude {first}, paper ~0.198"
        );
        cpg.run(10_000);
        let last = window_peak(&mut cpg);
        assert!(
            (last - first).abs() < 1e-4,
            "amplitude drifted {first} -> {last}"
        );
    }

    #[test]
    fn outputs_are_a_quarter_period_apart() {
        // Time from a peak of o0 to a peak of o1, in units of a period.
        let c = LimitCycle::measure(1.01, 0.01 * PI);
        let mut cpg = So2Cpg::new(1.01, 0.01 * PI);
        cpg.run(LimitCycle::PRERUN_UPDATES);
        let trace: Vec<[f64; 2]> = (0..400).map(|_| cpg.step()).collect();
        let argmax = |k: usize| {
            (1..trace.len() - 1)
                .find(|&i| trace[i][k] > trace[i - 1][k] && trace[i][k] >= trace[i + 1][k])
                .unwrap()
        };
        let (p0, p1) = (argmax(0) as f64, argmax(1) as f64);
        // o1 leads o0 by a quarter period: its peak comes 3/4 period after o0's, or 1/4
        // period before.
        let lag = ((p1 - p0) / c.period_updates).rem_euclid(1.0);
        assert!(
            (lag - 0.75).abs() < 0.02,
            "o1 peak {lag} periods after o0 peak"
        );
    }

    #[test]
    fn frequency_modulation_has_no_jump() {
        let mut cpg = So2Cpg::new(1.01, 0.01 * PI);
        cpg.run(LimitCycle::PRERUN_UPDATES);
        let before = cpg.step();
        cpg.set_phi(0.02 * PI);
        let after = cpg.step();
        let jump = ((after[0] - before[0]).powi(2) + (after[1] - before[1]).powi(2)).sqrt();
        // One update at phi moves the output by about amplitude * phi.
        assert!(jump < 0.2 * 0.02 * PI * 1.2, "jump {jump}");
        let c = LimitCycle::measure(1.01, 0.02 * PI);
        assert!(
            (c.period_updates - 100.0).abs() < 3.0,
            "{}",
            c.period_updates
        );
    }

    #[test]
    fn limit_cycle_starts_at_phase_zero() {
        let c = LimitCycle::measure(1.01, 0.01 * PI);
        let o = c.at(0.0);
        assert!(o[1].abs() < 1e-4 && o[0] > 0.19, "{o:?}");
        let quarter = c.at(c.period_updates / 4.0);
        assert!((output_phase_rad(quarter) - PI / 2.0).abs() < 0.02);
    }

    #[test]
    fn settings_are_checked() {
        let mut s = NetworkSettings::default();
        assert!(s.validate().is_ok());
        s.alpha = 0.9;
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("network.alpha")
        );
        let s = NetworkSettings {
            rbf_kernels: 1,
            ..Default::default()
        };
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("network.rbf_kernels")
        );
        let s = NetworkSettings {
            rbf_variance: f64::NAN,
            ..Default::default()
        };
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("network.rbf_variance")
        );
    }
}
