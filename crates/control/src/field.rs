//! Force fields on the hand (Shadmehr & Mussa-Ivaldi 1994): a force `F(x, ẋ)` applied at the
//! hand, felt at the joints as `τ = J(q)ᵀ F`.

use armdyn_runtime::nalgebra::{SMatrix, SVector};
use armdyn_runtime::{
    ArmDerivatives, ArmDynamics, HandKinematics, InverseDerivatives, TorqueDerivatives,
    TorqueInput, ZeroTorque,
};

/// A hand force field in `D` = 2 or 3 dimensions, the sum of a viscous, a spring and a constant
/// part: `F(x, ẋ) = B ẋ − K (x − x₀) + F₀` (N), with `x` the hand position (m) and `ẋ` its
/// velocity (m/s).
///
/// * viscous: `F = B ẋ`, e.g. Shadmehr & Mussa-Ivaldi (1994)'s
///   `B = [[−10.1, −11.2], [−11.2, 11.1]]` N·s/m ([`HandField::shadmehr_1994`]);
/// * curl: `B = [[0, b], [−b, 0]]` ([`HandField::curl`]), a force perpendicular to the velocity,
///   which does no work (`ẋᵀ B ẋ = 0`);
/// * a constant force `F₀` ([`HandField::constant`]);
/// * a spring `F = −K (x − x₀)` towards the anchor `x₀` ([`HandField::spring`]); for a
///   symmetric `K` it stores `½ (x − x₀)ᵀ K (x − x₀)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandField<const D: usize> {
    /// `B` in N·s/m.
    pub viscous: SMatrix<f64, D, D>,
    /// `K` in N/m.
    pub stiffness: SMatrix<f64, D, D>,
    /// `x₀` in m.
    pub anchor: SVector<f64, D>,
    /// `F₀` in N.
    pub constant: SVector<f64, D>,
}

impl<const D: usize> Default for HandField<D> {
    /// No force.
    fn default() -> Self {
        HandField {
            viscous: SMatrix::zeros(),
            stiffness: SMatrix::zeros(),
            anchor: SVector::zeros(),
            constant: SVector::zeros(),
        }
    }
}

impl<const D: usize> HandField<D> {
    /// The viscous field `F = B ẋ`.
    pub fn viscous(b: SMatrix<f64, D, D>) -> Self {
        HandField {
            viscous: b,
            ..HandField::default()
        }
    }

    /// The curl field `B = [[0, b], [−b, 0]]` in the x–y plane (for `D = 3` the z rows and
    /// columns are zero): positive `b` turns the force clockwise from the velocity seen from
    /// +z.
    pub fn curl(b: f64) -> Self {
        let mut m = SMatrix::zeros();
        m[(0, 1)] = b;
        m[(1, 0)] = -b;
        HandField::viscous(m)
    }

    /// The constant force `F₀`.
    pub fn constant(f: SVector<f64, D>) -> Self {
        HandField {
            constant: f,
            ..HandField::default()
        }
    }

    /// The spring `F = −K (x − x₀)`.
    pub fn spring(k: SMatrix<f64, D, D>, anchor: SVector<f64, D>) -> Self {
        HandField {
            stiffness: k,
            anchor,
            ..HandField::default()
        }
    }

    /// The sum of two fields (the anchor of a sum of springs is `(K₁ + K₂)⁻¹ (K₁x₁ + K₂x₂)`,
    /// kept exact as `K x₀` through the constant part).
    pub fn plus(&self, other: &HandField<D>) -> HandField<D> {
        // −K₁(x − a₁) − K₂(x − a₂) = −(K₁ + K₂) x + K₁a₁ + K₂a₂: anchor 0 and the rest constant.
        HandField {
            viscous: self.viscous + other.viscous,
            stiffness: self.stiffness + other.stiffness,
            anchor: SVector::zeros(),
            constant: self.constant
                + other.constant
                + self.stiffness * self.anchor
                + other.stiffness * other.anchor,
        }
    }

    /// `F(x, ẋ) = B ẋ − K (x − x₀) + F₀`.
    pub fn force(&self, x: &SVector<f64, D>, xd: &SVector<f64, D>) -> SVector<f64, D> {
        self.viscous * xd - self.stiffness * (x - self.anchor) + self.constant
    }

    /// The field's potential energy `½ (x − x₀)ᵀ K (x − x₀) − F₀ · x` where it is conservative
    /// (`B = 0` or skew, `K` symmetric), in J.
    pub fn potential(&self, x: &SVector<f64, D>) -> f64 {
        let e = x - self.anchor;
        0.5 * e.dot(&(self.stiffness * e)) - self.constant.dot(x)
    }

    /// Whether any value is not finite.
    pub fn is_finite(&self) -> bool {
        self.viscous.iter().all(|v| v.is_finite())
            && self.stiffness.iter().all(|v| v.is_finite())
            && self.anchor.iter().all(|v| v.is_finite())
            && self.constant.iter().all(|v| v.is_finite())
    }
}

impl HandField<2> {
    /// Shadmehr & Mussa-Ivaldi (1994)'s viscous field, `B = [[−10.1, −11.2], [−11.2, 11.1]]`
    /// N·s/m, in their hand coordinates: x to the right, y forward away from the body. Read a
    /// planar arm's plane from above with +y forward to use it as published; where −y is
    /// forward (the lecture's reading of `armdyn_reach::lecture`), the field in the arm's
    /// coordinates is `S B S` with `S = diag(1, −1)`: `[[−10.1, 11.2], [11.2, 11.1]]`.
    pub fn shadmehr_1994() -> Self {
        HandField::viscous(SMatrix::<f64, 2, 2>::new(-10.1, -11.2, -11.2, 11.1))
    }
}

/// An input plus a hand force field: `τ = τ_input(t, q, q̇) + J(q)ᵀ F(H(q), J(q) q̇)`.
///
/// The field's part of `∂τ/∂q̇` is `Jᵀ B J`; of `∂τ/∂qₖ`,
/// `(∂J/∂qₖ)ᵀ F + Jᵀ (B (∂J/∂qₖ) q̇ − K J eₖ)`, with `∂J/∂qₖ = J̇(q, eₖ)` from the arm's
/// [`HandKinematics::hand_jacobian_dot`]: exact wherever the input's are.
#[derive(Debug, Clone, Copy)]
pub struct InField<A, I, const D: usize> {
    arm: A,
    input: I,
    field: HandField<D>,
}

impl<A, I, const D: usize> InField<A, I, D> {
    /// `input` with `field` acting on the hand of `arm` (the kinematics of the simulated arm).
    pub fn new(arm: A, input: I, field: HandField<D>) -> Self {
        InField { arm, input, field }
    }

    /// The field.
    pub fn field(&self) -> &HandField<D> {
        &self.field
    }

    /// The input without the field.
    pub fn input(&self) -> &I {
        &self.input
    }
}

impl<A, I, const D: usize> InField<A, I, D> {
    /// The field's joint torques `J(q)ᵀ F(H(q), J(q) q̇)` alone.
    pub fn field_torque<const N: usize>(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N>
    where
        A: HandKinematics<f64, N, D>,
    {
        let j = self.arm.hand_jacobian(q);
        j.transpose() * self.field.force(&self.arm.hand_position(q), &(j * qd))
    }
}

impl<A, I, const N: usize, const D: usize> TorqueInput<f64, N> for InField<A, I, D>
where
    A: HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
{
    fn torque(&self, t: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        self.input.torque(t, q, qd) + self.field_torque(q, qd)
    }

    fn torque_derivatives(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> Option<TorqueDerivatives<f64, N>> {
        let inner = self.input.torque_derivatives(t, q, qd)?;
        let j = self.arm.hand_jacobian(q);
        let f = self.field.force(&self.arm.hand_position(q), &(j * qd));
        let (b, k) = (&self.field.viscous, &self.field.stiffness);
        let mut by_q = SMatrix::<f64, N, N>::zeros();
        for c in 0..N {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == c { 1.0 } else { 0.0 });
            let dj = self.arm.hand_jacobian_dot(q, &e);
            let df = b * (dj * qd) - k * j.column(c);
            by_q.set_column(c, &(dj.transpose() * f + j.transpose() * df));
        }
        Some(TorqueDerivatives {
            dtau_dq: inner.dtau_dq + by_q,
            dtau_dqd: inner.dtau_dqd + j.transpose() * b * j,
        })
    }
}

/// An arm moving in a hand force field, seen from its actuators: the torque that produces a
/// motion is `τ = ID(q, q̇, q̈) − J(q)ᵀ F(H(q), J(q) q̇)` (the field does the rest), so the
/// optimizers and inverse dynamics of a motion in the field use this arm. `M`, `C`, `G`, `D`
/// and the energies are the arm's; [`inverse_dynamics`](ArmDynamics::inverse_dynamics),
/// [`bias_forces`](ArmDynamics::bias_forces) (hence forward dynamics) and the derivatives
/// include the field.
#[derive(Debug, Clone, Copy)]
pub struct FieldArm<A, const D: usize> {
    arm: A,
    field: HandField<D>,
}

impl<A, const D: usize> FieldArm<A, D> {
    /// `arm` in `field`.
    pub fn new(arm: A, field: HandField<D>) -> Self {
        FieldArm { arm, field }
    }

    /// The arm without the field.
    pub fn arm(&self) -> &A {
        &self.arm
    }

    fn field_torque<const N: usize>(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N>
    where
        A: HandKinematics<f64, N, D>,
    {
        let j = self.arm.hand_jacobian(q);
        j.transpose() * self.field.force(&self.arm.hand_position(q), &(j * qd))
    }
}

impl<A, const N: usize, const D: usize> ArmDynamics<f64, N> for FieldArm<A, D>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
{
    armdyn_runtime::forward_arm_dynamics!(f64, N, |f| &f.arm, required);
    fn inverse_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.arm.inverse_dynamics(q, qd, qdd) - self.field_torque(q, qd)
    }
    fn bias_forces(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        self.arm.bias_forces(q, qd) - self.field_torque(q, qd)
    }
}

impl<A, const N: usize, const D: usize> ArmDerivatives<f64, N> for FieldArm<A, D>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + Copy,
{
    fn inverse_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> InverseDerivatives<f64, N> {
        let mut d = self.arm.inverse_dynamics_derivatives(q, qd, qdd);
        let field = InField::new(self.arm, ZeroTorque, self.field);
        if let Some(f) = field.torque_derivatives(0.0, q, qd) {
            d.dtau_dq -= f.dtau_dq;
            d.dtau_dqd -= f.dtau_dqd;
        }
        d.tau -= field.field_torque(q, qd);
        d
    }
}

impl<A, const N: usize, const D: usize> HandKinematics<f64, N, D> for FieldArm<A, D>
where
    A: HandKinematics<f64, N, D>,
{
    fn hand_position(&self, q: &SVector<f64, N>) -> SVector<f64, D> {
        self.arm.hand_position(q)
    }
    fn hand_jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, D, N> {
        self.arm.hand_jacobian(q)
    }
    fn hand_jacobian_dot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, D, N> {
        self.arm.hand_jacobian_dot(q, qd)
    }
    fn com_positions(&self, q: &SVector<f64, N>) -> [SVector<f64, D>; N] {
        self.arm.com_positions(q)
    }
    fn joint_positions(&self, q: &SVector<f64, N>) -> [SVector<f64, D>; N] {
        self.arm.joint_positions(q)
    }
}
