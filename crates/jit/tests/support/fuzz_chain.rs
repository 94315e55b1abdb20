//! Random spatial chains drawn from bytes, written as a model file, loaded, compiled and
//! evaluated: the contract of the whole run-time path, shared by the bounded test
//! (`tests/fuzz.rs`, proptest) and the coverage-guided target
//! (`fuzz/fuzz_targets/compiled_arm.rs`).
//!
//! The contract: the loader either refuses the file with at least one located problem, or the
//! model compiles; the compiled functions then return finite values at finite states, equal to
//! the hand-written reference chain (`SpatialChain`, numeric RNEA and CRBA) to 1e-9 relative;
//! forward dynamics returns finite accelerations that satisfy `M q̈ + bias = τ` with the
//! reference's `M` and bias forces, or an error — never NaN without one.

use std::f64::consts::PI;

use armdyn_jit::select::{SelectError, SpatialArms, SpatialVisitor, with_spatial_arms};
use armdyn_jit::{ArmOptions, CompiledSpatial};
use armdyn_model::{
    AnyModel, Inertia, Joint, JointType, Limits, Origin, SpatialLink, SpatialModel,
};
use armdyn_runtime::nalgebra::{Matrix3, Rotation3, SVector, Vector3};
use armdyn_runtime::reference::spatial::SpatialChain;
use armdyn_runtime::{ArmDynamics, HandKinematics, TipPose};

/// The fuzzer's bytes as a stream of choices (zeros once exhausted).
pub struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    /// The stream over `data`.
    pub fn new(data: &'a [u8]) -> Bytes<'a> {
        Bytes { data, at: 0 }
    }

    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }

    /// One of `n` choices.
    fn pick(&mut self, n: usize) -> usize {
        usize::from(self.byte()) % n
    }

    /// Whether a one-in-`n` event happens.
    fn one_in(&mut self, n: usize) -> bool {
        self.pick(n) == 0
    }

    /// A number in `[lo, hi]` on a grid of 65 536 steps.
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        let u = f64::from(u16::from_le_bytes([self.byte(), self.byte()])) / f64::from(u16::MAX);
        lo + (hi - lo) * u
    }

    fn vector(&mut self, half_width: f64) -> [f64; 3] {
        std::array::from_fn(|_| self.range(-half_width, half_width))
    }
}

/// Origins: exact quarter turns or general angles.
fn origin(b: &mut Bytes) -> Origin {
    let rpy = if b.one_in(2) {
        std::array::from_fn(|_| (b.pick(5) as f64 - 2.0) * PI / 2.0)
    } else {
        b.vector(PI)
    };
    Origin {
        xyz: b.vector(0.5),
        rpy,
    }
}

/// Axes: coordinate axes, general directions of any length, now and then the zero vector.
fn axis(b: &mut Bytes) -> [f64; 3] {
    match b.pick(16) {
        0 => [0.0; 3],
        1..=8 => {
            let mut a = [0.0; 3];
            a[b.pick(3)] = if b.one_in(2) { 1.0 } else { -1.0 };
            a
        }
        _ => b.vector(2.0),
    }
}

/// Links: mostly physical bodies (`R (tr Σ 1 − Σ) Rᵀ` from a positive second moment `Σ`),
/// now and then a massless frame, a point mass, or a negative or non-finite value the loader
/// must refuse.
fn link(b: &mut Bytes, k: usize) -> SpatialLink {
    let kind = b.pick(32);
    let mass = match kind {
        0..=3 => 0.0,
        4 => -b.range(0.0, 1.0),
        5 => f64::NAN,
        _ => b.range(0.05, 5.0),
    };
    let sigma = Matrix3::from_diagonal(&Vector3::from(std::array::from_fn(|_| b.range(0.0, 0.05))));
    let r = Rotation3::from_euler_angles(b.range(-PI, PI), b.range(-PI, PI), b.range(-PI, PI));
    let inertia = if kind <= 2 || kind == 6 {
        Inertia::from_matrix(&Matrix3::zeros())
    } else {
        Inertia::from_matrix(
            &(r.matrix() * (Matrix3::identity() * sigma.trace() - sigma) * r.matrix().transpose()),
        )
    };
    SpatialLink {
        name: format!("l{k}"),
        mass,
        com: b.vector(0.3),
        inertia,
    }
}

/// A chain of 1 to `max_joints` movable joints (revolute, continuous, prismatic; now and then a
/// fixed joint between them), random geometry and gravity.
pub fn chain(b: &mut Bytes, max_joints: usize) -> SpatialModel {
    let movable = 1 + b.pick(max_joints.max(1));
    let mut joints = Vec::new();
    let mut k = 0;
    while joints
        .iter()
        .filter(|j: &&Joint| j.kind != JointType::Fixed)
        .count()
        < movable
    {
        k += 1;
        // At most `movable` fixed joints, so that the loop ends whatever the bytes.
        let kind = match b.pick(16) {
            15 if k > 1 && k <= 2 * movable => JointType::Fixed,
            0..=5 => JointType::Prismatic,
            6..=7 => JointType::Continuous,
            _ => JointType::Revolute,
        };
        joints.push(Joint {
            name: format!("j{k}"),
            kind,
            origin: origin(b),
            axis: axis(b),
            damping: if b.one_in(3) { b.range(0.0, 0.5) } else { 0.0 },
            limits: Limits::default(),
            link: link(b, k),
        });
    }
    SpatialModel {
        name: "fuzz".into(),
        gravity: b.vector(10.0),
        base: "base".into(),
        joints,
        tip: origin(b),
    }
}

/// What one input came to.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The loader refused the model file (with located problems).
    Refused,
    /// The model compiled; its functions were checked at a state.
    Checked,
}

/// `|a − b| ≤ rel · max(|a|, |b|, 1)` entrywise over the whole vector.
fn close(what: &str, a: &[f64], b: &[f64], rel: f64) -> Result<(), String> {
    if let Some(k) = a.iter().position(|x| !x.is_finite()) {
        return Err(format!("{what}: entry {k} is {} at a finite state", a[k]));
    }
    let scale = a.iter().chain(b).fold(1.0f64, |m, x| m.max(x.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if diff <= rel * scale {
        Ok(())
    } else {
        Err(format!(
            "{what}: compiled {a:?}, reference {b:?}: difference {diff:e}"
        ))
    }
}

/// The checks at one state, on the `N`-joint view.
struct Evaluate<'b, 'm> {
    bytes: &'b mut Bytes<'m>,
    /// Every function, or one chosen by the bytes.
    all: bool,
}

impl<'a> SpatialVisitor<'a> for Evaluate<'_, '_> {
    type Output = Result<(), String>;

    fn visit<const N: usize>(self, arms: SpatialArms<'a, N>) -> Result<(), String> {
        let b = self.bytes;
        let chain: SpatialChain<f64, N> = arms.chain;
        let arm = arms.compiled.ok_or("no compiled arm")?;
        let prismatic: Vec<bool> = arm
            .compiled()
            .joints()
            .iter()
            .map(|(_, k)| *k == JointType::Prismatic)
            .collect();
        let q = SVector::<f64, N>::from_fn(|j, _| {
            if prismatic[j] {
                b.range(-0.5, 0.5)
            } else {
                b.range(-PI, PI)
            }
        });
        let qd = SVector::<f64, N>::from_fn(|_, _| b.range(-3.0, 3.0));
        let qdd = SVector::<f64, N>::from_fn(|_, _| b.range(-5.0, 5.0));
        let tau = SVector::<f64, N>::from_fn(|_, _| b.range(-20.0, 20.0));
        let choice = b.pick(4);
        const REL: f64 = 1e-9;
        if self.all || choice == 0 {
            close(
                "τ",
                arm.inverse_dynamics(&q, &qd, &qdd).as_slice(),
                chain.inverse_dynamics(&q, &qd, &qdd).as_slice(),
                REL,
            )?;
        }
        if self.all || choice == 1 {
            close(
                "M",
                arm.mass_matrix(&q).as_slice(),
                chain.mass_matrix(&q).as_slice(),
                REL,
            )?;
        }
        if self.all || choice == 2 {
            match arm.try_forward_dynamics(&q, &qd, &tau) {
                Ok(acc) => {
                    if acc.iter().any(|x| !x.is_finite()) {
                        return Err(format!("q̈ = {acc:?} without an error"));
                    }
                    // The reference's own M and bias forces: M q̈ + bias = τ, to the backward
                    // error of a Cholesky solve (relative to |M| |q̈|, which is large when M
                    // is nearly singular, as with parallel prismatic joints and massless links).
                    let (m, bias) = (chain.mass_matrix(&q), chain.bias_forces(&q, &qd));
                    let lhs = m * acc + bias;
                    let scale = tau.amax() + m.amax() * acc.amax() + bias.amax() + 1.0;
                    if (lhs - tau).amax() > 1e-9 * scale {
                        return Err(format!(
                            "forward dynamics: M q̈ + bias = {lhs:?}, τ = {tau:?}"
                        ));
                    }
                }
                // Massless chains have a singular M: an error, named.
                Err(e) => {
                    if e.to_string().is_empty() {
                        return Err("forward dynamics failed without a message".into());
                    }
                }
            }
        }
        if self.all || choice == 3 {
            close(
                "tip",
                arm.hand_position(&q).as_slice(),
                chain.hand_position(&q).as_slice(),
                REL,
            )?;
            let (a, r) = (arm.tip_pose(&q), chain.tip_pose(&q));
            close(
                "tip rotation",
                a.rotation.matrix().as_slice(),
                r.rotation.matrix().as_slice(),
                REL,
            )?;
            close(
                "T, U",
                &[arm.kinetic_energy(&q, &qd), arm.potential_energy(&q)],
                &[chain.kinetic_energy(&q, &qd), chain.potential_energy(&q)],
                REL,
            )?;
        }
        Ok(())
    }
}

/// The contract on one input: the chain it draws, written and read back, compiled on first
/// use, evaluated at a state it draws (every function when `all`, else one it chooses).
///
/// # Errors
/// A description of the broken promise.
pub fn check(data: &[u8], max_joints: usize, all: bool) -> Result<Outcome, String> {
    let mut b = Bytes::new(data);
    let drawn = chain(&mut b, max_joints);
    let text = drawn.to_toml_string();
    let model = match AnyModel::from_toml_str(&text, "fuzz.toml") {
        Ok(AnyModel::Spatial(m)) => m,
        Ok(AnyModel::Planar(_)) => return Err(format!("read back as planar:\n{text}")),
        Err(e) if e.problems.is_empty() => {
            return Err(format!("refused without a problem:\n{text}"));
        }
        Err(_) => return Ok(Outcome::Refused),
    };
    let options = ArmOptions {
        derivatives: false,
        ..ArmOptions::default()
    };
    let code = CompiledSpatial::new(&model, &options)
        .map_err(|e| format!("a loaded model did not compile: {e}\n{text}"))?;
    let task = Evaluate { bytes: &mut b, all };
    with_spatial_arms(&model, Some(&code), task)
        .map_err(|e| match e {
            SelectError::Chain(e) => format!("the reference refused a compiled model: {e}\n{text}"),
            e => format!("{e}\n{text}"),
        })?
        .map_err(|e| format!("{e}\n{text}"))?;
    if !code.compile_errors().is_empty() {
        return Err(format!("interpreted: {:?}", code.compile_errors()));
    }
    Ok(Outcome::Checked)
}
