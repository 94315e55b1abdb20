//! Radau IIA of order 5 for stiff problems: Hairer & Wanner's RADAU5 (Solving ODEs II, IV.8).
//!
//! # Why Radau IIA and not a Rosenbrock method
//!
//! The three-stage Radau IIA collocation method is L-stable and of order 5 (stage order 3),
//! like Rodas5's order, but it needs the Jacobian only as the matrix of a *simplified* Newton
//! iteration: an approximate or outdated `J` slows the iteration, it does not change the
//! solution, which is the collocation polynomial through the stages to the Newton tolerance.
//! A Rosenbrock method builds `J` into its formula, so its order rests on `J` being exact at
//! every step. Here `J` comes partly from finite differences (inputs without known derivatives,
//! arms beyond the generated derivatives) and is kept over many steps, so the method that
//! tolerates that is the safe choice. The collocation polynomial is also the dense output, of
//! the method's stage order, at no extra cost.
//!
//! # The method
//!
//! With `c = ((4 − √6)/10, (4 + √6)/10, 1)` and the Radau IIA matrix `A`, a step solves
//! `zᵢ = h Σⱼ aᵢⱼ f(t + cⱼ h, x + zⱼ)` for the stage increments `z` and sets `x₁ = x + z₃`.
//! Simplified Newton with a fixed `J ≈ ∂f/∂x` is transformed by `T⁻¹ A⁻¹ T = diag(γ, [[α, −β],
//! [β, α]])` (γ the real eigenvalue of `A⁻¹`, `α ± iβ` the complex pair), so that each iteration
//! solves one real system `(γ/h I − J) w₁ = r₁` and one complex system
//! `((α + iβ)/h I − J)(w₂ + i w₃) = r₂ + i r₃`, both factored once per step size. Newton stops
//! when the predicted remaining error `θ/(1 − θ) ‖Δw‖` is below `κ = max(10 ε/rtol', min(0.03,
//! √rtol'))`; it is abandoned (the step halved or shortened) when it converges too slowly
//! (`θ ≥ 0.99`, or too slowly to finish within 7 iterations).
//!
//! The error estimate is Hairer's: `err = (γ/h I − J)⁻¹ (f(t, x) + (d₁ z₁ + d₂ z₂ + d₃ z₃)/h)`,
//! with one more evaluation after a rejection, in the RMS norm with `scᵢ = atol' + rtol' |xᵢ|`.
//! As in RADAU5 the given tolerances are mapped to `rtol' = 0.1 rtol^{2/3}`, `atol' = rtol'
//! atol/rtol`, so that the global error follows `rtol` for this order-3 estimate (an `rtol`
//! below [`MIN_RTOL`](crate::ode::MIN_RTOL) is first raised to it). For `atol > rtol`,
//! `atol' = 0.1 atol^{2/3}` instead (`rtol' (atol/rtol)^{2/3}`): RADAU5's ratio would grow as
//! `rtol^{−1/3}`, so that a tighter `rtol` loosened the absolute tolerance and, at `rtol =
//! 10⁻¹⁰⁰`, made it 10²³. The step size
//! follows `h_new = h · fac · err^{−1/4}` with `fac = min(0.9, 0.9 (1 + 2·7)/(n_newton + 2·7))`,
//! combined with Gustafsson's predictive controller `h_new = h · (h / h_old) (err_old /
//! err²)^{1/4} · 0.9` (the smaller of the two), ratios within `[0.2, 8]`. The Jacobian is
//! reused while Newton converges fast (`θ ≤ 0.001`), and the step size kept (no new
//! factorization) when the new one is within `[1, 1.2]` of it.
//!
//! Dense output is the collocation polynomial of the step, `x(t₁ + s h) = x₁ + s (c₁ + (s − c₂ +
//! 1)(c₂ + (s − c₁ + 1) c₃))` for `s ∈ [−1, 0]`; it also gives the Newton starting values of
//! the next step (extrapolated).
//!
//! # Linear algebra
//!
//! The systems are solved through [`ShiftedSystems`], a Jacobian that factors `σ I − J` for a
//! real and a complex `σ`: [`DenseJacobian`] (LU of the full matrix, for states `ℝ^R`) and
//! [`SecondOrderJacobian`] for `x = [q q̇]` with `J = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`, where
//! `(σ I − J)(u, v) = (r, s)` reduces to `(σ² I − σ ∂q̈/∂q̇ − ∂q̈/∂q) u = s + σ r − ∂q̈/∂q̇ r`,
//! `v = σ u − r`, an `N × N` system instead of `2N × 2N`. Everything is fixed-size and on the
//! stack: a step allocates nothing.

use armdyn_runtime::nalgebra::{Complex, ComplexField, SMatrix, SVector};

use crate::driver::{self, Attempt, Dense, End, Stepper};
use crate::ode::{
    self, Observer, OdeError, OdeSystem, OutputTimes, Stats, all_finite, eval, validate_interval,
};
use crate::options::OptionsError;

/// A Jacobian `J` that can factor and solve the shifted systems `(σ I − J) w = r` of Radau IIA.
pub trait ShiftedSystems<const R: usize, const C: usize> {
    /// The factors of `γ I − J` and `(α + iβ) I − J`.
    type Factors;
    /// Factors `γ I − J` and `(α + iβ) I − J`; `None` when one is singular or not finite.
    fn factor(&self, gamma: f64, alpha: f64, beta: f64) -> Option<Self::Factors>;
    /// `(γ I − J)⁻¹ r`.
    fn solve_real(factors: &Self::Factors, r: &SMatrix<f64, R, C>) -> SMatrix<f64, R, C>;
    /// `((α + iβ) I − J)⁻¹ (re + i im)`, as real and imaginary parts.
    fn solve_complex(
        factors: &Self::Factors,
        re: &SMatrix<f64, R, C>,
        im: &SMatrix<f64, R, C>,
    ) -> (SMatrix<f64, R, C>, SMatrix<f64, R, C>);
}

/// A right-hand side with its Jacobian `∂f/∂x`, for the implicit method.
pub trait ImplicitSystem<const R: usize, const C: usize>: OdeSystem<R, C> {
    /// The Jacobian's form.
    type Jacobian: ShiftedSystems<R, C>;
    /// `J = ∂f/∂x` at `(t, x)`, where `fx = f(t, x)`. Evaluations of `f` made for it (finite
    /// differences) are counted in `stats.rhs_evaluations`.
    ///
    /// # Errors
    ///
    /// The system's error when `f` or its derivatives cannot be evaluated there.
    fn jacobian(
        &self,
        t: f64,
        x: &SMatrix<f64, R, C>,
        fx: &SMatrix<f64, R, C>,
        stats: &mut Stats,
    ) -> Result<Self::Jacobian, Self::Error>;
}

/// An LU factorization `P A = L U` with partial pivoting of a fixed-size real or complex
/// matrix, on the stack.
#[derive(Clone, Copy, Debug)]
pub struct Lu<T, const N: usize> {
    lu: SMatrix<T, N, N>,
    perm: [usize; N],
}

impl<T: ComplexField<RealField = f64> + Copy, const N: usize> Lu<T, N> {
    /// Factors `a`; `None` when a pivot is zero or not finite (`a` singular or not finite).
    pub fn new(mut a: SMatrix<T, N, N>) -> Option<Self> {
        let mut perm = [0usize; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..N {
            let mut p = k;
            let mut best = a[(k, k)].modulus();
            for i in k + 1..N {
                let m = a[(i, k)].modulus();
                if m > best {
                    best = m;
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return None;
            }
            if p != k {
                a.swap_rows(k, p);
                perm.swap(k, p);
            }
            let pivot = a[(k, k)];
            for i in k + 1..N {
                let l = a[(i, k)] / pivot;
                a[(i, k)] = l;
                for j in k + 1..N {
                    a[(i, j)] = a[(i, j)] - l * a[(k, j)];
                }
            }
        }
        Some(Lu { lu: a, perm })
    }

    /// `A⁻¹ b`.
    pub fn solve(&self, b: &SVector<T, N>) -> SVector<T, N> {
        let a = &self.lu;
        let mut x = SVector::<T, N>::from_fn(|i, _| b[self.perm[i]]);
        for i in 0..N {
            for j in 0..i {
                x[i] = x[i] - a[(i, j)] * x[j];
            }
        }
        for i in (0..N).rev() {
            for j in i + 1..N {
                x[i] = x[i] - a[(i, j)] * x[j];
            }
            x[i] /= a[(i, i)];
        }
        x
    }
}

fn finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    all_finite(m)
}

fn complex_finite<const R: usize, const C: usize>(m: &SMatrix<Complex<f64>, R, C>) -> bool {
    m.iter().all(|z| z.re.is_finite() && z.im.is_finite())
}

/// A full Jacobian of a state `x ∈ ℝ^R`, solved by LU with partial pivoting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseJacobian<const R: usize>(pub SMatrix<f64, R, R>);

impl<const R: usize> ShiftedSystems<R, 1> for DenseJacobian<R> {
    type Factors = (Lu<f64, R>, Lu<Complex<f64>, R>);

    fn factor(&self, gamma: f64, alpha: f64, beta: f64) -> Option<Self::Factors> {
        let real = SMatrix::<f64, R, R>::identity() * gamma - self.0;
        let sigma = Complex::new(alpha, beta);
        let complex = SMatrix::<Complex<f64>, R, R>::from_fn(|i, j| {
            let d = if i == j {
                sigma
            } else {
                Complex::new(0.0, 0.0)
            };
            d - Complex::new(self.0[(i, j)], 0.0)
        });
        if !finite(&real) || !complex_finite(&complex) {
            return None;
        }
        Some((Lu::new(real)?, Lu::new(complex)?))
    }

    fn solve_real(f: &Self::Factors, r: &SMatrix<f64, R, 1>) -> SMatrix<f64, R, 1> {
        f.0.solve(r)
    }

    fn solve_complex(
        f: &Self::Factors,
        re: &SMatrix<f64, R, 1>,
        im: &SMatrix<f64, R, 1>,
    ) -> (SMatrix<f64, R, 1>, SMatrix<f64, R, 1>) {
        let b = SMatrix::<Complex<f64>, R, 1>::from_fn(|i, _| Complex::new(re[i], im[i]));
        let z = f.1.solve(&b);
        (z.map(|c| c.re), z.map(|c| c.im))
    }
}

/// The Jacobian of a second-order system `x = [q q̇]` (an `N × 2` state, columns `q` and
/// `q̇`), `ẋ = [q̇ q̈(t, q, q̇)]`: `J = [[0, I], [A, B]]` with `A = ∂q̈/∂q`, `B = ∂q̈/∂q̇`. The
/// shifted systems reduce to `N × N` ones (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderJacobian<const N: usize> {
    /// `∂q̈/∂q`.
    pub dqdd_dq: SMatrix<f64, N, N>,
    /// `∂q̈/∂q̇`.
    pub dqdd_dqd: SMatrix<f64, N, N>,
}

/// The factors of [`SecondOrderJacobian`]'s reduced systems.
#[derive(Clone, Debug)]
pub struct SecondOrderFactors<const N: usize> {
    gamma: f64,
    sigma: Complex<f64>,
    b: SMatrix<f64, N, N>,
    real: Lu<f64, N>,
    complex: Lu<Complex<f64>, N>,
}

impl<const N: usize> ShiftedSystems<N, 2> for SecondOrderJacobian<N> {
    type Factors = SecondOrderFactors<N>;

    fn factor(&self, gamma: f64, alpha: f64, beta: f64) -> Option<Self::Factors> {
        let (a, b) = (&self.dqdd_dq, &self.dqdd_dqd);
        let real = SMatrix::<f64, N, N>::identity() * (gamma * gamma) - b * gamma - a;
        let sigma = Complex::new(alpha, beta);
        let s2 = sigma * sigma;
        let complex = SMatrix::<Complex<f64>, N, N>::from_fn(|i, j| {
            let d = if i == j { s2 } else { Complex::new(0.0, 0.0) };
            d - sigma * b[(i, j)] - Complex::new(a[(i, j)], 0.0)
        });
        if !finite(&real) || !complex_finite(&complex) {
            return None;
        }
        Some(SecondOrderFactors {
            gamma,
            sigma,
            b: *b,
            real: Lu::new(real)?,
            complex: Lu::new(complex)?,
        })
    }

    fn solve_real(f: &Self::Factors, r: &SMatrix<f64, N, 2>) -> SMatrix<f64, N, 2> {
        let (rq, rv) = (r.column(0).into_owned(), r.column(1).into_owned());
        let rhs = rv + rq * f.gamma - f.b * rq;
        let u = f.real.solve(&rhs);
        SMatrix::from_columns(&[u, u * f.gamma - rq])
    }

    fn solve_complex(
        f: &Self::Factors,
        re: &SMatrix<f64, N, 2>,
        im: &SMatrix<f64, N, 2>,
    ) -> (SMatrix<f64, N, 2>, SMatrix<f64, N, 2>) {
        let rq =
            SMatrix::<Complex<f64>, N, 1>::from_fn(|i, _| Complex::new(re[(i, 0)], im[(i, 0)]));
        let rv =
            SMatrix::<Complex<f64>, N, 1>::from_fn(|i, _| Complex::new(re[(i, 1)], im[(i, 1)]));
        let br = SMatrix::<Complex<f64>, N, 1>::from_fn(|i, _| {
            (0..N).fold(Complex::new(0.0, 0.0), |acc, k| acc + rq[k] * f.b[(i, k)])
        });
        let rhs = rv + rq * f.sigma - br;
        let u = f.complex.solve(&rhs);
        let v = u * f.sigma - rq;
        (
            SMatrix::from_fn(|i, j| if j == 0 { u[i].re } else { v[i].re }),
            SMatrix::from_fn(|i, j| if j == 0 { u[i].im } else { v[i].im }),
        )
    }
}

/// A closure `f(t, x)` with a closure Jacobian `J(t, x)`, as an [`ImplicitSystem`] on `ℝ^R`.
#[derive(Clone, Copy, Debug)]
pub struct FnJacobianSystem<F, J>(pub F, pub J);

impl<F, J, const R: usize> OdeSystem<R, 1> for FnJacobianSystem<F, J>
where
    F: Fn(f64, &SMatrix<f64, R, 1>) -> SMatrix<f64, R, 1>,
{
    type Error = core::convert::Infallible;
    fn rhs(&self, t: f64, x: &SMatrix<f64, R, 1>) -> Result<SMatrix<f64, R, 1>, Self::Error> {
        Ok((self.0)(t, x))
    }
}

impl<F, J, const R: usize> ImplicitSystem<R, 1> for FnJacobianSystem<F, J>
where
    F: Fn(f64, &SMatrix<f64, R, 1>) -> SMatrix<f64, R, 1>,
    J: Fn(f64, &SMatrix<f64, R, 1>) -> SMatrix<f64, R, R>,
{
    type Jacobian = DenseJacobian<R>;
    fn jacobian(
        &self,
        t: f64,
        x: &SMatrix<f64, R, 1>,
        _fx: &SMatrix<f64, R, 1>,
        _stats: &mut Stats,
    ) -> Result<DenseJacobian<R>, Self::Error> {
        Ok(DenseJacobian((self.1)(t, x)))
    }
}

/// Any [`OdeSystem`] on `ℝ^R` with its Jacobian by forward differences (RADAU5's increments
/// `δⱼ = √(ε max(10⁻⁵, |xⱼ|))`, `R` evaluations of `f`).
#[derive(Clone, Copy, Debug)]
pub struct FiniteDifferences<S>(pub S);

impl<S: OdeSystem<R, 1>, const R: usize> OdeSystem<R, 1> for FiniteDifferences<S> {
    type Error = S::Error;
    fn rhs(&self, t: f64, x: &SMatrix<f64, R, 1>) -> Result<SMatrix<f64, R, 1>, S::Error> {
        self.0.rhs(t, x)
    }
}

/// The forward-difference increment of RADAU5 for a component of size `v`.
pub fn difference_step(v: f64) -> f64 {
    (f64::EPSILON * v.abs().max(1e-5)).sqrt()
}

impl<S: OdeSystem<R, 1>, const R: usize> ImplicitSystem<R, 1> for FiniteDifferences<S> {
    type Jacobian = DenseJacobian<R>;
    fn jacobian(
        &self,
        t: f64,
        x: &SMatrix<f64, R, 1>,
        fx: &SMatrix<f64, R, 1>,
        stats: &mut Stats,
    ) -> Result<DenseJacobian<R>, S::Error> {
        let mut j = SMatrix::<f64, R, R>::zeros();
        for k in 0..R {
            let delta = difference_step(x[k]);
            let mut xk = *x;
            xk[k] += delta;
            stats.rhs_evaluations += 1;
            let fk = self.0.rhs(t, &xk)?;
            j.set_column(k, &((fk - fx) / delta));
        }
        Ok(DenseJacobian(j))
    }
}

/// Options of [`integrate_radau5`]: tolerances, step limits and RADAU5's controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Radau5Params {
    /// Relative tolerance, in `(0, 1)` (mapped to `0.1 rtol^{2/3}` inside, as RADAU5 does);
    /// below [`MIN_RTOL`](crate::ode::MIN_RTOL) it is raised to that floor.
    pub rtol: f64,
    /// Absolute tolerance, `≥ 0`; below [`MIN_ATOL`](crate::ode::MIN_ATOL) it is raised to
    /// that floor.
    pub atol: f64,
    /// Largest step, `> 0` (may be `f64::INFINITY`).
    pub max_step: f64,
    /// First step; `None` for the automatic guess of the explicit method.
    pub initial_step: Option<f64>,
    /// Safety factor, in `(0, 1)`; Hairer uses 0.9.
    pub safety: f64,
    /// Smallest step-size ratio, in `(0, 1)`; Hairer uses 0.2.
    pub min_factor: f64,
    /// Largest step-size ratio, `> 1`; Hairer uses 8.
    pub max_factor: f64,
    /// Newton iterations per step before it is retried with a smaller step; Hairer uses 7.
    pub max_newton: u32,
    /// Gustafsson's predictive controller (Hairer's default) or the classical one.
    pub predictive: bool,
    /// The largest number of steps (accepted and rejected).
    pub max_steps: u64,
}

impl Radau5Params {
    /// RADAU5's defaults with the given tolerances.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Radau5Params {
            rtol,
            atol,
            max_step: f64::INFINITY,
            initial_step: None,
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 8.0,
            max_newton: 7,
            predictive: true,
            max_steps: 10_000_000,
        }
    }

    /// The settings the integrator runs with: these, with `rtol` raised to
    /// [`MIN_RTOL`](crate::ode::MIN_RTOL) and `atol` to [`MIN_ATOL`](crate::ode::MIN_ATOL)
    /// (the mapping to `atol'` uses the raised values).
    pub fn effective(&self) -> Self {
        Radau5Params {
            rtol: ode::rtol_floor(self.rtol),
            atol: ode::atol_floor(self.atol),
            ..*self
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`OptionsError`] naming the first invalid field.
    pub fn validate(&self) -> Result<(), OptionsError> {
        let checks = driver::step_control_checks(
            self.rtol,
            self.rtol > 0.0 && self.rtol.is_finite() && self.rtol < 1.0,
            self.atol,
            self.max_step,
            self.initial_step,
            self.safety,
            self.min_factor,
            self.max_factor,
        );
        let newton = (
            "max_newton",
            f64::from(self.max_newton),
            self.max_newton >= 2,
        );
        driver::first_invalid(checks.into_iter().chain([newton]))
    }
}

// Radau IIA (s = 3) constants, as in Hairer's RADAU5.
const SQ6: f64 = 2.449_489_742_783_178;
const C1: f64 = (4.0 - SQ6) / 10.0;
const C2: f64 = (4.0 + SQ6) / 10.0;
const C1M1: f64 = C1 - 1.0;
const C2M1: f64 = C2 - 1.0;
const C1MC2: f64 = C1 - C2;
const DD1: f64 = -(13.0 + 7.0 * SQ6) / 3.0;
const DD2: f64 = (-13.0 + 7.0 * SQ6) / 3.0;
const DD3: f64 = -1.0 / 3.0;
// T and T⁻¹ with T⁻¹ A⁻¹ T = diag(γ, [[α, −β], [β, α]]) (T's third row is (t31, 1, 0)).
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const T11: f64 = 9.123_239_487_089_294_279_2e-2;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const T12: f64 = -0.141_255_295_020_954_208_43;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const T13: f64 = -3.002_919_410_514_742_449_2e-2;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const T21: f64 = 0.241_717_932_707_107_018_96;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const T22: f64 = 0.204_129_352_293_799_931_99;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const T23: f64 = 0.382_942_112_757_261_937_79;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const T31: f64 = 0.966_048_182_615_092_936_19;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI11: f64 = 4.325_579_890_063_155_351_0;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI12: f64 = 0.339_199_251_815_809_869_54;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI13: f64 = 0.541_770_539_935_874_871_19;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI21: f64 = -4.178_718_591_551_904_727_3;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI22: f64 = -0.327_682_820_761_062_387_08;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI23: f64 = 0.476_623_554_500_550_451_96;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI31: f64 = -0.502_872_634_945_786_875_95;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI32: f64 = 2.571_926_949_855_605_429_2;
#[allow(clippy::excessive_precision)] // Hairer's published digits.
const TI33: f64 = -0.596_039_204_828_224_924_97;

/// `γ`, `α`, `β`: the real eigenvalue and the complex pair `α ± iβ` of `A⁻¹`.
fn eigenvalues() -> (f64, f64, f64) {
    let c81 = 81f64.cbrt();
    let c9 = 9f64.cbrt();
    let u1 = (6.0 + c81 - c9) / 30.0;
    let alph = (12.0 - c81 + c9) / 60.0;
    let beta = (c81 + c9) * 3f64.sqrt() / 60.0;
    let cno = alph * alph + beta * beta;
    (1.0 / u1, alph / cno, beta / cno)
}

/// `T⁻¹ z` for stage vectors.
fn to_w<const R: usize, const C: usize>(z: &[SMatrix<f64, R, C>; 3]) -> [SMatrix<f64, R, C>; 3] {
    [
        z[0] * TI11 + z[1] * TI12 + z[2] * TI13,
        z[0] * TI21 + z[1] * TI22 + z[2] * TI23,
        z[0] * TI31 + z[1] * TI32 + z[2] * TI33,
    ]
}

/// `T w`.
fn to_z<const R: usize, const C: usize>(w: &[SMatrix<f64, R, C>; 3]) -> [SMatrix<f64, R, C>; 3] {
    [
        w[0] * T11 + w[1] * T12 + w[2] * T13,
        w[0] * T21 + w[1] * T22 + w[2] * T23,
        w[0] * T31 + w[1],
    ]
}

/// The scaled RMS norm `√(1/n Σ (vᵢ/scᵢ)²)` over several vectors.
fn rms<const R: usize, const C: usize>(
    vs: &[&SMatrix<f64, R, C>],
    scal: &SMatrix<f64, R, C>,
) -> f64 {
    let mut sum = 0.0;
    for v in vs {
        for i in 0..R * C {
            let r = if v[i] == 0.0 { 0.0 } else { v[i] / scal[i] };
            sum += r * r;
        }
    }
    (sum / (vs.len() * R * C) as f64).sqrt()
}

/// One simplified-Newton correction: evaluates `f` at the stages `x + zᵢ` and returns `Δw`
/// (in the transformed variables).
#[allow(clippy::too_many_arguments)]
fn newton_correction<S, const R: usize, const C: usize>(
    sys: &S,
    t: f64,
    x: &SMatrix<f64, R, C>,
    h: f64,
    z: &[SMatrix<f64, R, C>; 3],
    w: &[SMatrix<f64, R, C>; 3],
    factors: &<S::Jacobian as ShiftedSystems<R, C>>::Factors,
    (fac1, alphn, betan): (f64, f64, f64),
    stats: &mut Stats,
) -> Result<[SMatrix<f64, R, C>; 3], OdeError<S::Error, R, C>>
where
    S: ImplicitSystem<R, C>,
{
    let f = [
        eval(sys, t + C1 * h, &(x + z[0]), stats)?,
        eval(sys, t + C2 * h, &(x + z[1]), stats)?,
        eval(sys, t + h, &(x + z[2]), stats)?,
    ];
    let g = to_w(&f);
    let r1 = g[0] - w[0] * fac1;
    let r2 = g[1] - w[1] * alphn + w[2] * betan;
    let r3 = g[2] - w[2] * alphn - w[1] * betan;
    let d1 = S::Jacobian::solve_real(factors, &r1);
    let (d2, d3) = S::Jacobian::solve_complex(factors, &r2, &r3);
    Ok([d1, d2, d3])
}

/// Integrates `ẋ = f(t, x)` with `steps` equal steps of Radau IIA, Newton iterated to
/// convergence (a fresh Jacobian each step), no error control: for measuring the order.
/// Returns the state at `t_end`.
///
/// # Errors
///
/// [`OdeError::Options`] for a non-positive number of steps or an invalid interval;
/// [`OdeError::Rhs`]; [`OdeError::NonFiniteState`] when Newton fails or the state is not finite.
pub fn integrate_radau5_fixed<S, const R: usize, const C: usize>(
    sys: &S,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    steps: u64,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: ImplicitSystem<R, C>,
{
    if steps == 0 {
        return Err(OdeError::Options(OptionsError::InvalidValue {
            name: "steps",
            value: 0.0,
        }));
    }
    validate_interval(t0, x0, t_end, &[][..]).map_err(OdeError::Options)?;
    let (gamma, alpha, beta) = eigenvalues();
    let h = (t_end - t0) / steps as f64;
    let shifts = (gamma / h, alpha / h, beta / h);
    let mut x = *x0;
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let fx = eval(sys, t, &x, stats)?;
        let jac = sys
            .jacobian(t, &x, &fx, stats)
            .map_err(|source| OdeError::Rhs { t, x, source })?;
        stats.jacobian_evaluations += 1;
        stats.decompositions += 1;
        let Some(factors) = jac.factor(shifts.0, shifts.1, shifts.2) else {
            return Err(OdeError::NonFiniteState { t, x });
        };
        let scal = x.map(|v| 1e-300 + 1e-15 * v.abs().max(1.0));
        let mut z = [SMatrix::zeros(); 3];
        let mut w = [SMatrix::zeros(); 3];
        let mut converged = false;
        for _ in 0..50 {
            let dw = newton_correction(sys, t, &x, h, &z, &w, &factors, shifts, stats)?;
            for i in 0..3 {
                w[i] += dw[i];
            }
            z = to_z(&w);
            let norm = rms(&[&dw[0], &dw[1], &dw[2]], &scal);
            if !norm.is_finite() {
                break;
            }
            if norm <= 1.0 {
                converged = true;
                break;
            }
        }
        let x_new = x + z[2];
        if !converged || !all_finite(&x_new) {
            return Err(OdeError::NonFiniteState { t: t + h, x: x_new });
        }
        x = x_new;
        stats.accepted += 1;
    }
    Ok(x)
}

/// Integrates `ẋ = f(t, x)` from `(t0, x0)` to `t_end` with RADAU5 (see the module docs) and
/// reports `x` at each of the sorted `output_times` from the collocation polynomial of the step
/// that contains it. The last step ends at `t_end` exactly. Returns the state at `t_end`.
///
/// # Errors
///
/// [`OdeError::Options`] for invalid arguments; [`OdeError::Rhs`] when `f` or the observer
/// fails; [`OdeError::NonFiniteState`]; [`OdeError::StepSizeUnderflow`] (also when Newton
/// fails to converge however short the step); [`OdeError::TooManySteps`].
#[allow(clippy::too_many_arguments)]
pub fn integrate_radau5<S, O, const R: usize, const C: usize>(
    sys: &S,
    params: &Radau5Params,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &[f64],
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: ImplicitSystem<R, C>,
    O: Observer<R, C, S::Error> + ?Sized,
{
    integrate_radau5_at(
        sys,
        params,
        t0,
        x0,
        t_end,
        output_times,
        None,
        observer,
        stats,
    )
}

/// [`integrate_radau5`] with any [`OutputTimes`]; with `resume = Some(next)` it continues a
/// run whose outputs up to `t0` were emitted (and checked) by the caller, from index `next`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_radau5_at<S, T, O, const R: usize, const C: usize>(
    sys: &S,
    params: &Radau5Params,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &T,
    resume: Option<usize>,
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: ImplicitSystem<R, C>,
    T: OutputTimes + ?Sized,
    O: Observer<R, C, S::Error> + ?Sized,
{
    params.validate().map_err(OdeError::Options)?;
    let mut stepper = Radau5Stepper::<S::Jacobian, R, C>::new(&params.effective());
    match driver::drive(
        sys,
        &mut stepper,
        t0,
        x0,
        t_end,
        output_times,
        resume,
        observer,
        stats,
    )? {
        End::Done(x) | End::Stopped { x, .. } => Ok(x),
    }
}

/// `10⁻³`: the Newton contraction below which the Jacobian is kept for the next step.
const THET: f64 = 0.001;

/// RADAU5 as a [`Stepper`]: its state between steps (the Jacobian and its factors, the
/// collocation polynomial of the last step, the Newton contraction, the predictive
/// controller's memory). See the module docs for the method.
struct Radau5Stepper<J: ShiftedSystems<R, C>, const R: usize, const C: usize> {
    params: Radau5Params,
    /// The mapped tolerances `rtol'`, `atol'`.
    rtol: f64,
    atol: f64,
    /// Newton's stopping tolerance κ.
    fnewt: f64,
    /// `γ`, `α`, `β` of `A⁻¹`.
    eig: (f64, f64, f64),
    /// `1/max_factor`, `1/min_factor`, `safety · (1 + 2 n_newton)`.
    facr: f64,
    facl: f64,
    cfac: f64,
    /// `f(t, x)` at the current point.
    f0: SMatrix<f64, R, C>,
    /// `scᵢ = atol' + rtol' |xᵢ|` at the current point.
    scal: SMatrix<f64, R, C>,
    jac: Option<J>,
    /// The Jacobian was evaluated at the current point.
    jac_current: bool,
    factors: Option<J::Factors>,
    /// The step size `factors` belong to (NaN: none).
    factored_h: f64,
    first: bool,
    reject: bool,
    /// The collocation polynomial of the last accepted step, of size `hold`, ending at
    /// `(t_old, x_old)`.
    cont: [SMatrix<f64, R, C>; 3],
    hold: f64,
    t_old: f64,
    x_old: SMatrix<f64, R, C>,
    faccon: f64,
    theta: f64,
    /// Gustafsson's memory: the last accepted step and its error.
    hacc: f64,
    erracc: f64,
    accepted_any: bool,
    /// The step size the controller proposes after the step just accepted.
    hnew: f64,
}

/// A rejected RADAU5 step retried with `h · factor`; the Jacobian is refreshed for it
/// (`θ = 1`) unless it is current.
fn rejected<E, const R: usize, const C: usize>(
    stats: &mut Stats,
    h: &mut f64,
    factor: f64,
    failure: Option<OdeError<E, R, C>>,
    reject: &mut bool,
    theta: &mut f64,
    jac_current: bool,
) -> Attempt<E, R, C> {
    stats.rejected += 1;
    *h *= factor;
    *reject = true;
    if !jac_current {
        *theta = 1.0;
    }
    Attempt::Rejected(failure)
}

/// The collocation polynomial of an accepted RADAU5 step of size `h` ending at `(t, x)`:
/// `x(t + s h) = x + s (c₁ + (s − c₂ + 1)(c₂ + (s − c₁ + 1) c₃))`, `s ∈ [−1, 0]`.
pub(crate) struct Collocation<const R: usize, const C: usize> {
    t: f64,
    h: f64,
    x: SMatrix<f64, R, C>,
    cont: [SMatrix<f64, R, C>; 3],
}

impl<const R: usize, const C: usize> Dense<R, C> for Collocation<R, C> {
    fn at(&self, s_abs: f64) -> SMatrix<f64, R, C> {
        let s = (s_abs - self.t) / self.h;
        let cont = &self.cont;
        self.x + (cont[0] + (cont[1] + cont[2] * (s - C1M1)) * (s - C2M1)) * s
    }
}

impl<J: ShiftedSystems<R, C>, const R: usize, const C: usize> Radau5Stepper<J, R, C> {
    fn new(params: &Radau5Params) -> Self {
        let rtol = 0.1 * params.rtol.powf(2.0 / 3.0);
        // RADAU5's `atol' = rtol' · atol/rtol` for `atol ≤ rtol`; beyond, `atol` is mapped as
        // `rtol` is (`rtol' · (atol/rtol)^{2/3} = 0.1 atol^{2/3}`), so that a tighter `rtol`
        // never loosens the absolute tolerance (RADAU5's ratio grows as `rtol^{-1/3}`).
        let ratio = params.atol / params.rtol;
        let atol = rtol * ratio.min(ratio.powf(2.0 / 3.0));
        let nit = params.max_newton;
        Radau5Stepper {
            params: *params,
            rtol,
            atol,
            fnewt: (10.0 * f64::EPSILON / rtol).max(0.03f64.min(rtol.sqrt())),
            eig: eigenvalues(),
            facr: 1.0 / params.max_factor,
            facl: 1.0 / params.min_factor,
            cfac: params.safety * (1.0 + 2.0 * f64::from(nit)),
            f0: SMatrix::zeros(),
            scal: SMatrix::zeros(),
            jac: None,
            jac_current: false,
            factors: None,
            factored_h: f64::NAN,
            first: true,
            reject: false,
            cont: [SMatrix::zeros(); 3],
            hold: f64::NAN,
            t_old: f64::NAN,
            x_old: SMatrix::zeros(),
            faccon: 1.0,
            theta: THET,
            hacc: f64::NAN,
            erracc: 1e-2,
            accepted_any: false,
            hnew: f64::NAN,
        }
    }
}

impl<S, J, const R: usize, const C: usize> Stepper<S, R, C> for Radau5Stepper<J, R, C>
where
    S: ImplicitSystem<R, C, Jacobian = J>,
    J: ShiftedSystems<R, C>,
{
    type Dense = Collocation<R, C>;

    fn max_steps(&self) -> u64 {
        self.params.max_steps
    }

    fn start(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &SMatrix<f64, R, C>,
        t_end: f64,
        stats: &mut Stats,
    ) -> Result<f64, OdeError<S::Error, R, C>> {
        self.f0 = eval(sys, t0, x0, stats)?;
        let h = match self.params.initial_step {
            Some(h) => h.min(self.params.max_step),
            None => ode::initial_step(
                sys,
                t0,
                x0,
                &self.f0,
                (self.rtol, self.atol, self.params.max_step),
                t_end - t0,
                stats,
            )?,
        }
        .min(t_end - t0);
        self.scal = x0.map(|v| self.atol + self.rtol * v.abs());
        self.hold = h;
        self.hacc = h;
        Ok(h)
    }

    fn attempt(
        &mut self,
        sys: &S,
        t: f64,
        x: &SMatrix<f64, R, C>,
        h: &mut f64,
        last: bool,
        t_end: f64,
        stats: &mut Stats,
    ) -> Result<Attempt<S::Error, R, C>, OdeError<S::Error, R, C>> {
        let uround = f64::EPSILON;
        let nit = self.params.max_newton;
        let safe = self.params.safety;
        let (gamma, alpha, beta) = self.eig;
        if !self.jac_current && (self.jac.is_none() || self.theta > THET) {
            self.jac = Some(
                sys.jacobian(t, x, &self.f0, stats)
                    .map_err(|source| OdeError::Rhs { t, x: *x, source })?,
            );
            stats.jacobian_evaluations += 1;
            self.jac_current = true;
            self.factored_h = f64::NAN;
        }
        let shifts = (gamma / *h, alpha / *h, beta / *h);
        if *h != self.factored_h {
            stats.decompositions += 1;
            self.factors = self
                .jac
                .as_ref()
                .and_then(|j| j.factor(shifts.0, shifts.1, shifts.2));
            self.factored_h = *h;
        }
        let Some(lu) = self.factors.as_ref() else {
            // A singular iteration matrix: retry with half the step.
            self.factored_h = f64::NAN;
            return Ok(rejected(
                stats,
                h,
                0.5,
                None,
                &mut self.reject,
                &mut self.theta,
                self.jac_current,
            ));
        };
        // Starting values: zero, or the previous collocation polynomial extrapolated.
        let mut z = [SMatrix::<f64, R, C>::zeros(); 3];
        if !self.first {
            let c3q = *h / self.hold;
            let c1q = C1 * c3q;
            let c2q = C2 * c3q;
            let cont = &self.cont;
            let p = |s: f64| cont[0] * s + (cont[1] + cont[2] * (s - C1M1)) * (s * (s - C2M1));
            z = [p(c1q), p(c2q), p(c3q)];
        }
        let mut w = to_w(&z);
        // Simplified Newton.
        self.faccon = self.faccon.max(uround).powf(0.8);
        self.theta = THET;
        let mut newt: u32 = 0;
        let mut dynold: f64 = 0.0;
        let mut thqold: f64 = 0.0;
        let mut retry: Option<(f64, Option<OdeError<S::Error, R, C>>)> = None;
        loop {
            if newt >= nit {
                retry = Some((0.5, None));
                break;
            }
            let dw = match newton_correction(sys, t, x, *h, &z, &w, lu, shifts, stats) {
                Ok(dw) => dw,
                Err(e) => {
                    retry = Some((0.5, Some(e)));
                    break;
                }
            };
            newt += 1;
            let dyno = rms(&[&dw[0], &dw[1], &dw[2]], &self.scal);
            if !dyno.is_finite() {
                retry = Some((0.5, None));
                break;
            }
            if newt > 1 && newt < nit {
                let thq = dyno / dynold;
                self.theta = if newt == 2 {
                    thq
                } else {
                    (thq * thqold).sqrt()
                };
                thqold = thq;
                if self.theta < 0.99 {
                    self.faccon = self.theta / (1.0 - self.theta);
                    let dyth =
                        self.faccon * dyno * self.theta.powi((nit - 1 - newt) as i32) / self.fnewt;
                    if dyth >= 1.0 {
                        let qnewt = dyth.clamp(1e-4, 20.0);
                        retry = Some((
                            0.8 * qnewt.powf(-1.0 / (4.0 + f64::from(nit - 1 - newt))),
                            None,
                        ));
                        break;
                    }
                } else {
                    retry = Some((0.5, None));
                    break;
                }
            }
            dynold = dyno.max(uround);
            for i in 0..3 {
                w[i] += dw[i];
            }
            z = to_z(&w);
            if self.faccon * dyno <= self.fnewt {
                break;
            }
        }
        if let Some((factor, failure)) = retry {
            return Ok(rejected(
                stats,
                h,
                factor,
                failure,
                &mut self.reject,
                &mut self.theta,
                self.jac_current,
            ));
        }
        // Error estimate.
        let e_rhs = (z[0] * DD1 + z[1] * DD2 + z[2] * DD3) / *h;
        let mut e = J::solve_real(lu, &(self.f0 + e_rhs));
        let mut err = rms(&[&e], &self.scal).max(1e-10);
        let mut failure = None;
        if err >= 1.0 && (self.first || self.reject) {
            match eval(sys, t, &(x + e), stats) {
                Ok(f1) => {
                    e = J::solve_real(lu, &(f1 + e_rhs));
                    err = rms(&[&e], &self.scal).max(1e-10);
                }
                Err(error) => {
                    failure = Some(error);
                    err = f64::INFINITY;
                }
            }
        }
        if !err.is_finite() {
            let factor = self.params.min_factor;
            return Ok(rejected(
                stats,
                h,
                factor,
                failure,
                &mut self.reject,
                &mut self.theta,
                self.jac_current,
            ));
        }
        let fac = safe.min(self.cfac / f64::from(newt + 2 * nit));
        let mut quot = self.facr.max(self.facl.min(err.powf(0.25) / fac));
        let mut hnew = *h / quot;
        if err < 1.0 {
            // Accepted.
            stats.accepted += 1;
            self.first = false;
            if self.params.predictive {
                if self.accepted_any {
                    let facgus = (self.hacc / *h) * (err * err / self.erracc).powf(0.25) / safe;
                    let facgus = self.facr.max(self.facl.min(facgus));
                    quot = quot.max(facgus);
                    hnew = *h / quot;
                }
                self.hacc = *h;
                self.erracc = err.max(1e-2);
            }
            self.accepted_any = true;
            let x_new = x + z[2];
            let t_new = if last { t_end } else { t + *h };
            if !all_finite(&x_new) {
                return Err(OdeError::NonFiniteState { t: t_new, x: x_new });
            }
            self.cont[0] = (z[1] - z[2]) / C2M1;
            let ak = (z[0] - z[1]) / C1MC2;
            let acont3 = (ak - z[0] / C1) / C2;
            self.cont[1] = (ak - self.cont[0]) / C1M1;
            self.cont[2] = self.cont[1] - acont3;
            self.hold = *h;
            self.t_old = t_new;
            self.x_old = x_new;
            self.hnew = hnew;
            Ok(Attempt::Accepted { t_new, x_new })
        } else {
            // Rejected.
            stats.rejected += 1;
            self.reject = true;
            *h = if self.first { *h * 0.1 } else { hnew };
            if !self.jac_current {
                self.theta = 1.0;
            }
            Ok(Attempt::Rejected(None))
        }
    }

    fn dense(
        &mut self,
        _sys: &S,
        _stats: &mut Stats,
    ) -> Result<Collocation<R, C>, OdeError<S::Error, R, C>> {
        Ok(Collocation {
            t: self.t_old,
            h: self.hold,
            x: self.x_old,
            cont: self.cont,
        })
    }

    fn advance(
        &mut self,
        sys: &S,
        t: f64,
        x: &SMatrix<f64, R, C>,
        h: &mut f64,
        stats: &mut Stats,
    ) -> Result<bool, OdeError<S::Error, R, C>> {
        self.scal = x.map(|v| self.atol + self.rtol * v.abs());
        self.f0 = eval(sys, t, x, stats)?;
        self.jac_current = false;
        let mut hnew = self.hnew.min(self.params.max_step);
        if self.reject {
            hnew = hnew.min(*h);
        }
        self.reject = false;
        let qt = hnew / *h;
        if !(self.theta <= THET && (1.0..=1.2).contains(&qt)) {
            *h = hnew;
        }
        Ok(false)
    }
}
