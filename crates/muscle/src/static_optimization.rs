//! Static optimization (as OpenSim's `StaticOptimization` tool): at one state of a motion, the
//! activations that produce the joint torques the motion needs while minimizing `Σᵢ aᵢᵖ`
//! (`p = 2` by default; OpenSim's `activation_exponent`).
//!
//! With rigid tendons of the De Groote family the tendon force is affine in the activation at a
//! given `(q, q̇)`: `Fᵢ(aᵢ) = Pᵢ + Aᵢ aᵢ` with the passive and damping part `Pᵢ = Fᵢ(0)` and the
//! active part `Aᵢ = Fᵢ(1) − Fᵢ(0) = Fᴹ_max f̃ᴹ_act f̃ᴹ_v cos α_opt`. One reserve actuator per
//! joint adds `ρ uⱼ` (`ρ` its optimal torque, N·m) where the muscles fall short, and costs as
//! OpenSim's reserves do, `|uⱼ|ᵖ`. The problem is the convex programme
//!
//! `min (1/p) (Σᵢ aᵢᵖ + Σⱼ |uⱼ|ᵖ)` subject to `Σᵢ rᵢ (Pᵢ + Aᵢ aᵢ) + ρ u = τ`, `0 ≤ aᵢ ≤ 1`,
//!
//! that is `min Σₖ φₖ(zₖ)` subject to `B z = b` with `z = (a, u)`, `B = [R diag(A) | ρ I]` and
//! `b = τ − R P`. It is solved through its dual: for multipliers `λ ∈ ℝᴺ` and `s = Bᵀλ` the
//! minimizer is `zₖ = (φₖ′)⁻¹(sₖ)`: `aᵢ = clamp(sᵢ^{1/(p−1)}, 0, 1)` (0 for `sᵢ ≤ 0`) and
//! `uⱼ = sign(sⱼ) |sⱼ|^{1/(p−1)}`, and `λ` maximizes the concave dual
//! `D(λ) = bᵀλ − Σₖ (sₖ zₖ − φₖ(zₖ))`, whose gradient is `b − B z` and whose negative Hessian
//! is `B diag(dz/ds) Bᵀ`. Newton steps on it with backtracking on `D`; where the line search
//! has to cut a step below a quarter, a sweep of exact coordinate ascent (each residual `rⱼ`
//! set to zero in `λⱼ` by bisection) follows. For `p = 2`, `z` is piecewise linear in `s` and a
//! finite number of active-set changes suffice. For `p > 2` a muscle that is just switching on
//! has `a = s^{1/(p−1)}` so steep that adjacent floats of `λ` can straddle the optimum: the
//! solver then stops at `λ`'s resolution and gives the torque left over (at most 10⁻⁶ of the
//! problem's scale, typically 10⁻¹⁰ N·m) to the reserves, so the torque is always met.
//!
//! The optimality (KKT) conditions, which the tests check: with `λ` recovered from the
//! reserves, `ρ λⱼ = sign(uⱼ) |uⱼ|^{p−1}`, every muscle strictly between its bounds has
//! `aᵢ^{p−1} = (Bᵀλ)ᵢ`, one at 0 has `(Bᵀλ)ᵢ ≤ 0` and one at 1 has `(Bᵀλ)ᵢ ≥ 1`.

use nalgebra::{SMatrix, SVector};

use armdyn_runtime::ArmDynamics;

use crate::arm::{MuscleArmError, MuscleDrivenArm};
use crate::paths::MusclePath;

/// Options of [`MuscleDrivenArm::static_optimization`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticOptimization {
    /// The reserve actuators' optimal torque ρ, N·m (> 0; 1 by default, so a reserve torque of
    /// 1 N·m costs as much as one fully active muscle).
    pub reserve_optimal_torque: f64,
    /// The largest number of Newton iterations (100 by default; a few are typical).
    pub max_iterations: usize,
    /// The exponent `p` of the cost `Σ aᵢᵖ` (> 1 and at most 100; 2 by default).
    pub exponent: f64,
}

impl Default for StaticOptimization {
    fn default() -> Self {
        StaticOptimization {
            reserve_optimal_torque: 1.0,
            max_iterations: 100,
            exponent: 2.0,
        }
    }
}

/// The solution at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticSolution<const N: usize, const K: usize> {
    /// Activations `aᵢ ∈ [0, 1]`.
    pub activations: SVector<f64, K>,
    /// Tendon forces `Fᵢ(aᵢ)`, N.
    pub forces: SVector<f64, K>,
    /// The muscles' joint torques `Σᵢ rᵢ Fᵢ`, N·m.
    pub muscle_torque: SVector<f64, N>,
    /// The reserve torques `ρ uⱼ`, N·m: what the muscles could not produce.
    pub reserve_torque: SVector<f64, N>,
    /// The objective `Σᵢ aᵢᵖ + Σⱼ |uⱼ|ᵖ`.
    pub cost: f64,
    /// Newton iterations taken.
    pub iterations: usize,
}

/// Why static optimization failed at a state.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StaticOptimizationError {
    /// The muscles' forces are undefined at the state.
    #[error(transparent)]
    Muscles(#[from] MuscleArmError),
    /// An invalid option.
    #[error("the reserve optimal torque {0} N·m is not positive and finite")]
    Reserve(f64),
    /// An exponent outside `(1, 100]`.
    #[error(
        "the activation exponent {0} is not in (1, 100] (p = 1 has no unique solution; 2 is OpenSim's default)"
    )]
    Exponent(f64),
    /// A muscle whose force is not affine in its activation (Thelen 2003).
    #[error(
        "muscle {index} ({name}): static optimization needs forces affine in the activation (De Groote 2016); its family is Thelen 2003"
    )]
    NotAffine {
        /// 0-based index of the muscle.
        index: usize,
        /// Its name.
        name: String,
    },
    /// A required torque that is not a finite number.
    #[error("the required torque of joint {joint} is not finite ({value})")]
    Torque {
        /// 0-based joint index.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// The Newton matrix `ρ² I + Σ B_F B_Fᵀ` could not be factored (moment arms or forces so
    /// large that it overflows).
    #[error(
        "static optimization: the moment arms and forces are too large to solve for (the Newton matrix is not positive definite in double precision)"
    )]
    IllConditioned,
    /// The iteration limit was reached (not expected for a well-scaled problem).
    #[error("static optimization did not converge in {0} iterations")]
    NoConvergence(usize),
}

/// The root of a function `r` that decreases in `x`, from `x0`: a bracket found by doubling
/// steps, then bisection to adjacent floats (`x0` when `r(x0) = 0` or no bracket is found).
/// Most sweeps of the primal coordinate descent that takes over from a stalled dual solve.
const PRIMAL_SWEEPS: usize = 20_000;

fn coordinate_root(x0: f64, r: impl Fn(f64) -> f64) -> f64 {
    let r0 = r(x0);
    if r0 == 0.0 || !r0.is_finite() {
        return x0;
    }
    // r decreases: a positive residual needs a larger x.
    let dir = r0.signum();
    let mut step = 1e-12 * (1.0 + x0.abs());
    let (mut lo, mut hi) = (x0, x0);
    let mut found = false;
    for _ in 0..200 {
        let x = x0 + dir * step;
        if r(x).signum() != dir {
            if dir > 0.0 {
                hi = x
            } else {
                lo = x
            }
            found = true;
            break;
        }
        if dir > 0.0 {
            lo = x
        } else {
            hi = x
        }
        step *= 2.0;
    }
    if !found {
        return x0;
    }
    // Invariant: r(lo) > 0 ≥ r(hi) (lo < hi).
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if r(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    if r(lo).abs() < r(hi).abs() { lo } else { hi }
}

impl<A, P, const N: usize, const K: usize> MuscleDrivenArm<A, P, N, K>
where
    P: MusclePath<N>,
{
    /// The activations that produce `τ` at `(q, q̇)` with the least `Σ aᵖ` (see the module
    /// docs), rigid tendons.
    ///
    /// # Errors
    ///
    /// Muscles without force at the state, a non-finite `τ`, a bad option, a Thelen 2003
    /// muscle, or no convergence.
    pub fn static_optimization(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        options: &StaticOptimization,
    ) -> Result<StaticSolution<N, K>, StaticOptimizationError> {
        let rho = options.reserve_optimal_torque;
        if !(rho.is_finite() && rho > 0.0) {
            return Err(StaticOptimizationError::Reserve(rho));
        }
        if let Some(joint) = tau.iter().position(|t| !t.is_finite()) {
            return Err(StaticOptimizationError::Torque {
                joint,
                value: tau[joint],
            });
        }
        let p = options.exponent;
        if !(p.is_finite() && p > 1.0 && p <= 100.0) {
            return Err(StaticOptimizationError::Exponent(p));
        }
        if let Some(index) = self
            .muscles
            .iter()
            .position(|m| !m.model.affine_in_activation())
        {
            return Err(StaticOptimizationError::NotAffine {
                index,
                name: self.muscles[index].name.clone(),
            });
        }
        let passive = self.rigid_tendon_forces(q, qd, &SVector::zeros())?;
        let full = self.rigid_tendon_forces(q, qd, &SVector::repeat(1.0))?;
        let gain = full.forces - passive.forces;
        // B = [R diag(A) | ρ I]; b = τ − R P.
        let muscles_b: SMatrix<f64, N, K> =
            SMatrix::from_fn(|j, i| passive.moment_arms[(j, i)] * gain[i]);
        let b = tau - passive.torque;
        let scale = 1.0 + b.amax() + muscles_b.amax() + rho;
        let e = 1.0 / (p - 1.0);
        // z(s) = (φ′)⁻¹(s) and dz/ds, for a muscle (bounded) and a reserve (free).
        let muscle = |s: f64| -> (f64, f64) {
            if s <= 0.0 {
                (0.0, 0.0)
            } else if s >= 1.0 {
                (1.0, 0.0)
            } else {
                let a = s.powf(e);
                (a, e * a / s)
            }
        };
        let reserve = |s: f64| -> (f64, f64) {
            let m = s.abs();
            if m == 0.0 {
                // dz/ds at 0: 0 for p < 2, 1 for p = 2, unbounded for p > 2 (capped).
                (
                    0.0,
                    if p == 2.0 {
                        1.0
                    } else if p < 2.0 {
                        0.0
                    } else {
                        1e12
                    },
                )
            } else {
                let u = m.powf(e);
                (s.signum() * u, (e * u / m).min(1e12))
            }
        };
        let solve = |lambda: &SVector<f64, N>| -> (SVector<f64, K>, SVector<f64, N>) {
            let s = muscles_b.transpose() * lambda;
            (s.map(|s| muscle(s).0), lambda.map(|l| reserve(rho * l).0))
        };
        let phi = |z: f64| z.abs().powf(p) / p;
        // D(λ) = bᵀλ − Σ (s z − φ(z)).
        let dual = |lambda: &SVector<f64, N>| -> f64 {
            let s = muscles_b.transpose() * lambda;
            let (a, u) = solve(lambda);
            let muscles: f64 = s.iter().zip(a.iter()).map(|(s, z)| s * z - phi(*z)).sum();
            let reserves: f64 = lambda
                .iter()
                .zip(u.iter())
                .map(|(l, z)| rho * l * z - phi(*z))
                .sum();
            b.dot(lambda) - muscles - reserves
        };
        let cost = |a: &SVector<f64, K>, u: &SVector<f64, N>| -> f64 {
            a.iter().chain(u.iter()).map(|z| z.abs().powf(p)).sum()
        };
        // The solution at activations `a` and reserves `u` (reserve torques ρu).
        let solution = |a: SVector<f64, K>, u: SVector<f64, N>, iterations: usize| {
            let forces = passive.forces + gain.component_mul(&a);
            StaticSolution {
                activations: a,
                forces,
                muscle_torque: passive.moment_arms * forces,
                reserve_torque: u * rho,
                cost: cost(&a, &u),
                iterations,
            }
        };
        // Where Newton's method on the dual stalls (expensive reserves at a high exponent make
        // the reserves' multipliers huge and the dual flat), the primal problem with the
        // reserves eliminated, u = (b − B a)/ρ: min over a ∈ [0, 1]ᴷ of
        // f(a) = Σ aᵢᵖ + Σ |uⱼ|ᵖ, by exact coordinate descent from Newton's last activations
        // (f is strictly convex, ∂f/∂aᵢ = p aᵢᵖ⁻¹ − (p/ρ) Σⱼ Bⱼᵢ sgn(uⱼ)|uⱼ|ᵖ⁻¹ increases in aᵢ,
        // and its root in [0, 1] is found by bisection). The torque is met by construction;
        // `None` unless the projected gradient vanishes to 10⁻⁸ of its scale.
        let primal = |mut a: SVector<f64, K>| -> Option<StaticSolution<N, K>> {
            let weights = |a: &SVector<f64, K>| {
                ((b - muscles_b * a) / rho).map(|x| x.signum() * x.abs().powf(p - 1.0))
            };
            let gradient = |a: &SVector<f64, K>, i: usize| -> f64 {
                p * a[i].max(0.0).powf(p - 1.0) - p / rho * muscles_b.column(i).dot(&weights(a))
            };
            for _ in 0..PRIMAL_SWEEPS {
                let mut change: f64 = 0.0;
                for i in 0..K {
                    let at = |x: f64| {
                        let mut t = a;
                        t[i] = x;
                        gradient(&t, i)
                    };
                    let next = if at(0.0) >= 0.0 {
                        0.0
                    } else if at(1.0) <= 0.0 {
                        1.0
                    } else {
                        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
                        loop {
                            let mid = 0.5 * (lo + hi);
                            if mid <= lo || mid >= hi {
                                break;
                            }
                            if at(mid) > 0.0 { hi = mid } else { lo = mid }
                        }
                        0.5 * (lo + hi)
                    };
                    change = change.max((next - a[i]).abs());
                    a[i] = next;
                }
                if change <= 4.0 * f64::EPSILON {
                    break;
                }
            }
            let w = weights(&a);
            let g_scale = p * (1.0 + muscles_b.amax() * w.amax() / rho);
            let stationary = (0..K).all(|i| {
                let g = gradient(&a, i);
                let tol = 1e-8 * g_scale;
                if a[i] <= 0.0 {
                    g >= -tol
                } else if a[i] >= 1.0 {
                    g <= tol
                } else {
                    g.abs() <= tol
                }
            });
            let u = (b - muscles_b * a) / rho;
            (stationary && a.iter().chain(u.iter()).all(|x| x.is_finite()))
                .then(|| solution(a, u, options.max_iterations))
        };
        // Start from the multipliers of p = 2 without bounds, (ρ² I + B Bᵀ)⁻¹ b.
        let start =
            SMatrix::<f64, N, N>::identity() * (rho * rho) + muscles_b * muscles_b.transpose();
        let mut lambda = match start.cholesky() {
            Some(f) => f.solve(&b),
            None => SVector::zeros(),
        };
        for iteration in 0..options.max_iterations {
            let (a, u) = solve(&lambda);
            let residual = b - muscles_b * a - u * rho;
            if residual.amax() <= 1e-12 * scale {
                return Ok(solution(a, u, iteration));
            }
            // J = Σᵢ (daᵢ/dsᵢ) Bᵢ Bᵢᵀ + ρ² diag(duⱼ/dsⱼ), with a ridge where it is singular.
            let s = muscles_b.transpose() * lambda;
            let mut jac = SMatrix::<f64, N, N>::zeros();
            for j in 0..N {
                jac[(j, j)] = rho * rho * reserve(rho * lambda[j]).1;
            }
            for i in 0..K {
                let d = muscle(s[i]).1;
                if d > 0.0 {
                    let col = muscles_b.column(i);
                    jac += col * col.transpose() * d;
                }
            }
            let ridge = 1e-14 * (1.0 + jac.trace());
            for j in 0..N {
                jac[(j, j)] += ridge;
            }
            let Some(factor) = jac.cholesky() else {
                return Err(StaticOptimizationError::IllConditioned);
            };
            let step = factor.solve(&residual);
            // Backtracking: accept a step that raises D (Armijo) or, where D no longer
            // changes above its rounding near the optimum, one that shrinks the residual.
            let (d0, slope) = (dual(&lambda), residual.dot(&step));
            let residual_at = |l: &SVector<f64, N>| {
                let (a, u) = solve(l);
                (b - muscles_b * a - u * rho).amax()
            };
            let r0 = residual.amax();
            let mut t = 1.0;
            while t > 1e-12 {
                let next = lambda + step * t;
                if dual(&next) >= d0 + 1e-4 * t * slope
                    || (r0 <= 1e-8 * scale && residual_at(&next) < 0.9 * r0)
                {
                    break;
                }
                t *= 0.5;
            }
            let mut next = lambda + step * t;
            if t < 0.25 {
                // Newton's model is poor here (for p > 2 a muscle's a = s^{1/(p−1)} has an
                // unbounded slope where it switches on, and muscles that switch between their
                // bounds make the dual nearly piecewise linear): after the damped step, one
                // sweep of exact coordinate ascent, each rⱼ(λ) = 0 solved in λⱼ by bracketing
                // and bisection (rⱼ decreases in λⱼ).
                for j in 0..N {
                    next[j] = coordinate_root(next[j], |x| {
                        let mut l = next;
                        l[j] = x;
                        let (a, u) = solve(&l);
                        (b - muscles_b * a - u * rho)[j]
                    });
                }
            }
            let ulps = (next - lambda)
                .iter()
                .zip(lambda.iter())
                .all(|(d, l)| d.abs() <= 8.0 * f64::EPSILON * l.abs());
            if next == lambda || ulps {
                // No representable progress. For p > 2 a muscle at its switching point has
                // a = s^{1/(p−1)} so steep that adjacent floats of λ straddle the optimum; the
                // torque left over (at most 10⁻⁶ of the problem's scale) goes to the reserves,
                // so that the torque is met exactly.
                if r0 <= 1e-6 * scale {
                    return Ok(solution(a, u + residual / rho, iteration));
                }
                return primal(a).ok_or(StaticOptimizationError::NoConvergence(iteration));
            }
            lambda = next;
        }
        primal(solve(&lambda).0).ok_or(StaticOptimizationError::NoConvergence(
            options.max_iterations,
        ))
    }

    /// [`static_optimization`](Self::static_optimization) for the torque that the motion
    /// `(q, q̇, q̈)` needs: `τ = M q̈ + C + G + D − τ_ext`.
    ///
    /// # Errors
    ///
    /// As [`static_optimization`](Self::static_optimization).
    pub fn static_optimization_of_motion(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        external: &SVector<f64, N>,
        options: &StaticOptimization,
    ) -> Result<StaticSolution<N, K>, StaticOptimizationError>
    where
        A: ArmDynamics<f64, N>,
    {
        let tau = self.skeleton.inverse_dynamics(q, qd, qdd) - external;
        self.static_optimization(q, qd, &tau, options)
    }
}
