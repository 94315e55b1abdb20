//! Zero-phase filtering, differentiation and decimation of sampled motions.
//!
//! The filter is a Butterworth low-pass (bilinear transform with a prewarped cutoff, as
//! second-order sections) run forward and backward (`filtfilt`): its pass band is maximally
//! flat, so the amplitudes of the excited band are not biased; run both ways its phase is zero,
//! so `q`, the differentiated `q̇`, `q̈` and `τ` stay aligned in time; and its magnitude,
//! squared by the two passes, `|H(f)|² = 1 / (1 + (tan(π f/fs) / tan(π f_c/fs))^{2N})`, stops the
//! measurement noise that differentiation amplifies by `ω` and `ω²`. `q̇` and `q̈` are central
//! differences of the filtered `q` (second order in the sample interval). The same filter is
//! applied to the columns of the regressor and to `τ` before decimation ("parallel filtering",
//! Gautier 1997), so that decimation does not alias and the filtered equations stay consistent.

use crate::Error;

/// One second-order section `(b0, b1, b2, a1, a2)` (`a0 = 1`).
type Section = [f64; 5];

/// A Butterworth low-pass of even order, as second-order sections.
#[derive(Clone, Debug, PartialEq)]
pub struct Butterworth {
    sections: Vec<Section>,
}

impl Butterworth {
    /// The low-pass of `order` (even, 2…12) with cutoff `cutoff` Hz at sampling rate `rate` Hz
    /// (`0 < cutoff < rate/2`).
    ///
    /// # Errors
    ///
    /// [`Error::Signal`] for an odd or out-of-range order or a cutoff outside `(0, rate/2)`.
    pub fn new(order: usize, cutoff: f64, rate: f64) -> Result<Butterworth, Error> {
        if order == 0 || !order.is_multiple_of(2) || order > 12 {
            return Err(Error::Signal(format!(
                "the filter order must be even, 2 to 12, got {order}"
            )));
        }
        if !(cutoff > 0.0 && cutoff < rate / 2.0 && cutoff.is_finite()) {
            return Err(Error::Signal(format!(
                "the cutoff must be between 0 and half the sampling rate ({} Hz), got {cutoff} Hz",
                rate / 2.0
            )));
        }
        let k = (std::f64::consts::PI * cutoff / rate).tan();
        let sections = (0..order / 2)
            .map(|i| {
                let zeta = (std::f64::consts::PI * (2 * i + 1) as f64 / (2 * order) as f64).sin();
                let d = 1.0 + 2.0 * zeta * k + k * k;
                let b0 = k * k / d;
                [
                    b0,
                    2.0 * b0,
                    b0,
                    2.0 * (k * k - 1.0) / d,
                    (1.0 - 2.0 * zeta * k + k * k) / d,
                ]
            })
            .collect();
        Ok(Butterworth { sections })
    }

    /// One forward pass, each section started in its steady state for the first value.
    fn pass(&self, x: &mut [f64]) {
        for &[b0, b1, b2, a1, a2] in &self.sections {
            let x0 = x.first().copied().unwrap_or(0.0);
            let mut z2 = (b2 - a2) * x0;
            let mut z1 = (b1 - a1) * x0 + z2;
            for v in x.iter_mut() {
                let input = *v;
                let y = b0 * input + z1;
                z1 = b1 * input - a1 * y + z2;
                z2 = b2 * input - a2 * y;
                *v = y;
            }
        }
    }

    /// Zero-phase filtering: forward and backward, the signal extended at both ends by its
    /// odd reflection (`2 x₀ − x_k`) of `pad` samples so that the ends start near steady state.
    pub fn filtfilt(&self, x: &[f64], pad: usize) -> Vec<f64> {
        let n = x.len();
        if n < 2 {
            return x.to_vec();
        }
        let pad = pad.min(n - 1);
        let mut ext = Vec::with_capacity(n + 2 * pad);
        ext.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
        self.pass(&mut ext);
        ext.reverse();
        self.pass(&mut ext);
        ext.reverse();
        ext[pad..pad + n].to_vec()
    }
}

/// The mean sample interval of uniformly sampled times `t` (every interval within `1e-6` relative
/// of the first).
///
/// # Errors
///
/// [`Error::Signal`] naming the first sample (0-based) whose interval differs.
pub fn uniform_interval(t: &[f64]) -> Result<f64, Error> {
    if t.len() < 3 {
        return Err(Error::Signal(format!(
            "at least 3 samples are needed, got {}",
            t.len()
        )));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::Signal("the times must increase".into()));
    }
    let first = t[1] - t[0];
    for (i, w) in t.windows(2).enumerate() {
        if ((w[1] - w[0]) - first).abs() > 1e-6 * first {
            return Err(Error::Signal(format!(
                "the samples must be uniform in time: the interval after sample {} is {} s, \
                 the first is {} s",
                i + 1,
                armdyn_model::seconds_apart(w[1] - w[0], first)[0],
                armdyn_model::seconds_apart(w[1] - w[0], first)[1]
            )));
        }
    }
    Ok(dt)
}

/// Central differences `ẋₖ = (xₖ₊₁ − xₖ₋₁) / 2h` and `ẍₖ = (xₖ₊₁ − 2xₖ + xₖ₋₁) / h²` (one-sided
/// at the ends, which callers trim).
pub fn differentiate(x: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    let mut d1 = vec![0.0; n];
    let mut d2 = vec![0.0; n];
    if n < 3 {
        return (d1, d2);
    }
    for k in 1..n - 1 {
        d1[k] = (x[k + 1] - x[k - 1]) / (2.0 * h);
        d2[k] = (x[k + 1] - 2.0 * x[k] + x[k - 1]) / (h * h);
    }
    d1[0] = (x[1] - x[0]) / h;
    d1[n - 1] = (x[n - 1] - x[n - 2]) / h;
    d2[0] = d2[1];
    d2[n - 1] = d2[n - 2];
    (d1, d2)
}
