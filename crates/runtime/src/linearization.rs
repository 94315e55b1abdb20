//! The linearization `δẋ ≈ A δx + B δτ` of the state equation `ẋ = f(x, τ)`, `x = (q, q̇)`,
//! for arms whose number of joints is known only at run time (for example from evaluated
//! symbolic derivatives), and the modes of `A`.
//!
//! From inverse dynamics `τ = ID(q, q̇, q̈) = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)`:
//!
//! * `q̈ = M⁻¹ (τ − C − G − D)` at the operating point;
//! * `∂q̈/∂q = −M⁻¹ ∂ID/∂q`, `∂q̈/∂q̇ = −M⁻¹ ∂ID/∂q̇`, `∂q̈/∂τ = M⁻¹`, the partial derivatives
//!   of `ID` taken at that `q̈` (implicit differentiation of `τ = ID(q, q̇, FD(q, q̇, τ))`);
//! * `A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`, `B = [[0], [M⁻¹]]` ([`state_space`]).
//!
//! `M` is factored once ([`linalg::cholesky`]) and every product with `M⁻¹` is a solve with
//! that factor. Every input and every result is checked to be finite before it reaches a
//! factorization or the eigenvalue iteration, which would otherwise produce garbage or (the
//! QR iteration of the Schur decomposition) never end; the error names the quantity and entry.
//!
//! Unlike the rest of the crate, these functions allocate: their matrices are `DMatrix`.

use core::fmt;

use nalgebra::storage::Storage;
use nalgebra::{DMatrix, DVector, Dim, Matrix, Schur};

use crate::derivatives::state_space;
use crate::linalg;

/// Why a linearization or its modes could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum LinearizationError {
    /// An entry of a quantity is NaN or infinite.
    NonFinite {
        /// The quantity, e.g. `"the mass matrix M"` or `"q̈ = M⁻¹ (τ − C − G − D)"`.
        quantity: &'static str,
        /// The 0-based row of the entry.
        row: usize,
        /// The 0-based column of the entry (`None` for a vector).
        column: Option<usize>,
        /// The entry.
        value: f64,
    },
    /// A vector or matrix does not have the size of the others.
    Shape {
        /// The quantity.
        quantity: &'static str,
        /// Its rows and columns.
        got: (usize, usize),
        /// The rows and columns it should have.
        expected: (usize, usize),
    },
    /// The mass matrix is not positive definite; its Cholesky factorization broke down at the
    /// 0-based column `pivot`.
    NotPositiveDefinite {
        /// The column at which the factorization broke down.
        pivot: usize,
    },
    /// The eigenvalue iteration did not converge within the iteration bound.
    NoConvergence {
        /// The bound.
        iterations: usize,
    },
}

impl fmt::Display for LinearizationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinearizationError::NonFinite {
                quantity,
                row,
                column,
                value,
            } => {
                write!(f, "{quantity} is not finite: entry ")?;
                match column {
                    Some(c) => write!(f, "({}, {})", row + 1, c + 1)?,
                    None => write!(f, "{}", row + 1)?,
                }
                write!(f, " is {value}")
            }
            LinearizationError::Shape {
                quantity,
                got,
                expected,
            } => write!(
                f,
                "{quantity} is {}×{}, expected {}×{}",
                got.0, got.1, expected.0, expected.1
            ),
            LinearizationError::NotPositiveDefinite { pivot } => write!(
                f,
                "the mass matrix M is not positive definite (Cholesky pivot {} is not positive \
                 and finite)",
                pivot + 1
            ),
            LinearizationError::NoConvergence { iterations } => write!(
                f,
                "the eigenvalues of A did not converge in {iterations} QR iterations"
            ),
        }
    }
}

impl std::error::Error for LinearizationError {}

/// Checks that every entry of `m` is finite; the error names `quantity` and the first bad
/// entry (row by row). `vector` reports entries by row only.
fn check_finite<R: Dim, C: Dim, S: Storage<f64, R, C>>(
    quantity: &'static str,
    m: &Matrix<f64, R, C, S>,
    vector: bool,
) -> Result<(), LinearizationError> {
    for row in 0..m.nrows() {
        for column in 0..m.ncols() {
            let value = m[(row, column)];
            if !value.is_finite() {
                return Err(LinearizationError::NonFinite {
                    quantity,
                    row,
                    column: (!vector).then_some(column),
                    value,
                });
            }
        }
    }
    Ok(())
}

fn check_shape<R: Dim, C: Dim, S: Storage<f64, R, C>>(
    quantity: &'static str,
    m: &Matrix<f64, R, C, S>,
    expected: (usize, usize),
) -> Result<(), LinearizationError> {
    if m.shape() == expected {
        Ok(())
    } else {
        Err(LinearizationError::Shape {
            quantity,
            got: m.shape(),
            expected,
        })
    }
}

/// Forward dynamics at one state, with the mass matrix factored once for the linearization.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPoint {
    /// The Cholesky factor `L` of `M = L Lᵀ`.
    factor: DMatrix<f64>,
    /// `q̈ = M⁻¹ (τ − C − G − D)`.
    qdd: DVector<f64>,
}

impl OperatingPoint {
    /// Factors `M` and solves `M q̈ = τ − bias` with the bias forces `bias = C + G + D`.
    ///
    /// # Errors
    ///
    /// [`LinearizationError::NonFinite`] if an entry of `M`, `bias`, `τ` or the resulting
    /// `q̈` is not finite (overflow: the state or the torques are too large),
    /// [`LinearizationError::NotPositiveDefinite`] if `M` is not positive definite,
    /// [`LinearizationError::Shape`] if the sizes do not agree.
    pub fn new(
        mass_matrix: &DMatrix<f64>,
        bias: &DVector<f64>,
        tau: &DVector<f64>,
    ) -> Result<Self, LinearizationError> {
        let n = mass_matrix.nrows();
        check_shape("the mass matrix M", mass_matrix, (n, n))?;
        check_shape("the bias C + G + D", bias, (n, 1))?;
        check_shape("the torques τ", tau, (n, 1))?;
        check_finite("the mass matrix M", mass_matrix, false)?;
        check_finite("the bias C + G + D", bias, true)?;
        check_finite("the torques τ", tau, true)?;
        let rhs = tau - bias;
        check_finite("τ − C − G − D", &rhs, true)?;
        let factor = linalg::cholesky(mass_matrix)
            .map_err(|e| LinearizationError::NotPositiveDefinite { pivot: e.pivot })?;
        let qdd = linalg::cholesky_solve(&factor, &rhs);
        check_finite("q̈ = M⁻¹ (τ − C − G − D)", &qdd, true)?;
        Ok(OperatingPoint { factor, qdd })
    }

    /// The accelerations `q̈ = M⁻¹ (τ − C − G − D)` at the operating point.
    pub fn qdd(&self) -> &DVector<f64> {
        &self.qdd
    }

    /// `M⁻¹ b`, by the factor of `M`.
    pub fn solve(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        linalg::cholesky_solve(&self.factor, b)
    }

    /// The state-space matrices `(A, B)` from the partial derivatives of inverse dynamics at
    /// `(q, q̇, q̈)` with this operating point's `q̈`: `A = [[0, I], [−M⁻¹ ∂τ/∂q,
    /// −M⁻¹ ∂τ/∂q̇]]` (2n × 2n), `B = [[0], [M⁻¹]]` (2n × n).
    ///
    /// # Errors
    ///
    /// [`LinearizationError::NonFinite`] if an entry of `∂τ/∂q`, `∂τ/∂q̇` or of `A` or `B` is
    /// not finite, [`LinearizationError::Shape`] if a matrix is not n × n.
    pub fn state_space(
        &self,
        dtau_dq: &DMatrix<f64>,
        dtau_dqd: &DMatrix<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), LinearizationError> {
        let n = self.factor.nrows();
        check_shape("∂τ/∂q", dtau_dq, (n, n))?;
        check_shape("∂τ/∂q̇", dtau_dqd, (n, n))?;
        check_finite("∂τ/∂q", dtau_dq, false)?;
        check_finite("∂τ/∂q̇", dtau_dqd, false)?;
        let (a, b) = state_space(
            &-self.solve(dtau_dq),
            &-self.solve(dtau_dqd),
            &self.solve(&DMatrix::identity(n, n)),
        );
        check_finite("A", &a, false)?;
        check_finite("B", &b, false)?;
        Ok((a, b))
    }
}

/// What an eigenvalue `λ` of `A` says about the motion near the operating point: the
/// linearized motion contains the mode `e^(λt)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeKind {
    /// `Re λ > 0`: grows as `e^(rate·t)`, doubling every `ln 2 / rate` seconds.
    Unstable {
        /// `Re λ` in 1/s.
        rate: f64,
    },
    /// `Re λ = 0`, `Im λ ≠ 0`: an undamped oscillation at `ω = |Im λ|` rad/s.
    Oscillation {
        /// `|Im λ|` in rad/s.
        omega: f64,
    },
    /// `Re λ < 0`: decays as `e^(−t/time_constant)` (oscillating if `Im λ ≠ 0`).
    Decaying {
        /// `−1 / Re λ` in s.
        time_constant: f64,
    },
    /// `λ = 0`: neutral (a free coordinate or a rigid-body mode).
    Neutral,
}

/// One eigenvalue of `A`, with round-off zeros set to zero, and its kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// `Re λ` in 1/s.
    pub re: f64,
    /// `Im λ` in rad/s.
    pub im: f64,
    /// What it means for the motion.
    pub kind: ModeKind,
}

impl ModeKind {
    /// The time in s for an unstable mode to double, `ln 2 / rate`.
    pub fn doubling_time(&self) -> Option<f64> {
        match self {
            ModeKind::Unstable { rate } => Some(core::f64::consts::LN_2 / rate),
            _ => None,
        }
    }

    /// The period in s of an oscillation, `2π / ω`.
    pub fn period(&self) -> Option<f64> {
        match self {
            ModeKind::Oscillation { omega } => Some(core::f64::consts::TAU / omega),
            _ => None,
        }
    }
}

/// The bound on the QR iterations of the Schur decomposition in [`modes`].
pub const MAX_EIGEN_ITERATIONS: usize = 10_000;

/// The eigenvalues of the square matrix `a`, sorted by decreasing real, then imaginary part,
/// and classified ([`ModeKind`]).
///
/// Parts within `4√ε · max(1, max |λ|) ≈ 6·10⁻⁸ · max(1, max |λ|)` of zero count as zero:
/// round-off of the iteration, and of the entries of `A`, which moves a double zero eigenvalue
/// with a Jordan block (what every joint without stiffness gives, `A = [[0, 1], [0, 0]]` in its
/// coordinates) by `O(√(ε ‖A‖))`, not `O(ε)`.
/// `a` is scaled by a power of two near its largest entry before the real Schur decomposition
/// (exact, and it keeps the iteration's products from overflowing); the eigenvalues are scaled
/// back.
///
/// # Errors
///
/// [`LinearizationError::NonFinite`] if an entry of `a` (or an eigenvalue) is not finite,
/// [`LinearizationError::Shape`] if `a` is not square,
/// [`LinearizationError::NoConvergence`] after [`MAX_EIGEN_ITERATIONS`] iterations.
pub fn modes(a: &DMatrix<f64>) -> Result<Vec<Mode>, LinearizationError> {
    let n = a.nrows();
    check_shape("A", a, (n, n))?;
    check_finite("A", a, false)?;
    let largest = a.amax();
    let mut eig: Vec<(f64, f64)> = if largest == 0.0 {
        vec![(0.0, 0.0); n]
    } else {
        // 2^e ≥ largest; |e| ≤ 1000 keeps 2^±e normal (f64 reaches 2^±1023).
        let e = largest.log2().ceil().clamp(-1000.0, 1000.0) as i32;
        let (down, up) = (2f64.powi(-e), 2f64.powi(e));
        let schur = Schur::try_new(a.map(|x| x * down), f64::EPSILON, MAX_EIGEN_ITERATIONS).ok_or(
            LinearizationError::NoConvergence {
                iterations: MAX_EIGEN_ITERATIONS,
            },
        )?;
        schur
            .complex_eigenvalues()
            .iter()
            .map(|l| (l.re * up, l.im * up))
            .collect()
    };
    let eig_matrix = DMatrix::from_fn(n, 2, |i, j| if j == 0 { eig[i].0 } else { eig[i].1 });
    check_finite("an eigenvalue of A", &eig_matrix, true)?;
    let scale = eig.iter().map(|(r, i)| r.hypot(*i)).fold(1.0, f64::max);
    let tol = 4.0 * f64::EPSILON.sqrt() * scale;
    // Round-off zeros first, so that the order does not depend on their signs.
    for (re, im) in &mut eig {
        *re = if re.abs() <= tol { 0.0 } else { *re };
        *im = if im.abs() <= tol { 0.0 } else { *im };
    }
    eig.sort_by(|x, y| y.0.total_cmp(&x.0).then(y.1.total_cmp(&x.1)));
    Ok(eig
        .into_iter()
        .map(|(re, im)| {
            let kind = if re > 0.0 {
                ModeKind::Unstable { rate: re }
            } else if re < 0.0 {
                ModeKind::Decaying {
                    time_constant: -1.0 / re,
                }
            } else if im != 0.0 {
                ModeKind::Oscillation { omega: im.abs() }
            } else {
                ModeKind::Neutral
            };
            Mode { re, im, kind }
        })
        .collect())
}
