//! Inference down the learned tree (section 2.4): given the root's value, every other joint's value
//! from the conditional of its pair's mixture given its parent's, parents first.
//!
//! For a 2-D mixture of (qᵢ, qⱼ) (child first) the conditional is exact:
//! p(qᵢ | qⱼ) = Σₖ wₖ 𝒩(qᵢ; mₖ, vₖ), wₖ ∝ πₖ 𝒩(qⱼ; μⱼₖ, Σⱼⱼₖ), mₖ = μᵢₖ + Σᵢⱼₖ/Σⱼⱼₖ (qⱼ − μⱼₖ),
//! vₖ = Σᵢᵢₖ − Σᵢⱼₖ²/Σⱼⱼₖ. The value taken is its **mode**, followed continuously: a mean-shift
//! (the fixed point x = Σ rₖ(x) mₖ/vₖ / Σ rₖ(x)/vₖ, rₖ the responsibilities at x, which climbs the
//! 1-D density monotonically) started from the joint's previous value, so a joint stays on the
//! branch it is on until that mode disappears. Why the mode, not the mean: the mixtures are
//! multi-modal (rest postures, task targets), and the mean of two separated modes lies between
//! them, where the human arm was not seen; the mode is a configuration the humans held.

use crate::shared::bayes::gmm::{Gmm, MAX_COMPONENTS};
use crate::shared::bayes::model::BiomimeticModel;

/// The conditional of a pair's mixture given the parent: weights (normalised), means, variances.
#[derive(Clone, Copy, Debug)]
pub struct Conditional {
    pub n: usize,
    pub weights: [f64; MAX_COMPONENTS],
    pub means: [f64; MAX_COMPONENTS],
    pub variances: [f64; MAX_COMPONENTS],
}

pub fn conditional(pair: &Gmm<2>, parent: f64) -> Conditional {
    let mut c = Conditional {
        n: pair.len(),
        weights: [0.0; MAX_COMPONENTS],
        means: [0.0; MAX_COMPONENTS],
        variances: [1.0; MAX_COMPONENTS],
    };
    let mut max = f64::NEG_INFINITY;
    for (k, (pi, g)) in pair.weights().iter().zip(pair.components()).enumerate() {
        let (mu, s) = (g.mean(), g.covariance());
        let d = parent - mu[1];
        c.weights[k] = pi.ln() - 0.5 * (s[1][1].ln() + d * d / s[1][1]);
        max = max.max(c.weights[k]);
        c.means[k] = mu[0] + s[0][1] / s[1][1] * d;
        c.variances[k] = (s[0][0] - s[0][1] * s[0][1] / s[1][1]).max(1e-9);
    }
    let mut sum = 0.0;
    for w in &mut c.weights[..c.n] {
        *w = (*w - max).exp();
        sum += *w;
    }
    for w in &mut c.weights[..c.n] {
        *w /= sum;
    }
    c
}

impl Conditional {
    /// ln of the conditional density at x.
    pub fn log_density(&self, x: f64) -> f64 {
        let mut max = f64::NEG_INFINITY;
        let mut terms = [0.0; MAX_COMPONENTS];
        for (k, term) in terms.iter_mut().take(self.n).enumerate() {
            let (d, v) = (x - self.means[k], self.variances[k]);
            *term = self.weights[k].ln() - 0.5 * ((std::f64::consts::TAU * v).ln() + d * d / v);
            max = max.max(*term);
        }
        max + terms[..self.n]
            .iter()
            .map(|t| (t - max).exp())
            .sum::<f64>()
            .ln()
    }

    /// The mean Σ wₖ mₖ.
    pub fn mean(&self) -> f64 {
        (0..self.n).map(|k| self.weights[k] * self.means[k]).sum()
    }

    /// The mode reached by mean-shift from `start` (at most 500 steps, to 1e-9).
    pub fn mode_from(&self, start: f64) -> f64 {
        let mut x = start;
        for _ in 0..500 {
            let mut r = [0.0; MAX_COMPONENTS];
            let mut max = f64::NEG_INFINITY;
            for (k, rk) in r.iter_mut().take(self.n).enumerate() {
                let (d, v) = (x - self.means[k], self.variances[k]);
                *rk = self.weights[k].ln() - 0.5 * (v.ln() + d * d / v);
                max = max.max(*rk);
            }
            let (mut num, mut den) = (0.0, 0.0);
            for (k, rk) in r.iter().take(self.n).enumerate() {
                let w = (rk - max).exp() / self.variances[k];
                num += w * self.means[k];
                den += w;
            }
            let next = num / den;
            if !next.is_finite() {
                return x;
            }
            let done = (next - x).abs() < 1e-9;
            x = next;
            if done {
                break;
            }
        }
        x
    }
}

/// Infers every joint but the root (degrees) from `q[root]`, each from its previous value in `q`.
pub fn infer(model: &BiomimeticModel, q: &mut [f64]) {
    let tree = model.tree();
    for &i in tree.order() {
        if let (Some(p), Some(pair)) = (tree.parent(i), model.pair(i)) {
            q[i] = conditional(pair, q[p]).mode_from(q[i]);
        }
    }
}

/// The `p` quantile of a 1-D mixture (0 < p < 1), by the cumulative trapezoid over ±6 σ of every
/// component (4000 intervals).
pub fn quantile(m: &Gmm<1>, p: f64) -> f64 {
    let (lo, hi) = m
        .components()
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), g| {
            let (mu, s) = (g.mean()[0], g.covariance()[0][0].sqrt());
            (lo.min(mu - 6.0 * s), hi.max(mu + 6.0 * s))
        });
    const N: usize = 4000;
    let h = (hi - lo) / N as f64;
    let total: f64 = (0..N)
        .map(|k| {
            0.5 * h * (m.density(&[lo + k as f64 * h]) + m.density(&[lo + (k + 1) as f64 * h]))
        })
        .sum();
    let mut cum = 0.0;
    for k in 0..N {
        let (a, b) = (
            m.density(&[lo + k as f64 * h]),
            m.density(&[lo + (k + 1) as f64 * h]),
        );
        let step = 0.5 * h * (a + b) / total;
        if cum + step >= p {
            return lo + (k as f64 + (p - cum) / step.max(f64::MIN_POSITIVE)) * h;
        }
        cum += step;
    }
    hi
}
