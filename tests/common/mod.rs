//! Shared helpers of the integration tests: loading shipped models, random states, and a tiny
//! expression language for writing the lectures' closed forms in canonical form.
#![allow(dead_code)]

use std::ops::{Add, Mul, Neg, Sub};
use std::path::PathBuf;

use armdyn::{AngleConvention, Link, Model};
use armdyn_symbolic::{Angle, Monomial, ParameterKind, Rational, Symbols, Trig, TrigPoly};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A shipped model from `models/`.
pub fn shipped(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("models/{name}.toml"));
    Model::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A deterministic random generator for a test.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random `n`-link chain with physically plausible parameters.
pub fn random_chain(rng: &mut ChaCha8Rng, n: usize, angles: AngleConvention) -> Model {
    let links = (0..n)
        .map(|i| {
            let length = rng.random_range(0.2..1.0);
            Link {
                name: format!("link{}", i + 1),
                mass: rng.random_range(0.5..3.0),
                length,
                com: rng.random_range(0.1..0.9) * length,
                inertia: rng.random_range(0.001..0.1),
                damping: rng.random_range(0.0..0.5),
            }
        })
        .collect();
    Model {
        name: format!("chain{n}"),
        gravity: 9.81,
        angles,
        damping: armdyn_model::DampingConvention::of_coordinates(angles),
        links,
    }
}

/// A random vector with entries in `[-range, range]`.
pub fn random_vec(rng: &mut ChaCha8Rng, n: usize, range: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-range..range)).collect()
}

/// `|a − b| ≤ tol · max(1, |a|, |b|)`.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
}

/// An expression in canonical form, with operators, for writing closed forms in tests.
#[derive(Clone, Debug, PartialEq)]
pub struct E(pub TrigPoly);

impl Add for E {
    type Output = E;
    fn add(self, o: E) -> E {
        E(self.0.add(&o.0))
    }
}
impl Sub for E {
    type Output = E;
    fn sub(self, o: E) -> E {
        E(self.0.sub(&o.0))
    }
}
impl Mul for E {
    type Output = E;
    fn mul(self, o: E) -> E {
        E(self.0.mul(&o.0))
    }
}
impl Neg for E {
    type Output = E;
    fn neg(self) -> E {
        E(self.0.scale(Rational::from(-1)))
    }
}
impl Mul<E> for i64 {
    type Output = E;
    fn mul(self, o: E) -> E {
        E(o.0.scale(Rational::from(i128::from(self))))
    }
}

/// Builds symbols of a model as [`E`] values; links and joints are 1-based as in the lectures.
pub struct Ex<'a> {
    pub s: &'a Symbols,
}

impl Ex<'_> {
    fn var(&self, v: u16) -> E {
        E(TrigPoly::term(
            self.s.n(),
            Rational::from(1),
            Trig::One,
            Monomial::var(v, 1),
        ))
    }
    pub fn m(&self, i: usize) -> E {
        self.var(self.s.param(ParameterKind::Mass, i - 1))
    }
    pub fn l(&self, i: usize) -> E {
        self.var(self.s.param(ParameterKind::Length, i - 1))
    }
    pub fn r(&self, i: usize) -> E {
        self.var(self.s.param(ParameterKind::Com, i - 1))
    }
    pub fn inertia(&self, i: usize) -> E {
        self.var(self.s.param(ParameterKind::Inertia, i - 1))
    }
    pub fn b(&self, i: usize) -> E {
        self.var(self.s.param(ParameterKind::Damping, i - 1))
    }
    pub fn g(&self) -> E {
        self.var(self.s.gravity())
    }
    pub fn qd(&self, j: usize) -> E {
        self.var(self.s.velocity(j - 1))
    }
    pub fn qdd(&self, j: usize) -> E {
        self.var(self.s.acceleration(j - 1))
    }
    pub fn one(&self) -> E {
        E(TrigPoly::constant(self.s.n(), Rational::from(1)))
    }
    /// `cos(Σ aₖ qₖ)`.
    pub fn cos(&self, a: &[i32]) -> E {
        let (s, t) = Trig::cos(Angle(a.to_vec()));
        E(TrigPoly::term(
            self.s.n(),
            Rational::from(i128::from(s)),
            t,
            Monomial::default(),
        ))
    }
    /// `sin(Σ aₖ qₖ)`.
    pub fn sin(&self, a: &[i32]) -> E {
        match Trig::sin(Angle(a.to_vec())) {
            Some((s, t)) => E(TrigPoly::term(
                self.s.n(),
                Rational::from(i128::from(s)),
                t,
                Monomial::default(),
            )),
            None => E(TrigPoly::zero(self.s.n())),
        }
    }
}
