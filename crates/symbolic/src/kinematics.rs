//! Planar forward kinematics in canonical form.
//!
//! The arm moves in a vertical plane with gravity along −y; `q = 0` hangs straight down.
//! Link `i` points along `(sin φᵢ, −cos φᵢ)`, where its absolute angle is
//! `φᵢ = q₁ + … + qᵢ` for relative joint angles and `φᵢ = qᵢ` for absolute ones.

use armdyn_model::AngleConvention;
use num_traits::One;

use crate::symbols::{ParameterKind, Symbols};
use crate::trig::{Angle, Monomial, Rational, Trig, TrigPoly};

/// A point in the plane with canonical coordinates.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Point {
    /// Horizontal coordinate.
    pub x: TrigPoly,
    /// Vertical coordinate (up is +y).
    pub y: TrigPoly,
}

/// Forward kinematics of a chain.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// Absolute angle `φᵢ` of each link.
    pub link_angles: Vec<Angle>,
    /// Position of each joint `0 … n−1` (joint 0 is the fixed base at the origin) and, last,
    /// the hand (end of link n).
    pub joints: Vec<Point>,
    /// Position of each link's centre of mass.
    pub coms: Vec<Point>,
    /// Depth of each centre of mass below the base when the arm hangs at `q = 0`:
    /// `hᵢ = l₁ + … + lᵢ₋₁ + rᵢ`.
    pub hang_depths: Vec<TrigPoly>,
}

impl Kinematics {
    /// The kinematics of an `n`-link chain with the given angle convention.
    pub fn new(symbols: &Symbols, angles: AngleConvention) -> Kinematics {
        let n = symbols.n();
        let link_angles: Vec<Angle> = (0..n)
            .map(|i| match angles {
                AngleConvention::Relative => Angle((0..n).map(|k| i32::from(k <= i)).collect()),
                AngleConvention::Absolute => Angle::joint(n, i),
            })
            .collect();
        let param = |q: ParameterKind, i: usize| {
            TrigPoly::term(
                n,
                Rational::one(),
                Trig::One,
                Monomial::var(symbols.param(q, i), 1),
            )
        };
        // Unit vector along link i, scaled by a parameter: (p sin φᵢ, −p cos φᵢ).
        let along = |p: &TrigPoly, i: usize| Point {
            x: p.mul(&TrigPoly::term(
                n,
                Rational::one(),
                Trig::Sin(link_angles[i].clone()),
                Monomial::default(),
            )),
            y: p.mul(&TrigPoly::term(
                n,
                -Rational::one(),
                Trig::Cos(link_angles[i].clone()),
                Monomial::default(),
            )),
        };
        let mut joints = vec![Point {
            x: TrigPoly::zero(n),
            y: TrigPoly::zero(n),
        }];
        let mut coms = Vec::with_capacity(n);
        let mut hang_depths = Vec::with_capacity(n);
        let mut depth = TrigPoly::zero(n);
        for i in 0..n {
            let base = joints[i].clone();
            let r = along(&param(ParameterKind::Com, i), i);
            coms.push(Point {
                x: base.x.add(&r.x),
                y: base.y.add(&r.y),
            });
            hang_depths.push(depth.add(&param(ParameterKind::Com, i)));
            let l = along(&param(ParameterKind::Length, i), i);
            joints.push(Point {
                x: base.x.add(&l.x),
                y: base.y.add(&l.y),
            });
            depth = depth.add(&param(ParameterKind::Length, i));
        }
        Kinematics {
            link_angles,
            joints,
            coms,
            hang_depths,
        }
    }

    /// The hand (end-effector) position `H(q)`, the end of the last link.
    pub fn hand(&self) -> &Point {
        &self.joints[self.joints.len() - 1]
    }
}
