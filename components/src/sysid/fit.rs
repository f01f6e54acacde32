//! ARMAX identification by the prediction-error method (PEM).
//!
//! Minimises V(θ) = (1/M) Σ_{t ≥ t0} ε(t, θ)², the mean squared one-step prediction error of
//! [`Armax::prediction_errors`], over θ = [a1 … a_na, b11 … b1_nb, …, bm1 … bm_nb, c1 … c_nc]:
//!
//! 1. **Start (Hannan–Rissanen).** A long ARX model, A_L(q) y = Σ B_L,i(q) uᵢ(t−nk) + e, fitted by
//!    least squares, gives residuals ê(t) ≈ e(t); ARMAX is then linear in θ with ê in place of e,
//!    y(t) = −Σ aᵢ y(t−i) + Σ bᵢk uᵢ(t−nk−k+1) + Σ cᵢ ê(t−i) + e(t), solved by least squares again.
//!    With nc = 0 this is plain ARX, which is already the PEM optimum.
//! 2. **Levenberg–Marquardt.** With φ(t) = [−y(t−1…t−na), uᵢ(t−nk…), ε(t−1…t−nc)] the gradient of
//!    ε is −ψ(t), ψ = φ / C(q): the regressors filtered through 1/C. Each iteration solves
//!    (ΨᵀΨ + λ·diag ΨᵀΨ) δ = Ψᵀε, tries θ + δ, and accepts it if V drops (λ ÷ 10) or retries with
//!    λ × 10. A candidate whose C has roots outside the unit circle gets them mirrored inside
//!    ([`poly::reflect_into_unit_circle`]), so the predictor 1/C stays stable throughout; roots on the
//!    circle are pulled in to modulus [`C_MAX_ROOT_MODULUS`].
//! 3. **Stop** when an accepted step lowers V by less than `tolerance` relative to V, when no λ up to
//!    10⁸ lowers V (a minimum to working precision), or after `max_iterations`.
//!
//! The data are used as given (no detrending; see [`super::identify`] for that).

use thiserror::Error;

use super::armax::{Armax, Orders};
use super::lsq::{GramBuilder, NormalEquations};
use super::poly;

/// The largest root modulus C may have during and after a fit.
pub const C_MAX_ROOT_MODULUS: f64 = 0.999;

/// How the PEM iteration runs.
#[derive(Clone, Debug)]
pub struct PemOptions {
    /// The most Levenberg–Marquardt iterations.
    pub max_iterations: usize,
    /// Stop once an iteration lowers V by less than this fraction of V.
    pub tolerance: f64,
    /// The order of the long ARX model of the Hannan–Rissanen start; `None` chooses
    /// max(na, nb) + 2·nc + 4 — long enough for the C roots of modulus ≲ 0.7 that physical noise
    /// models have to have decayed, short enough to keep the start cheap.
    pub long_arx_order: Option<usize>,
}

impl Default for PemOptions {
    fn default() -> PemOptions {
        PemOptions {
            max_iterations: 100,
            tolerance: 1e-8,
            long_arx_order: None,
        }
    }
}

/// Reported to the progress callback after the start (iteration 0) and every iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitProgress {
    pub iteration: usize,
    /// V(θ) after this iteration.
    pub cost: f64,
    /// The Levenberg–Marquardt damping of the accepted step (0 at the start).
    pub lambda: f64,
}

/// Why the iteration ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The last step lowered V by less than the tolerance.
    Converged,
    /// No damping lowered V further: a minimum to working precision.
    NoDescent,
    /// `max_iterations` ran out first.
    MaxIterations,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StopReason::Converged => "converged",
            StopReason::NoDescent => "no further descent",
            StopReason::MaxIterations => "iteration limit reached",
        })
    }
}

/// The result of [`pem`].
#[derive(Clone, Debug)]
pub struct PemEstimate {
    pub model: Armax,
    /// V at the optimum: the mean squared one-step prediction error.
    pub cost: f64,
    /// V of the Hannan–Rissanen start.
    pub start_cost: f64,
    /// Accepted Levenberg–Marquardt steps.
    pub iterations: usize,
    pub stop: StopReason,
}

/// Why a fit could not be done.
#[derive(Debug, Error, PartialEq)]
pub enum FitError {
    #[error("an ARMAX model needs at least one input")]
    NoInputs,
    #[error("nb must be at least 1 (each input needs one coefficient)")]
    NoInputCoefficients,
    #[error("input {input} has {len} samples but the output has {expected}")]
    LengthMismatch {
        input: usize,
        len: usize,
        expected: usize,
    },
    #[error("{signal} is not finite at sample {index}")]
    NonFinite { signal: String, index: usize },
    #[error("{samples} samples are too few for {parameters} parameters at these orders (need at least {needed})")]
    TooFewSamples {
        samples: usize,
        parameters: usize,
        needed: usize,
    },
    #[error("the {stage} least-squares problem could not be solved")]
    Singular { stage: &'static str },
}

/// Checks that the data can be fitted at `orders`: equal lengths, finite values, enough samples.
pub fn check_data(y: &[f64], u: &[&[f64]], orders: Orders) -> Result<(), FitError> {
    if u.is_empty() {
        return Err(FitError::NoInputs);
    }
    if orders.nb == 0 {
        return Err(FitError::NoInputCoefficients);
    }
    for (i, ui) in u.iter().enumerate() {
        if ui.len() != y.len() {
            return Err(FitError::LengthMismatch {
                input: i,
                len: ui.len(),
                expected: y.len(),
            });
        }
    }
    let signals = std::iter::once(("the output".to_string(), y)).chain(
        u.iter()
            .enumerate()
            .map(|(i, ui)| (format!("input {i}"), *ui)),
    );
    for (signal, s) in signals {
        if let Some(index) = s.iter().position(|v| !v.is_finite()) {
            return Err(FitError::NonFinite { signal, index });
        }
    }
    let parameters = orders.parameters(u.len());
    let needed = orders.first_predicted() + 2 * parameters + 10;
    if y.len() < needed {
        return Err(FitError::TooFewSamples {
            samples: y.len(),
            parameters,
            needed,
        });
    }
    Ok(())
}

/// Fits an ARMAX model of the given orders to output `y` and inputs `u` by PEM (see the module
/// doc), reporting progress through `progress`.
pub fn pem(
    y: &[f64],
    u: &[&[f64]],
    orders: Orders,
    options: &PemOptions,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<PemEstimate, FitError> {
    check_data(y, u, orders)?;
    let mut model = hannan_rissanen(y, u, orders, options)?;
    poly::reflect_into_unit_circle(&mut model.c, C_MAX_ROOT_MODULUS);
    let t0 = orders.first_predicted();
    let m = (y.len() - t0) as f64;

    let mut eps = vec![0.0; y.len()];
    let mut trial_eps = vec![0.0; y.len()];
    let mut cost = model.prediction_errors(y, u, &mut eps) / m;
    let start_cost = cost;
    progress(&FitProgress {
        iteration: 0,
        cost,
        lambda: 0.0,
    });
    let mut lambda = 1e-4;
    let mut stop = StopReason::MaxIterations;
    let mut iterations = 0;
    while iterations < options.max_iterations && orders.nc > 0 {
        iterations += 1;
        let ne = normal_equations(y, u, Some(&eps), orders, t0, &model.c, &eps);
        let accepted = loop {
            let delta = ne.solve(lambda).ok_or(FitError::Singular {
                stage: "Levenberg–Marquardt",
            })?;
            let mut candidate = with_step(&model, delta.as_slice());
            poly::reflect_into_unit_circle(&mut candidate.c, C_MAX_ROOT_MODULUS);
            let trial = candidate.prediction_errors(y, u, &mut trial_eps) / m;
            if trial.is_finite() && trial < cost {
                break Some((candidate, trial));
            }
            lambda *= 10.0;
            if lambda > 1e8 {
                break None;
            }
        };
        let Some((candidate, trial)) = accepted else {
            // The attempt took no step; `iterations` counts accepted steps.
            iterations -= 1;
            stop = StopReason::NoDescent;
            break;
        };
        let decrease = (cost - trial) / cost;
        model = candidate;
        cost = trial;
        std::mem::swap(&mut eps, &mut trial_eps);
        progress(&FitProgress {
            iteration: iterations,
            cost,
            lambda,
        });
        lambda = (lambda / 10.0).max(1e-12);
        if decrease < options.tolerance {
            stop = StopReason::Converged;
            break;
        }
    }
    if orders.nc == 0 {
        // ARX: the least-squares start already minimises V.
        stop = StopReason::Converged;
    }
    Ok(PemEstimate {
        model,
        cost,
        start_cost,
        iterations,
        stop,
    })
}

/// The Hannan–Rissanen start: a long ARX for ê, then least squares on [−y, u, ê] lags.
fn hannan_rissanen(
    y: &[f64],
    u: &[&[f64]],
    orders: Orders,
    options: &PemOptions,
) -> Result<Armax, FitError> {
    let (na, nb, nc, nk) = (orders.na, orders.nb, orders.nc, orders.nk);
    let mut e_hat = None;
    let mut t_from = orders.first_predicted();
    if nc > 0 {
        let l = options.long_arx_order.unwrap_or(na.max(nb) + 2 * nc + 4);
        let long = Orders {
            na: l,
            nb: l,
            nc: 0,
            nk,
        };
        let lt0 = long.first_predicted();
        // Fall back to plain ARX (ê = 0, C = 1) when the data are too short for the long model.
        if check_data(y, u, long).is_ok() {
            let theta = normal_equations(y, u, None, long, lt0, &[1.0], y)
                .solve(0.0)
                .ok_or(FitError::Singular { stage: "long ARX" })?;
            let arx = with_step(&zero_model(long, u.len()), theta.as_slice());
            let mut e = vec![0.0; y.len()];
            arx.prediction_errors(y, u, &mut e);
            e_hat = Some(e);
            t_from = t_from.max(lt0 + nc);
        }
    }
    let p = orders.parameters(u.len());
    let used = Orders {
        nc: if e_hat.is_some() { nc } else { 0 },
        ..orders
    };
    let theta = normal_equations(y, u, e_hat.as_deref(), used, t_from, &[1.0], y)
        .solve(0.0)
        .ok_or(FitError::Singular {
            stage: "Hannan–Rissanen",
        })?;
    let mut full = theta.as_slice().to_vec();
    full.resize(p, 0.0);
    Ok(with_step(&zero_model(orders, u.len()), &full))
}

/// The model with A = C = 1 and B = 0 at these orders.
fn zero_model(o: Orders, inputs: usize) -> Armax {
    let mut a = vec![0.0; o.na + 1];
    a[0] = 1.0;
    let mut c = vec![0.0; o.nc + 1];
    c[0] = 1.0;
    Armax {
        a,
        b: vec![vec![0.0; o.nb]; inputs],
        c,
        nk: o.nk,
    }
}

/// `model` with θ + δ, δ in the θ order of the module doc.
fn with_step(model: &Armax, delta: &[f64]) -> Armax {
    let mut out = model.clone();
    let mut k = 0;
    for coeff in out.a[1..]
        .iter_mut()
        .chain(out.b.iter_mut().flatten())
        .chain(out.c[1..].iter_mut())
    {
        *coeff += delta[k];
        k += 1;
    }
    debug_assert_eq!(k, delta.len());
    out
}

/// The normal equations of regressing `rhs(t)` on ψ(t) = φ(t) / C(q) over t = t_from … N−1, with
/// φ(t) = [−y(t−1…t−na), uᵢ(t−nk…t−nk−nb+1) per input, w(t−1…t−nc)] (no w columns without `w`)
/// and the filter starting from rest (ψ = 0 before t_from): ψ(t) = φ(t) − Σ cᵢ ψ(t−i).
/// `c = [1.0]` gives the plain regression on φ.
fn normal_equations(
    y: &[f64],
    u: &[&[f64]],
    w: Option<&[f64]>,
    o: Orders,
    t_from: usize,
    c: &[f64],
    rhs: &[f64],
) -> NormalEquations {
    let nc = if w.is_some() { o.nc } else { 0 };
    let p = o.na + u.len() * o.nb + nc;
    let nf = c.len() - 1;
    let mut builder = GramBuilder::new(p, nf);
    for t in t_from..y.len() {
        let (history, row) = builder.next_row();
        fill_row(row, y, u, w, o, nc, t);
        for (i, ci) in c[1..].iter().enumerate() {
            // ψ(t − 1 − i) is the (i + 1)-th newest history row.
            subtract_scaled(row, *ci, &history[(nf - 1 - i) * p..(nf - i) * p]);
        }
        builder.commit(rhs[t]);
    }
    builder.finish()
}

/// x ← x − a·v. A function of its own so the compiler knows `x` and `v` do not overlap, and
/// vectorises it (inlined, that knowledge was lost and the loop stayed scalar).
#[inline(never)]
fn subtract_scaled(x: &mut [f64], a: f64, v: &[f64]) {
    for (x, v) in x.iter_mut().zip(v) {
        *x -= a * v;
    }
}

/// Writes φ(t) (see [`normal_equations`]) into `row`, in the θ order of the module doc.
fn fill_row(
    row: &mut [f64],
    y: &[f64],
    u: &[&[f64]],
    w: Option<&[f64]>,
    o: Orders,
    nc: usize,
    t: usize,
) {
    let (ay, rest) = row.split_at_mut(o.na);
    for (r, v) in ay.iter_mut().zip(y[t - o.na..t].iter().rev()) {
        *r = -v;
    }
    let (bu, cw) = rest.split_at_mut(u.len() * o.nb);
    for (chunk, ui) in bu.chunks_exact_mut(o.nb).zip(u) {
        for (r, v) in chunk
            .iter_mut()
            .zip(ui[t + 1 - o.nk - o.nb..=t - o.nk].iter().rev())
        {
            *r = *v;
        }
    }
    if let Some(w) = w {
        for (r, v) in cw.iter_mut().zip(w[t - nc..t].iter().rev()) {
            *r = *v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_holds_the_lags_in_theta_order() {
        let y = [1.0, 2.0, 3.0, 4.0];
        let u = [10.0, 20.0, 30.0, 40.0];
        let w = [0.1, 0.2, 0.3, 0.4];
        let o = Orders {
            na: 2,
            nb: 2,
            nc: 1,
            nk: 1,
        };
        let mut row = [0.0; 5];
        fill_row(&mut row, &y, &[&u], Some(&w), o, 1, 3);
        assert_eq!(row, [-3.0, -2.0, 30.0, 20.0, 0.3]);
    }

    #[test]
    fn regressors_are_filtered_through_one_over_c_from_rest() {
        // φ(t) = −y(t−1) on y = [1, 0, 0, 0] from t = 1 is −1, 0, 0; through 1/(1 + 0.5 q⁻¹) it
        // is ψ = −1, 0.5, −0.25. So ΣΨ² = 1.3125 and Σ ψ·1 = −0.75.
        let o = Orders {
            na: 1,
            nb: 1,
            nc: 0,
            nk: 1,
        };
        let ne = normal_equations(
            &[1.0, 0.0, 0.0, 0.0],
            &[],
            None,
            o,
            1,
            &[1.0, 0.5],
            &[1.0; 4],
        );
        assert_eq!(ne.gram[(0, 0)], 1.3125);
        assert_eq!(ne.gradient[0], -0.75);
    }

    #[test]
    fn an_arx_model_is_fitted_exactly_by_least_squares() {
        let truth = Armax::new(vec![1.0, -0.7], vec![vec![0.5, 0.25]], vec![1.0], 1).unwrap();
        let u: Vec<f64> = (0..200).map(|t| ((t * 37 % 17) as f64) - 8.0).collect();
        let y = truth.simulate(&[0.0, 0.0], &[&u]);
        let o = truth.orders();
        let mut seen = Vec::new();
        let fit = pem(&y, &[&u], o, &PemOptions::default(), &mut |p| seen.push(*p)).unwrap();
        for (got, want) in fit.model.a.iter().zip(&truth.a) {
            assert!((got - want).abs() < 1e-10);
        }
        for (got, want) in fit.model.b[0].iter().zip(&truth.b[0]) {
            assert!((got - want).abs() < 1e-10);
        }
        assert!(fit.cost < 1e-20);
        assert_eq!(fit.stop, StopReason::Converged);
        assert_eq!(
            seen.len(),
            1,
            "the start is reported once, and nothing follows for ARX"
        );
    }

    #[test]
    fn bad_data_are_refused_with_a_reason() {
        let o = Orders {
            na: 2,
            nb: 2,
            nc: 1,
            nk: 1,
        };
        let y = vec![0.0; 100];
        let short = vec![0.0; 99];
        let mut nan = vec![0.0; 100];
        nan[7] = f64::NAN;
        assert_eq!(check_data(&y, &[], o), Err(FitError::NoInputs));
        assert_eq!(
            check_data(&y, &[&short], o),
            Err(FitError::LengthMismatch {
                input: 0,
                len: 99,
                expected: 100
            })
        );
        assert_eq!(
            check_data(&y, &[&nan], o).unwrap_err().to_string(),
            "input 0 is not finite at sample 7"
        );
        assert!(matches!(
            check_data(&y[..20], &[&y[..20]], o),
            Err(FitError::TooFewSamples { needed: 22, .. })
        ));
        assert_eq!(
            check_data(&y, &[&y], Orders { nb: 0, ..o }),
            Err(FitError::NoInputCoefficients)
        );
    }
}
