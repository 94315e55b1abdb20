//! Generated musculoskeletal code: an implementation of the runtime's `Musculoskeletal` for an
//! arm with `[[muscles]]`.
//!
//! * The paths come from the derivation (`armdyn_symbolic::muscles`): polynomial paths as
//!   polynomials in `q`, geometric paths as `l = Σₛ √Sₛ` with the squared segment lengths
//!   `Sₛ(q)` and their half slopes `hₛⱼ = −½ ∂Sₛ/∂qⱼ` in the canonical trigonometric form (one
//!   straight-line body with shared sines and cosines, the link lengths the arm's parameters),
//!   so `rⱼ = Σₛ hₛⱼ/√Sₛ` and `∂rⱼ/∂qₖ = Σₛ (∂hₛⱼ/∂qₖ)/√Sₛ + hₛⱼ hₛₖ/Sₛ^{3/2}`.
//! * The musculotendons (De Groote et al. 2016, rigid or elastic tendon, with the curves'
//!   published constants) and the activation laws are built as scalar expression graphs
//!   ([`Scalars`]), differentiated symbolically for their partial derivatives, and emitted as
//!   straight-line code with every shared subexpression bound once. The muscle parameters
//!   (`F_max`, lengths, `v_max`, `α_opt`, `β`, time constants) are folded in as constants.

use std::collections::HashMap;

use armdyn_model::{ActivationLaw, MuscleFamily, MuscleSpec, TendonKind};
use armdyn_symbolic::Dynamics;
use armdyn_symbolic::TrigPoly;
use armdyn_symbolic::muscles::{PathFormula, muscle_equations};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::emit::Emitter;
use crate::items::emit_outputs;
use crate::{Options, ParamsMode};

/// A node of a scalar expression graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Op {
    /// A constant, by its bits.
    Num(u64),
    /// The `k`-th input.
    In(usize),
    Add(usize, usize),
    Mul(usize, usize),
    Neg(usize),
    Recip(usize),
    Exp(usize),
    Ln(usize),
    Sqrt(usize),
    Tanh(usize),
    Sinh(usize),
    Cosh(usize),
    /// `if a > b { then } else { otherwise }`.
    Select(usize, usize, usize, usize),
}

/// A hash-consed scalar expression graph over named inputs, with symbolic differentiation:
/// what the musculotendon and activation code is built from.
#[derive(Default)]
pub(crate) struct Scalars {
    nodes: Vec<Op>,
    index: HashMap<Op, usize>,
}

impl Scalars {
    fn push(&mut self, op: Op) -> usize {
        if let Some(&i) = self.index.get(&op) {
            return i;
        }
        self.nodes.push(op);
        self.index.insert(op, self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    fn value(&self, i: usize) -> Option<f64> {
        match self.nodes[i] {
            Op::Num(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    fn num(&mut self, x: f64) -> usize {
        let x = if x == 0.0 { 0.0 } else { x };
        self.push(Op::Num(x.to_bits()))
    }

    fn input(&mut self, k: usize) -> usize {
        self.push(Op::In(k))
    }

    // Guards, not float patterns: `-0.0` must match too.
    #[allow(clippy::redundant_guards)]
    fn add(&mut self, a: usize, b: usize) -> usize {
        match (self.value(a), self.value(b)) {
            (Some(x), Some(y)) => self.num(x + y),
            (Some(z), _) if z == 0.0 => b,
            (_, Some(z)) if z == 0.0 => a,
            _ => self.push(Op::Add(a.min(b), a.max(b))),
        }
    }

    fn sub(&mut self, a: usize, b: usize) -> usize {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    #[allow(clippy::redundant_guards)]
    fn mul(&mut self, a: usize, b: usize) -> usize {
        match (self.value(a), self.value(b)) {
            (Some(x), Some(y)) => self.num(x * y),
            (Some(z), _) | (_, Some(z)) if z == 0.0 => self.num(0.0),
            (Some(o), _) if o == 1.0 => b,
            (_, Some(o)) if o == 1.0 => a,
            (Some(m), _) if m == -1.0 => self.neg(b),
            (_, Some(m)) if m == -1.0 => self.neg(a),
            _ => self.push(Op::Mul(a.min(b), a.max(b))),
        }
    }

    fn neg(&mut self, a: usize) -> usize {
        match (self.value(a), self.nodes[a]) {
            (Some(x), _) => self.num(-x),
            (_, Op::Neg(inner)) => inner,
            _ => self.push(Op::Neg(a)),
        }
    }

    fn recip(&mut self, a: usize) -> usize {
        match self.value(a) {
            Some(x) => self.num(1.0 / x),
            None => self.push(Op::Recip(a)),
        }
    }

    fn div(&mut self, a: usize, b: usize) -> usize {
        match self.value(b) {
            Some(y) => {
                let r = self.num(1.0 / y);
                self.mul(a, r)
            }
            None => {
                let r = self.recip(b);
                self.mul(a, r)
            }
        }
    }

    fn unary(&mut self, a: usize, op: fn(usize) -> Op, f: fn(f64) -> f64) -> usize {
        match self.value(a) {
            Some(x) => self.num(f(x)),
            None => self.push(op(a)),
        }
    }

    fn exp(&mut self, a: usize) -> usize {
        self.unary(a, Op::Exp, f64::exp)
    }
    fn ln(&mut self, a: usize) -> usize {
        self.unary(a, Op::Ln, f64::ln)
    }
    fn sqrt(&mut self, a: usize) -> usize {
        self.unary(a, Op::Sqrt, f64::sqrt)
    }
    fn tanh(&mut self, a: usize) -> usize {
        self.unary(a, Op::Tanh, f64::tanh)
    }
    fn sinh(&mut self, a: usize) -> usize {
        self.unary(a, Op::Sinh, f64::sinh)
    }
    fn cosh(&mut self, a: usize) -> usize {
        self.unary(a, Op::Cosh, f64::cosh)
    }
    fn select(&mut self, a: usize, b: usize, then: usize, otherwise: usize) -> usize {
        if then == otherwise {
            return then;
        }
        self.push(Op::Select(a, b, then, otherwise))
    }

    /// `∂node/∂input k`, symbolically (memoized per call through `memo`).
    fn derivative(&mut self, node: usize, k: usize, memo: &mut HashMap<usize, usize>) -> usize {
        if let Some(&d) = memo.get(&node) {
            return d;
        }
        let d = match self.nodes[node] {
            Op::Num(_) => self.num(0.0),
            Op::In(j) => self.num(if j == k { 1.0 } else { 0.0 }),
            Op::Add(a, b) => {
                let (da, db) = (self.derivative(a, k, memo), self.derivative(b, k, memo));
                self.add(da, db)
            }
            Op::Mul(a, b) => {
                let (da, db) = (self.derivative(a, k, memo), self.derivative(b, k, memo));
                let (x, y) = (self.mul(da, b), self.mul(a, db));
                self.add(x, y)
            }
            Op::Neg(a) => {
                let da = self.derivative(a, k, memo);
                self.neg(da)
            }
            Op::Recip(a) => {
                // d(1/a) = −da/a².
                let da = self.derivative(a, k, memo);
                let sq = self.mul(node, node);
                let t = self.mul(da, sq);
                self.neg(t)
            }
            Op::Exp(a) => {
                let da = self.derivative(a, k, memo);
                self.mul(da, node)
            }
            Op::Ln(a) => {
                let da = self.derivative(a, k, memo);
                self.div(da, a)
            }
            Op::Sqrt(a) => {
                // d√a = da / (2√a).
                let da = self.derivative(a, k, memo);
                let two = self.num(2.0);
                let den = self.mul(two, node);
                self.div(da, den)
            }
            Op::Tanh(a) => {
                let da = self.derivative(a, k, memo);
                let one = self.num(1.0);
                let sq = self.mul(node, node);
                let s = self.sub(one, sq);
                self.mul(da, s)
            }
            Op::Sinh(a) => {
                let da = self.derivative(a, k, memo);
                let c = self.cosh(a);
                self.mul(da, c)
            }
            Op::Cosh(a) => {
                let da = self.derivative(a, k, memo);
                let s = self.sinh(a);
                self.mul(da, s)
            }
            Op::Select(a, b, t, o) => {
                let (dt, dd) = (self.derivative(t, k, memo), self.derivative(o, k, memo));
                self.select(a, b, dt, dd)
            }
        };
        memo.insert(node, d);
        d
    }

    /// `∂output/∂input k` for each output.
    fn partials(&mut self, outputs: &[usize], k: usize) -> Vec<usize> {
        let mut memo = HashMap::new();
        outputs
            .iter()
            .map(|&o| self.derivative(o, k, &mut memo))
            .collect()
    }

    /// Straight-line code for `outputs` (a block whose value is the tuple of outputs, or the
    /// single output), the inputs given as expressions. Nodes used more than once are bound to
    /// temporaries `m_…`; the others are written in place. With `simd` the body is for a
    /// `T: SimdRealField`: `exp`, `ln` and `tanh` through `lanes::math` (vector code on four
    /// lanes, `T::simd_exp` … otherwise), the others by their lane-wise names, a select by
    /// the lane mask.
    fn emit(
        &self,
        outputs: &[usize],
        inputs: &[TokenStream],
        rt: &TokenStream,
        simd: bool,
    ) -> TokenStream {
        let mut uses = vec![0usize; self.nodes.len()];
        let mut needed = vec![false; self.nodes.len()];
        for &o in outputs {
            needed[o] = true;
            uses[o] += 2; // every output is named
        }
        for i in (0..self.nodes.len()).rev() {
            if !needed[i] {
                continue;
            }
            for a in operands(self.nodes[i]) {
                needed[a] = true;
                uses[a] += 1;
            }
        }
        let mut code: Vec<Option<TokenStream>> = vec![None; self.nodes.len()];
        let mut stmts = Vec::new();
        for i in 0..self.nodes.len() {
            if !needed[i] {
                continue;
            }
            let o = |j: usize| code[j].clone().expect("operands come first");
            let expr = match self.nodes[i] {
                Op::Num(b) => {
                    let x = f64::from_bits(b);
                    let lit = Literal::f64_suffixed(x.abs());
                    if x < 0.0 {
                        quote!((-#rt::nalgebra::convert::<f64, T>(#lit)))
                    } else {
                        quote!(#rt::nalgebra::convert::<f64, T>(#lit))
                    }
                }
                Op::In(k) => {
                    let e = &inputs[k];
                    quote!(#e)
                }
                Op::Add(a, b) => {
                    // `x + (−y)` and `x + (−c)` as subtractions.
                    let negated = |j: usize| match self.nodes[j] {
                        Op::Neg(inner) => Some(o(inner)),
                        Op::Num(bits) if f64::from_bits(bits) < 0.0 => {
                            let lit = Literal::f64_suffixed(-f64::from_bits(bits));
                            Some(quote!(#rt::nalgebra::convert::<f64, T>(#lit)))
                        }
                        _ => None,
                    };
                    match (negated(b), negated(a)) {
                        (Some(y), _) => {
                            let x = o(a);
                            quote!((#x - #y))
                        }
                        (None, Some(y)) => {
                            let x = o(b);
                            quote!((#x - #y))
                        }
                        (None, None) => {
                            let (x, y) = (o(a), o(b));
                            quote!((#x + #y))
                        }
                    }
                }
                Op::Mul(a, b) => match self.nodes[b] {
                    Op::Recip(rb) if !needed_alone(&uses, b) => {
                        let (x, y) = (o(a), o(rb));
                        quote!((#x / #y))
                    }
                    _ => {
                        let (x, y) = (o(a), o(b));
                        quote!((#x * #y))
                    }
                },
                Op::Neg(a) => {
                    let x = o(a);
                    quote!((-#x))
                }
                Op::Recip(a) => {
                    let x = o(a);
                    quote!((T::one() / #x))
                }
                Op::Exp(a) if simd => {
                    let x = o(a);
                    quote!(#rt::lanes::math::exp(#x))
                }
                Op::Ln(a) if simd => {
                    let x = o(a);
                    quote!(#rt::lanes::math::ln(#x))
                }
                Op::Tanh(a) if simd => {
                    let x = o(a);
                    quote!(#rt::lanes::math::tanh(#x))
                }
                Op::Sqrt(a) if simd => {
                    let x = o(a);
                    quote!(#x.simd_sqrt())
                }
                Op::Sinh(a) if simd => {
                    let x = o(a);
                    quote!(#x.simd_sinh())
                }
                Op::Cosh(a) if simd => {
                    let x = o(a);
                    quote!(#x.simd_cosh())
                }
                Op::Select(a, b, t, e) if simd => {
                    let (x, y, t, e) = (o(a), o(b), o(t), o(e));
                    quote!(#rt::nalgebra::SimdValue::select(#t, #x.simd_gt(#y), #e))
                }
                Op::Exp(a) => {
                    let x = o(a);
                    quote!(#x.exp())
                }
                Op::Ln(a) => {
                    let x = o(a);
                    quote!(#x.ln())
                }
                Op::Sqrt(a) => {
                    let x = o(a);
                    quote!(#x.sqrt())
                }
                Op::Tanh(a) => {
                    let x = o(a);
                    quote!(#x.tanh())
                }
                Op::Sinh(a) => {
                    let x = o(a);
                    quote!(#x.sinh())
                }
                Op::Cosh(a) => {
                    let x = o(a);
                    quote!(#x.cosh())
                }
                Op::Select(a, b, t, e) => {
                    let (x, y, t, e) = (o(a), o(b), o(t), o(e));
                    quote!((if #x > #y { #t } else { #e }))
                }
            };
            let leaf = matches!(self.nodes[i], Op::Num(_) | Op::In(_));
            if uses[i] > 1 && !leaf {
                let name = format_ident!("m_{}", stmts.len());
                stmts.push(quote!(let #name = #expr;));
                code[i] = Some(quote!(#name));
            } else {
                code[i] = Some(expr);
            }
        }
        let outs: Vec<TokenStream> = outputs
            .iter()
            .map(|&o| code[o].clone().expect("outputs are needed"))
            .collect();
        let value = if outs.len() == 1 {
            quote!(#(#outs)*)
        } else {
            quote!((#(#outs),*))
        };
        quote!({ #(#stmts)* #value })
    }
}

/// Whether a reciprocal is used elsewhere than in one product (then it is bound, not folded
/// into a division).
fn needed_alone(uses: &[usize], node: usize) -> bool {
    uses[node] > 1
}

fn operands(op: Op) -> Vec<usize> {
    match op {
        Op::Num(_) | Op::In(_) => vec![],
        Op::Add(a, b) | Op::Mul(a, b) => vec![a, b],
        Op::Neg(a)
        | Op::Recip(a)
        | Op::Exp(a)
        | Op::Ln(a)
        | Op::Sqrt(a)
        | Op::Tanh(a)
        | Op::Sinh(a)
        | Op::Cosh(a) => vec![a],
        Op::Select(a, b, t, e) => vec![a, b, t, e],
    }
}

// The constants of the De Groote et al. (2016) curves as `sympy.physics.biomechanics`
// defines them (`armdyn_muscle::curves`'s defaults, which the generated code is tested
// against).
const TENDON: [f64; 4] = [0.2, 0.995, 0.25, 33.93669377311689];
const PASSIVE: [f64; 2] = [0.6, 4.0];
const ACTIVE: [f64; 12] = [
    0.814, 1.06, 0.162, 0.0633, 0.433, 0.717, -0.0299, 0.2, 0.1, 1.0, 0.354, 0.0,
];
// c₀ = −0.318 is De Groote's fitted constant, not −1/π.
#[allow(clippy::approx_constant)]
const VELOCITY: [f64; 4] = [-0.318, -8.149, -0.374, 0.886];

impl Scalars {
    /// `f̃ᵀ(l̃ᵀ) = c₀ exp(c₃ (l̃ᵀ − c₁)) − c₂`.
    fn tendon_curve(&mut self, l: usize) -> usize {
        let [c0, c1, c2, c3] = TENDON.map(|c| self.num(c));
        let d = self.sub(l, c1);
        let x = self.mul(c3, d);
        let e = self.exp(x);
        let t = self.mul(c0, e);
        self.sub(t, c2)
    }

    /// `f̃ᴾᴱ(l̃ᴹ) = (exp(c₁ (l̃ᴹ − 1)/c₀) − 1) / (exp(c₁) − 1)`.
    fn passive_curve(&mut self, l: usize) -> usize {
        let [c0, c1] = PASSIVE;
        let one = self.num(1.0);
        let d = self.sub(l, one);
        // As armdyn-muscle evaluates it: c₁ (l − 1) / c₀.
        let (c1n, c0n) = (self.num(c1), self.num(c0));
        let x = self.mul(c1n, d);
        let x = self.div(x, c0n);
        let e = self.exp(x);
        let num = self.sub(e, one);
        let den = self.num(c1.exp() - 1.0);
        self.div(num, den)
    }

    /// `f̃ᴸ(l̃ᴹ) = Σₖ hₖ exp(−½ ((l̃ᴹ − cₖ)/(w₀ₖ + w₁ₖ l̃ᴹ))²)`.
    fn active_curve(&mut self, l: usize) -> usize {
        let mut sum = self.num(0.0);
        for k in 0..3 {
            let [h, centre, w0, w1] = [
                ACTIVE[4 * k],
                ACTIVE[4 * k + 1],
                ACTIVE[4 * k + 2],
                ACTIVE[4 * k + 3],
            ];
            let c = self.num(centre);
            let num = self.sub(l, c);
            let (w0, w1) = (self.num(w0), self.num(w1));
            let wl = self.mul(w1, l);
            let den = self.add(w0, wl);
            let z = self.div(num, den);
            let zz = self.mul(z, z);
            let mh = self.num(-0.5);
            let x = self.mul(mh, zz);
            let e = self.exp(x);
            let h = self.num(h);
            let t = self.mul(h, e);
            sum = self.add(sum, t);
        }
        sum
    }

    /// `f̃ⱽ(ṽ) = c₀ ln(x + √(x² + 1)) + c₃`, `x = c₁ ṽ + c₂`.
    fn velocity_curve(&mut self, v: usize) -> usize {
        let [c0, c1, c2, c3] = VELOCITY.map(|c| self.num(c));
        let cv = self.mul(c1, v);
        let x = self.add(cv, c2);
        let xx = self.mul(x, x);
        let one = self.num(1.0);
        let s = self.add(xx, one);
        let r = self.sqrt(s);
        let arg = self.add(x, r);
        let l = self.ln(arg);
        let t = self.mul(c0, l);
        self.add(t, c3)
    }

    /// `ṽ = (sinh((f − c₃)/c₀) − c₂)/c₁`.
    fn velocity_inverse(&mut self, f: usize) -> usize {
        let [c0, c1, c2, c3] = VELOCITY.map(|c| self.num(c));
        let d = self.sub(f, c3);
        let x = self.div(d, c0);
        let s = self.sinh(x);
        let n = self.sub(s, c2);
        self.div(n, c1)
    }

    /// Rigid tendon: the tendon force at inputs `(l, l̇, a)` = inputs 0, 1, 2.
    fn rigid_tendon(&mut self, m: &MuscleSpec) -> usize {
        let (l, v, a) = (self.input(0), self.input(1), self.input(2));
        let l_opt = self.num(m.optimal_fiber_length);
        let slack = self.num(m.tendon_slack_length);
        let x = self.sub(l, slack);
        let h = m.optimal_fiber_length * m.optimal_pennation_angle.sin();
        // lᴹ = √(x² + h²), cos α = x/lᴹ (with α_opt = 0: lᴹ = x, cos α = 1).
        let (fiber, cos) = if h == 0.0 {
            (x, self.num(1.0))
        } else {
            let xx = self.mul(x, x);
            let hh = self.num(h * h);
            let s = self.add(xx, hh);
            let fiber = self.sqrt(s);
            (fiber, self.div(x, fiber))
        };
        let vc = self.mul(v, cos);
        let vmax = self.num(m.max_contraction_velocity * m.optimal_fiber_length);
        let vn = self.div(vc, vmax);
        let ln = self.div(fiber, l_opt);
        let fa = self.active_curve(ln);
        let fv = self.velocity_curve(vn);
        let fp = self.passive_curve(ln);
        let afa = self.mul(a, fa);
        let active = self.mul(afa, fv);
        let beta = self.num(m.fiber_damping);
        let damping = self.mul(beta, vn);
        let sum = self.add(active, fp);
        let normalized = self.add(sum, damping);
        let fmax = self.num(m.max_isometric_force);
        let fiber_force = self.mul(fmax, normalized);
        let cos_opt = self.num(m.optimal_pennation_angle.cos());
        self.mul(fiber_force, cos_opt)
    }

    /// Elastic tendon: `(F, dl̃ᴹ/dt)` at inputs `(l, l̃ᴹ, a)` = inputs 0, 3, 2.
    fn elastic_tendon(&mut self, m: &MuscleSpec) -> (usize, usize) {
        let (l, a, fiber) = (self.input(0), self.input(2), self.input(3));
        let sin = m.optimal_pennation_angle.sin();
        let l_opt = self.num(m.optimal_fiber_length);
        let (along, cos) = if sin == 0.0 {
            (self.mul(l_opt, fiber), self.num(1.0))
        } else {
            let ff = self.mul(fiber, fiber);
            let ss = self.num(sin * sin);
            let d = self.sub(ff, ss);
            let r = self.sqrt(d);
            let along = self.mul(l_opt, r);
            let den = self.mul(l_opt, fiber);
            (along, self.div(along, den))
        };
        let d = self.sub(l, along);
        let slack = self.num(m.tendon_slack_length);
        let lt = self.div(d, slack);
        let tendon = self.tendon_curve(lt);
        let fa = self.active_curve(fiber);
        let drive = self.mul(a, fa);
        let fp = self.passive_curve(fiber);
        let t = self.div(tendon, cos);
        let n = self.sub(t, fp);
        let f = self.div(n, drive);
        let v = self.velocity_inverse(f);
        let vmax = self.num(m.max_contraction_velocity);
        let rate = self.mul(vmax, v);
        let fmax = self.num(m.max_isometric_force);
        (self.mul(fmax, tendon), rate)
    }

    /// `ȧ` at inputs `(a, e)` = inputs 0, 1.
    fn activation(&mut self, m: &MuscleSpec) -> usize {
        let (a, e) = (self.input(0), self.input(1));
        let half = self.num(0.5);
        let k = self.num(1.5);
        let ka = self.mul(k, a);
        let s = self.add(half, ka);
        let ea = self.sub(e, a);
        match m.activation {
            ActivationLaw::DeGroote2016 => {
                // f = ½ tanh(b (e − a)) + ½; ȧ = (f/(τ_a s) + s (1 − f)/τ_d)(e − a).
                let b = self.num(10.0);
                let x = self.mul(b, ea);
                let t = self.tanh(x);
                let ht = self.mul(half, t);
                let f = self.add(ht, half);
                let ta = self.num(m.activation_time_constant);
                let tas = self.mul(ta, s);
                let first = self.div(f, tas);
                let one = self.num(1.0);
                let omf = self.sub(one, f);
                let so = self.mul(s, omf);
                let td = self.num(m.deactivation_time_constant);
                let second = self.div(so, td);
                let sum = self.add(first, second);
                self.mul(sum, ea)
            }
            ActivationLaw::Thelen2003 => {
                // τ = τ_a s while e > a, else τ_d / s; ȧ = (e − a)/τ.
                let ta = self.num(m.activation_time_constant);
                let td = self.num(m.deactivation_time_constant);
                let up = self.mul(ta, s);
                let down = self.div(td, s);
                let tau = self.select(e, a, up, down);
                self.div(ea, tau)
            }
        }
    }
}

/// Why a model's muscles cannot be generated.
pub fn unsupported(muscles: &[MuscleSpec]) -> Option<String> {
    let first = muscles.first()?;
    for m in muscles {
        if m.family != MuscleFamily::DeGroote2016 {
            return Some(format!(
                "muscle {}: generated musculoskeletal code supports the De Groote 2016 family only",
                m.name
            ));
        }
        if m.tendon != first.tendon {
            return Some(format!(
                "muscle {}: every muscle of a generated arm needs the same tendon kind as `{}`",
                m.name, first.name
            ));
        }
    }
    None
}

/// The `Musculoskeletal` implementation of the arm of `options` (whose skeleton `generate`
/// emits from `d`) driven by `muscles`.
///
/// # Errors
///
/// A path without an exact closed form, a family other than De Groote 2016, or muscles with
/// different tendon kinds.
pub fn generate_muscles(
    d: &Dynamics,
    muscles: &[MuscleSpec],
    o: &Options,
) -> Result<TokenStream, String> {
    if let Some(problem) = unsupported(muscles) {
        return Err(problem);
    }
    if muscles.is_empty() {
        return Ok(TokenStream::new());
    }
    let equations = muscle_equations(&d.model, &d.symbols, muscles).map_err(|e| e.to_string())?;
    let n = d.dof();
    let k = muscles.len();
    let rt = &o.runtime;
    let (nn, kk) = (Literal::usize_unsuffixed(n), Literal::usize_unsuffixed(k));
    let lit = |x: f64| literal(rt, x);

    // The paths.
    // With `simd` (no derivatives) the body is for `T: SimdRealField` (`SimdMusculoskeletal`).
    let paths = |with_derivatives: bool, simd: bool| -> TokenStream {
        let mut e = Emitter::new(&d.symbols, o.params, rt.clone());
        if simd {
            e = e.simd();
        }
        // The trigonometric polynomials of the geometric paths, in one body.
        let mut polys: Vec<TrigPoly> = Vec::new();
        for eq in &equations {
            if let PathFormula::Segments {
                squares,
                half_slopes,
            } = &eq.path
            {
                for (s, h) in squares.iter().zip(half_slopes) {
                    polys.push(s.clone());
                    polys.extend(h.iter().cloned());
                    if with_derivatives {
                        for hj in h {
                            polys.extend((0..n).map(|kq| hj.derivative_angle(kq)));
                        }
                    }
                }
            }
        }
        let exprs = emit_outputs(&mut e, &polys);
        let (head, _) = e.finish();
        let bound: Vec<Ident> = (0..exprs.len()).map(|i| format_ident!("g_{}", i)).collect();
        let binds = exprs
            .iter()
            .zip(&bound)
            .map(|(ex, id)| quote!(let #id = #ex;));
        let mut cursor = 0usize;
        let mut body = Vec::new();
        for (i, eq) in equations.iter().enumerate() {
            let ii = Literal::usize_unsuffixed(i);
            match &eq.path {
                PathFormula::Polynomial { a0, a1, a2, a3 } => {
                    let mut length = lit(*a0);
                    for j in 0..n {
                        let jj = Literal::usize_unsuffixed(j);
                        let (c1, c2, c3) = (lit(a1[j]), lit(a2[j]), lit(a3[j]));
                        let dj = format_ident!("d_{}_{}", i, j);
                        body.push(quote!(let #dj = q[#jj] - #c3;));
                        length = quote!(#length + (#c1 + #c2 * #dj) * #dj);
                        let two = lit(2.0);
                        body.push(quote!(arms[(#jj, #ii)] = -#c1 - #two * #c2 * #dj;));
                        if with_derivatives {
                            let c = lit(-2.0 * a2[j]);
                            body.push(quote!(darms[#ii][(#jj, #jj)] = #c;));
                        }
                    }
                    body.push(quote!(lengths[#ii] = #length;));
                }
                PathFormula::Segments { squares, .. } => {
                    let mut length = Vec::new();
                    let mut arm_terms: Vec<Vec<TokenStream>> = vec![Vec::new(); n];
                    let mut darm_terms: Vec<Vec<TokenStream>> = vec![Vec::new(); n * n];
                    for s in 0..squares.len() {
                        let sq = &bound[cursor];
                        let h: Vec<&Ident> = (0..n).map(|j| &bound[cursor + 1 + j]).collect();
                        let root = format_ident!("root_{}_{}", i, s);
                        if simd {
                            body.push(quote!(let #root = #sq.simd_sqrt();));
                        } else {
                            body.push(quote!(let #root = #sq.sqrt();));
                        }
                        length.push(quote!(#root));
                        for j in 0..n {
                            let hj = h[j];
                            arm_terms[j].push(quote!(#hj / #root));
                        }
                        if with_derivatives {
                            let base = cursor + 1 + n;
                            for j in 0..n {
                                for kq in 0..n {
                                    let dh = &bound[base + j * n + kq];
                                    let (hj, hk) = (h[j], h[kq]);
                                    darm_terms[j * n + kq]
                                        .push(quote!(#dh / #root + #hj * #hk / (#sq * #root)));
                                }
                            }
                            cursor += 1 + n + n * n;
                        } else {
                            cursor += 1 + n;
                        }
                    }
                    body.push(quote!(lengths[#ii] = #(#length)+*;));
                    for j in 0..n {
                        let jj = Literal::usize_unsuffixed(j);
                        let t = &arm_terms[j];
                        body.push(quote!(arms[(#jj, #ii)] = #(#t)+*;));
                        if with_derivatives {
                            for kq in 0..n {
                                let kk2 = Literal::usize_unsuffixed(kq);
                                let t = &darm_terms[j * n + kq];
                                body.push(quote!(darms[#ii][(#jj, #kk2)] = #(#t)+*;));
                            }
                        }
                    }
                }
            }
        }
        let bind_p = (o.params == ParamsMode::Fields).then(|| quote!(let p = &self.params;));
        let darms_init = with_derivatives.then(
            || quote!(let mut darms = [#rt::nalgebra::SMatrix::<T, #nn, #nn>::zeros(); #kk];),
        );
        let value = if with_derivatives {
            quote!((#rt::MusclePaths { lengths, moment_arms: arms }, darms))
        } else {
            quote!(#rt::MusclePaths { lengths, moment_arms: arms })
        };
        quote! {
            #bind_p
            #head
            #(#binds)*
            let mut lengths = #rt::nalgebra::SVector::<T, #kk>::zeros();
            let mut arms = #rt::nalgebra::SMatrix::<T, #nn, #kk>::zeros();
            #darms_init
            #(#body)*
            #value
        }
    };
    let paths_body = paths(false, true);
    let path_derivatives_body = paths(true, false);
    Ok(musculoskeletal_items(
        muscles,
        o,
        n,
        &paths_body,
        &path_derivatives_body,
    ))
}

/// The items every generated musculoskeletal arm has, planar or spatial: its `MUSCLES` and
/// `STATE` constants and its `SimdMusculoskeletal` and `Musculoskeletal` implementations, the
/// musculotendons and activation laws emitted from [`Scalars`] graphs, the paths from the
/// bodies given (`paths_body` for `T: SimdRealField`, the value of a `MusclePaths`;
/// `path_derivatives_body` for `T: RealField`, a `(MusclePaths, [SMatrix<T, N, N>; K])`; both
/// read `q` and `self`). `muscles` is not empty and passes [`unsupported`].
pub(crate) fn musculoskeletal_items(
    muscles: &[MuscleSpec],
    o: &Options,
    n: usize,
    paths_body: &TokenStream,
    path_derivatives_body: &TokenStream,
) -> TokenStream {
    let first = &muscles[0];
    let k = muscles.len();
    let elastic = first.tendon == TendonKind::Elastic;
    let x = if elastic { 2 * n + 2 * k } else { 2 * n + k };
    let rt = &o.runtime;
    let vis = &o.vis;
    let name = Ident::new(&o.type_name, Span::call_site());
    let (nn, kk, xx) = (
        Literal::usize_unsuffixed(n),
        Literal::usize_unsuffixed(k),
        Literal::usize_unsuffixed(x),
    );
    let vn = quote!(#rt::nalgebra::SVector<T, #nn>);
    let vk = quote!(#rt::nalgebra::SVector<T, #kk>);
    let mnn = quote!(#rt::nalgebra::SMatrix<T, #nn, #nn>);
    let lit = |x: f64| literal(rt, x);

    // The musculotendons and the activation laws, muscle by muscle.
    let inputs = |i: usize| {
        let ii = Literal::usize_unsuffixed(i);
        vec![
            quote!(length[#ii]),
            quote!(velocity[#ii]),
            quote!(activation[#ii]),
            quote!(fiber[#ii]),
        ]
    };
    let mut forces = Vec::new();
    let mut partials = Vec::new();
    let mut rates = Vec::new();
    let mut rate_partials = Vec::new();
    for (i, m) in muscles.iter().enumerate() {
        let ii = Literal::usize_unsuffixed(i);
        let mut g = Scalars::default();
        if elastic {
            let (f, r) = g.elastic_tendon(m);
            let value = g.emit(&[f, r], &inputs(i), rt, true);
            forces.push(quote!((force[#ii], rate[#ii]) = #value;));
            let dl = g.partials(&[f, r], 0);
            let da = g.partials(&[f, r], 2);
            let df = g.partials(&[f, r], 3);
            let value = g.emit(
                &[f, r, dl[0], df[0], dl[1], da[1], df[1]],
                &inputs(i),
                rt,
                false,
            );
            partials.push(quote! {
                (
                    out.force[#ii],
                    out.fiber_rate[#ii],
                    out.dforce_dlength[#ii],
                    out.dforce_dfiber[#ii],
                    out.drate_dlength[#ii],
                    out.drate_dactivation[#ii],
                    out.drate_dfiber[#ii],
                ) = #value;
            });
        } else {
            let f = g.rigid_tendon(m);
            let value = g.emit(&[f], &inputs(i), rt, true);
            forces.push(quote!(force[#ii] = #value;));
            let dl = g.partials(&[f], 0)[0];
            let dv = g.partials(&[f], 1)[0];
            let da = g.partials(&[f], 2)[0];
            let value = g.emit(&[f, dl, dv, da], &inputs(i), rt, false);
            partials.push(quote! {
                (
                    out.force[#ii],
                    out.dforce_dlength[#ii],
                    out.dforce_dvelocity[#ii],
                    out.dforce_dactivation[#ii],
                ) = #value;
            });
        }
        let mut g = Scalars::default();
        let r = g.activation(m);
        let act_inputs = vec![quote!(activation[#ii]), quote!(excitation[#ii])];
        let value = g.emit(&[r], &act_inputs, rt, true);
        rates.push(quote!(rate[#ii] = #value;));
        let da = g.partials(&[r], 0)[0];
        let de = g.partials(&[r], 1)[0];
        let value = g.emit(&[r, da, de], &act_inputs, rt, false);
        rate_partials.push(quote! {
            (out.rate[#ii], out.drate_dactivation[#ii], out.drate_dexcitation[#ii]) = #value;
        });
    }

    let names: Vec<&str> = muscles.iter().map(|m| m.name.as_str()).collect();
    let slack: Vec<TokenStream> = muscles.iter().map(|m| lit(m.tendon_slack_length)).collect();
    let tendon = if elastic {
        quote!(#rt::TendonCompliance::Elastic)
    } else {
        quote!(#rt::TendonCompliance::Rigid)
    };
    let layout = if elastic {
        format!(
            " The state is `x = (q, q̇, a, l̃ᴹ)`: {x} entries ({n} joints, {k} muscles, elastic tendons)."
        )
    } else {
        format!(
            " The state is `x = (q, q̇, a)`: {x} entries ({n} joints, {k} muscles, rigid tendons)."
        )
    };
    let muscles_doc = format!(" Number of muscles ({k}).");
    let state_doc = format!(" Size of the musculoskeletal state ({x}).");
    let zero = quote!(#rt::nalgebra::SVector::<T, #kk>::zeros());
    quote! {
        impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> #name<T> {
            #[doc = #muscles_doc]
            #vis const MUSCLES: usize = #kk;
            #[doc = #state_doc]
            #[doc = #layout]
            #vis const STATE: usize = #xx;
        }

        #[allow(unused_variables, unused_mut, unused_parens, clippy::all)]
        impl<T: #rt::nalgebra::SimdRealField + ::core::marker::Copy> #rt::SimdMusculoskeletal<T, #nn, #kk, #xx> for #name<T> {
            #[inline]
            fn simd_tendon_slack_lengths(&self) -> #vk {
                #rt::nalgebra::SVector::<T, #kk>::from([#(#slack),*])
            }

            #[inline]
            fn simd_muscle_paths(&self, q: &#vn) -> #rt::MusclePaths<T, #nn, #kk> {
                #paths_body
            }

            #[inline]
            fn simd_musculotendon(&self, length: &#vk, velocity: &#vk, activation: &#vk, fiber: &#vk) -> (#vk, #vk) {
                let mut force = #zero;
                let mut rate = #zero;
                #(#forces)*
                (force, rate)
            }

            #[inline]
            fn simd_activation_rates(&self, activation: &#vk, excitation: &#vk) -> #vk {
                let mut rate = #zero;
                #(#rates)*
                rate
            }
        }

        #[allow(unused_variables, unused_mut, unused_parens, clippy::all)]
        impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> #rt::Musculoskeletal<T, #nn, #kk, #xx> for #name<T> {
            const TENDON: #rt::TendonCompliance = #tendon;
            const MUSCLE_NAMES: [&'static str; #kk] = [#(#names),*];

            #[inline]
            fn tendon_slack_lengths(&self) -> #vk {
                #rt::SimdMusculoskeletal::<T, #nn, #kk, #xx>::simd_tendon_slack_lengths(self)
            }

            #[inline]
            fn muscle_paths(&self, q: &#vn) -> #rt::MusclePaths<T, #nn, #kk> {
                #rt::SimdMusculoskeletal::<T, #nn, #kk, #xx>::simd_muscle_paths(self, q)
            }

            #[inline]
            fn muscle_path_derivatives(&self, q: &#vn) -> (#rt::MusclePaths<T, #nn, #kk>, [#mnn; #kk]) {
                #path_derivatives_body
            }

            #[inline]
            fn musculotendon(&self, length: &#vk, velocity: &#vk, activation: &#vk, fiber: &#vk) -> (#vk, #vk) {
                #rt::SimdMusculoskeletal::<T, #nn, #kk, #xx>::simd_musculotendon(self, length, velocity, activation, fiber)
            }

            #[inline]
            fn musculotendon_partials(&self, length: &#vk, velocity: &#vk, activation: &#vk, fiber: &#vk) -> #rt::MusculotendonPartials<T, #kk> {
                let mut out = #rt::MusculotendonPartials {
                    force: #zero,
                    dforce_dlength: #zero,
                    dforce_dvelocity: #zero,
                    dforce_dactivation: #zero,
                    dforce_dfiber: #zero,
                    fiber_rate: #zero,
                    drate_dlength: #zero,
                    drate_dactivation: #zero,
                    drate_dfiber: #zero,
                };
                #(#partials)*
                out
            }

            #[inline]
            fn activation_rates(&self, activation: &#vk, excitation: &#vk) -> #vk {
                #rt::SimdMusculoskeletal::<T, #nn, #kk, #xx>::simd_activation_rates(self, activation, excitation)
            }

            #[inline]
            fn activation_partials(&self, activation: &#vk, excitation: &#vk) -> #rt::ActivationPartials<T, #kk> {
                let mut out = #rt::ActivationPartials {
                    rate: #zero,
                    drate_dactivation: #zero,
                    drate_dexcitation: #zero,
                };
                #(#rate_partials)*
                out
            }
        }
    }
}

/// The number `x` in `T` (a negative one as the negation of its magnitude).
fn literal(rt: &TokenStream, x: f64) -> TokenStream {
    let l = Literal::f64_suffixed(x.abs());
    if x < 0.0 {
        quote!((-#rt::nalgebra::convert::<f64, T>(#l)))
    } else {
        quote!(#rt::nalgebra::convert::<f64, T>(#l))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Evaluates a graph at `inputs` (f64), to check the differentiation rules.
    fn eval(g: &Scalars, node: usize, inputs: &[f64]) -> f64 {
        let mut v = vec![0.0; g.nodes.len()];
        for i in 0..=node {
            v[i] = match g.nodes[i] {
                Op::Num(b) => f64::from_bits(b),
                Op::In(k) => inputs[k],
                Op::Add(a, b) => v[a] + v[b],
                Op::Mul(a, b) => v[a] * v[b],
                Op::Neg(a) => -v[a],
                Op::Recip(a) => 1.0 / v[a],
                Op::Exp(a) => v[a].exp(),
                Op::Ln(a) => v[a].ln(),
                Op::Sqrt(a) => v[a].sqrt(),
                Op::Tanh(a) => v[a].tanh(),
                Op::Sinh(a) => v[a].sinh(),
                Op::Cosh(a) => v[a].cosh(),
                Op::Select(a, b, t, e) => {
                    if v[a] > v[b] {
                        v[t]
                    } else {
                        v[e]
                    }
                }
            };
        }
        v[node]
    }

    #[test]
    fn symbolic_partials_match_central_differences() {
        // Every rule in one expression: sinh, cosh, tanh, exp, ln, sqrt, 1/x, a select.
        let mut g = Scalars::default();
        let (x, y) = (g.input(0), g.input(1));
        let xy = g.mul(x, y);
        let t = g.tanh(xy);
        let s = g.sinh(x);
        let e = g.exp(y);
        let l = g.ln(e);
        let r = g.sqrt(x);
        let q = g.div(s, r);
        let sum = g.add(t, q);
        let sum = g.add(sum, l);
        let sel = g.select(x, y, sum, xy);
        let c = g.cosh(sel);
        for (x0, y0) in [(0.7, 0.3), (0.4, 1.1), (1.3, -0.2)] {
            for k in 0..2 {
                let d = g.partials(&[c], k)[0];
                let h = 1e-6;
                let mut p = [x0, y0];
                p[k] += h;
                let up = eval(&g, c, &p);
                p[k] -= 2.0 * h;
                let down = eval(&g, c, &p);
                let fd = (up - down) / (2.0 * h);
                let got = eval(&g, d, &[x0, y0]);
                assert!(
                    (got - fd).abs() < 1e-7 * fd.abs().max(1.0),
                    "{k}: {got} vs {fd}"
                );
            }
        }
    }
}
