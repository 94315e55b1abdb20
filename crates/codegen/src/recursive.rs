//! Inverse dynamics as unrolled, straight-line recursive Newton–Euler code, and the mass matrix
//! and forward dynamics by the recursive algorithms.
//!
//! The canonical Lagrangian form of `M q̈ + C + G` grows like n³–n⁴ terms; evaluating it is
//! the fastest scheme for one or two links, but beyond that the recursive formulation, which
//! computes the same torques in O(n), wins. For relative joint angles it reads, with
//! `φᵢ = q₁ + … + qᵢ`, `ωᵢ = q̇₁ + … + q̇ᵢ`, `αᵢ = q̈₁ + … + q̈ᵢ`, the link direction
//! `uᵢ = (sin φᵢ, −cos φᵢ)` and its normal `wᵢ = (cos φᵢ, sin φᵢ)`:
//!
//! ```text
//! a₁ = (0, g)                                    (gravity as an upward base acceleration)
//! tᵢ = αᵢ wᵢ − ωᵢ² uᵢ
//! a_cᵢ = aᵢ + rᵢ tᵢ,    aᵢ₊₁ = aᵢ + lᵢ tᵢ        (centre of mass and next joint)
//! Fᵢ = mᵢ a_cᵢ + Fᵢ₊₁                            (force on link i at joint i)
//! Nᵢ = Iᵢ αᵢ + rᵢ uᵢ × mᵢ a_cᵢ + lᵢ uᵢ × Fᵢ₊₁ + Nᵢ₊₁
//! τᵢ = Nᵢ + bᵢ q̇ᵢ
//! ```
//!
//! The mass matrix of four or more links is an unrolled composite rigid body algorithm
//! (O(n²), see [`composite`]) instead of the Lagrangian form's O(n³) terms and n(n − 1)/2
//! cosines of angle sums, and `forward_dynamics` of three or more links computes the link
//! angles' sines and cosines once for both M and the bias forces before its Cholesky solve.
//!
//! Tests check them against the Lagrangian form they replace and the reference RNEA.

use armdyn_symbolic::{Dynamics, ParameterKind};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::ParamsMode;
use crate::emit::OpCount;

/// Whether the recursive scheme is used for a model: relative angles and three or more links.
pub(crate) fn applies(d: &Dynamics) -> bool {
    d.model.angles == armdyn_model::AngleConvention::Relative && d.dof() >= 3
}

struct Ctx<'a> {
    d: &'a Dynamics,
    mode: ParamsMode,
    rt: &'a TokenStream,
}

impl Ctx<'_> {
    fn literal(&self, x: f64) -> TokenStream {
        let rt = self.rt;
        let lit = Literal::f64_suffixed(x);
        quote!(#rt::nalgebra::convert::<f64, T>(#lit))
    }

    fn param(&self, q: ParameterKind, link: Option<usize>) -> TokenStream {
        let v = match link {
            Some(i) => self.d.symbols.param(q, i),
            None => self.d.symbols.gravity(),
        };
        match self.mode {
            ParamsMode::Fields => {
                let f = Ident::new(&self.d.symbols.field_name(v), Span::call_site());
                quote!(p.#f)
            }
            ParamsMode::Constants => self.literal(self.d.symbols.values()[v as usize]),
        }
    }
}

/// The body of `inverse_dynamics` (`with_acceleration`) or `bias_forces` (q̈ = 0); `simd` for
/// a `SimdDynamics` method (lane-wise names of the trigonometric functions).
pub(crate) fn body(
    d: &Dynamics,
    mode: ParamsMode,
    rt: &TokenStream,
    with_acceleration: bool,
    simd: bool,
) -> (TokenStream, OpCount) {
    let (trig, mut ops) = angles(d.dof(), simd, rt);
    let (rest, more) = newton_euler(d, mode, rt, with_acceleration);
    plus(&mut ops, &more);
    let bind = (mode == ParamsMode::Fields).then(|| quote!(let p = &self.params;));
    (quote!(#bind #trig #rest), ops)
}

fn plus(ops: &mut OpCount, more: &OpCount) {
    ops.adds += more.adds;
    ops.muls += more.muls;
    ops.trig += more.trig;
}

fn id(name: &str, i: usize) -> Ident {
    format_ident!("{}_{}", name, i)
}

/// The absolute link angles `φᵢ = q₁ + … + qᵢ` (`phi_i`) and their sines and cosines (`s_i`,
/// `c_i`), shared by the recursive bodies, all in one call of the runtime's
/// `trig::sin_cos_of` (`simd_sin_cos_of` for `simd`): vector code for `f64`, the scalar's own
/// `sin_cos` otherwise.
fn angles(n: usize, simd: bool, rt: &TokenStream) -> (TokenStream, OpCount) {
    let mut ops = OpCount::default();
    let mut s = Vec::new();
    let mut phis = Vec::new();
    let mut pairs = Vec::new();
    for i in 0..n {
        let j = Literal::usize_unsuffixed(i);
        let (phi, si, ci) = (id("phi", i), id("s", i), id("c", i));
        if i == 0 {
            s.push(quote!(let #phi = q[0];));
        } else {
            let pp = id("phi", i - 1);
            s.push(quote!(let #phi = #pp + q[#j];));
            ops.adds += 1;
        }
        pairs.push(quote!((#si, #ci)));
        phis.push(phi);
        ops.trig += 1;
    }
    let f = if simd {
        quote!(simd_sin_cos_of)
    } else {
        quote!(sin_cos_of)
    };
    if n > 0 {
        s.push(quote!(let [#(#pairs),*] = #rt::trig::#f([#(#phis),*]);));
    }
    (quote!(#(#s)*), ops)
}

/// Recursive Newton–Euler after [`angles`]: the torques as an `SVector` expression.
fn newton_euler(
    d: &Dynamics,
    mode: ParamsMode,
    rt: &TokenStream,
    with_acceleration: bool,
) -> (TokenStream, OpCount) {
    let cx = Ctx { d, mode, rt };
    let n = d.dof();
    let mut ops = OpCount::default();
    let mut s = Vec::new();
    let g = cx.param(ParameterKind::Gravity, None);
    let zero = cx.literal(0.0);
    s.push(quote!(let ax_0 = #zero; let ay_0 = #g;));
    // Forward pass: rates, accelerations of each joint and centre of mass.
    for i in 0..n {
        let j = Literal::usize_unsuffixed(i);
        let (om, al) = (id("om", i), id("al", i));
        let (si, ci) = (id("s", i), id("c", i));
        if i == 0 {
            s.push(quote!(let #om = qd[0];));
        } else {
            let po = id("om", i - 1);
            s.push(quote!(let #om = #po + qd[#j];));
            ops.adds += 1;
        }
        let om2 = id("om2", i);
        s.push(quote!(let #om2 = #om * #om;));
        ops.muls += 1;
        let (tx, ty) = (id("tx", i), id("ty", i));
        if with_acceleration {
            if i == 0 {
                s.push(quote!(let #al = qdd[0];));
            } else {
                let pa = id("al", i - 1);
                s.push(quote!(let #al = #pa + qdd[#j];));
                ops.adds += 1;
            }
            // t = α w − ω² u = (α c − ω² s, α s + ω² c)
            s.push(quote! {
                let #tx = #al * #ci - #om2 * #si;
                let #ty = #al * #si + #om2 * #ci;
            });
            ops.muls += 4;
            ops.adds += 2;
        } else {
            s.push(quote! {
                let #tx = -(#om2 * #si);
                let #ty = #om2 * #ci;
            });
            ops.muls += 2;
        }
        let (ax, ay) = (id("ax", i), id("ay", i));
        let (cxn, cyn) = (id("acx", i), id("acy", i));
        let r = cx.param(ParameterKind::Com, Some(i));
        let m = cx.param(ParameterKind::Mass, Some(i));
        let (mx, my) = (id("mx", i), id("my", i));
        s.push(quote! {
            let #cxn = #ax + #r * #tx;
            let #cyn = #ay + #r * #ty;
            let #mx = #m * #cxn;
            let #my = #m * #cyn;
        });
        ops.muls += 4;
        ops.adds += 2;
        if i + 1 < n {
            let l = cx.param(ParameterKind::Length, Some(i));
            let (nx, ny) = (id("ax", i + 1), id("ay", i + 1));
            s.push(quote! {
                let #nx = #ax + #l * #tx;
                let #ny = #ay + #l * #ty;
            });
            ops.muls += 2;
            ops.adds += 2;
        }
    }
    // Backward pass: forces and moments about each joint.
    let mut taus = Vec::with_capacity(n);
    for i in (0..n).rev() {
        let (si, ci) = (id("s", i), id("c", i));
        let (mx, my) = (id("mx", i), id("my", i));
        let (fx, fy, nn) = (id("fx", i), id("fy", i), id("n", i));
        let r = cx.param(ParameterKind::Com, Some(i));
        let inertia = cx.param(ParameterKind::Inertia, Some(i));
        // u × v = s·v_y + c·v_x for u = (s, −c).
        let own = if with_acceleration {
            let al = id("al", i);
            ops.muls += 1;
            ops.adds += 1;
            quote!(#inertia * #al + #r * (#si * #my + #ci * #mx))
        } else {
            quote!(#r * (#si * #my + #ci * #mx))
        };
        ops.muls += 3;
        ops.adds += 1;
        if i + 1 == n {
            s.push(quote! {
                let #fx = #mx;
                let #fy = #my;
                let #nn = #own;
            });
        } else {
            let l = cx.param(ParameterKind::Length, Some(i));
            let (px, py, pn) = (id("fx", i + 1), id("fy", i + 1), id("n", i + 1));
            s.push(quote! {
                let #fx = #mx + #px;
                let #fy = #my + #py;
                let #nn = #own + #l * (#si * #py + #ci * #px) + #pn;
            });
            ops.muls += 3;
            ops.adds += 5;
        }
        let b = cx.param(ParameterKind::Damping, Some(i));
        let j = Literal::usize_unsuffixed(i);
        taus.push(quote!(#nn + #b * qd[#j]));
        ops.muls += 1;
        ops.adds += 1;
    }
    taus.reverse();
    let nlit = Literal::usize_unsuffixed(n);
    let body = quote! {
        #(#s)*
        #rt::nalgebra::SVector::<T, #nlit>::from([#(#taus),*])
    };
    (body, ops)
}

/// Whether `mass_matrix` is the composite rigid body algorithm: relative angles and four or
/// more links. With three links the Lagrangian form (three cosines and parameter sums) is
/// still the faster one.
pub(crate) fn composite_applies(d: &Dynamics) -> bool {
    applies(d) && d.dof() >= 4
}

/// The body of `mass_matrix`: an unrolled composite rigid body algorithm (O(n²)); `simd` as
/// for [`body`].
pub(crate) fn mass_matrix_body(
    d: &Dynamics,
    mode: ParamsMode,
    rt: &TokenStream,
    simd: bool,
) -> (TokenStream, OpCount) {
    let (trig, mut ops) = angles(d.dof(), simd, rt);
    let (rest, more) = composite(d, mode, rt);
    plus(&mut ops, &more);
    let bind =
        (mode == ParamsMode::Fields).then(|| quote!(let p = &self.params; let h = &self.hoisted;));
    (quote!(#bind #trig #rest), ops)
}

/// The body of `forward_dynamics`: the angles once, the mass matrix by [`composite`], the bias
/// forces by [`newton_euler`] with `q̈ = 0`, then the runtime's fixed-size Cholesky solve
/// (every component NaN if `M` is not positive definite, as the trait's default).
pub(crate) fn forward_dynamics_body(
    d: &Dynamics,
    mode: ParamsMode,
    rt: &TokenStream,
) -> (TokenStream, OpCount) {
    let n = d.dof();
    let (trig, mut ops) = angles(n, false, rt);
    let (mass, more) = composite(d, mode, rt);
    plus(&mut ops, &more);
    let (bias, more) = newton_euler(d, mode, rt, false);
    plus(&mut ops, &more);
    // τ − bias; the factorization and the two substitutions.
    ops.adds += n + n * (n - 1) * (n + 4) / 6 + n * (n - 1);
    ops.muls += n * (n - 1) * (n + 4) / 6 + n * (n - 1) + 2 * n;
    let bind = (mode == ParamsMode::Fields).then(|| quote!(let p = &self.params;));
    let hoisted = (hoisted_len(d, mode) > 0).then(|| quote!(let h = &self.hoisted;));
    let nan = quote!(#rt::nalgebra::convert::<f64, T>(f64::NAN));
    let body = quote! {
        #bind
        #hoisted
        #trig
        let mass = { #mass };
        let bias = { #bias };
        match #rt::linalg::solve_spd(&mass, &(tau - bias)) {
            ::core::result::Result::Ok(qdd) => qdd,
            ::core::result::Result::Err(_) => #rt::nalgebra::SVector::repeat(#nan),
        }
    };
    (body, ops)
}

/// The mass matrix after [`angles`] as an `SMatrix` expression, by the composite rigid body
/// algorithm written out for a planar chain with relative angles. With the link direction
/// `uᵢ = (sin φᵢ, −cos φᵢ)`, `pᵢ` the position of joint i and `cₖ = pₖ + rₖ uₖ`, the links
/// `k ≥ b` moved by joint b form one rigid body with mass `μ_b = Σₖ₍ₖ≥b₎ mₖ`, first moment
/// `h_b = Σ mₖ (cₖ − p_b)` and moment of inertia `K_b = Σ (Iₖ + mₖ |cₖ − p_b|²)` about joint b:
///
/// ```text
/// h_b = (m_b r_b + l_b μ_{b+1}) u_b + h_{b+1}
/// K_b = I_b + m_b r_b² + l_b² μ_{b+1} + K_{b+1} + 2 l_b u_b · h_{b+1}
/// M_bb = K_b,    M_ab = M_{a+1,b} + l_a u_a · h_b   (a < b; joint a turns the same body
///                                                     about a point l_a u_a further back)
/// ```
///
/// since a unit rate of joint a moves a point x with velocity `ẑ × (x − p_a)` and
/// `M_ab = Σₖ₍ₖ≥b₎ Iₖ + mₖ (cₖ − p_a) · (cₖ − p_b)`.
///
/// With the parameters as fields, what depends on them alone is the arm's (see
/// [`hoisted_values`]): `w_b = m_b r_b + l_b μ_{b+1}` is `h[3b]`, `A_b = I_b + m_b r_b² +
/// l_b² μ_{b+1}` is `h[3b + 1]` and `2 l_b` is `h[3b + 2]`, so that a call computes
/// `h_b = w_b u_b + h_{b+1}` and `K_b = A_b + 2 l_b u_b · h_{b+1} + K_{b+1}`.
fn composite(d: &Dynamics, mode: ParamsMode, rt: &TokenStream) -> (TokenStream, OpCount) {
    let cx = Ctx { d, mode, rt };
    let n = d.dof();
    let mut ops = OpCount::default();
    let mut s = Vec::new();
    let two = cx.literal(2.0);
    // Backward over the bodies: μ, h, K.
    for b in (0..n).rev() {
        if hoisted_len(d, mode) > 0 {
            let slot = |k: usize| {
                let k = Literal::usize_unsuffixed(3 * b + k);
                quote!(h[#k])
            };
            let (w, a, two_l) = (slot(0), slot(1), slot(2));
            let (si, ci) = (id("s", b), id("c", b));
            let (hx, hy, kk) = (id("hx", b), id("hy", b), id("kk", b));
            if b + 1 == n {
                s.push(quote! {
                    let #hx = #w * #si;
                    let #hy = -(#w * #ci);
                    let #kk = #a;
                });
                ops.muls += 2;
            } else {
                let (hx1, hy1, kk1) = (id("hx", b + 1), id("hy", b + 1), id("kk", b + 1));
                s.push(quote! {
                    let #hx = #w * #si + #hx1;
                    let #hy = #hy1 - #w * #ci;
                    let #kk = #a + #two_l * (#si * #hx1 - #ci * #hy1) + #kk1;
                });
                ops.muls += 5;
                ops.adds += 5;
            }
            continue;
        }
        let m = cx.param(ParameterKind::Mass, Some(b));
        let r = cx.param(ParameterKind::Com, Some(b));
        let inertia = cx.param(ParameterKind::Inertia, Some(b));
        let (si, ci) = (id("s", b), id("c", b));
        let (mu, hx, hy, kk, w) = (
            id("mu", b),
            id("hx", b),
            id("hy", b),
            id("kk", b),
            id("w", b),
        );
        let mr = id("mr", b);
        s.push(quote!(let #mr = #m * #r;));
        ops.muls += 1;
        if b + 1 == n {
            s.push(quote! {
                let #mu = #m;
                let #hx = #mr * #si;
                let #hy = -(#mr * #ci);
                let #kk = #inertia + #mr * #r;
            });
            ops.muls += 3;
            ops.adds += 1;
        } else {
            let l = cx.param(ParameterKind::Length, Some(b));
            let (mu1, hx1, hy1, kk1) = (
                id("mu", b + 1),
                id("hx", b + 1),
                id("hy", b + 1),
                id("kk", b + 1),
            );
            s.push(quote! {
                let #mu = #m + #mu1;
                let #w = #mr + #l * #mu1;
                let #hx = #w * #si + #hx1;
                let #hy = #hy1 - #w * #ci;
                let #kk = #inertia + #mr * #r + #l * (#l * #mu1 + #two * (#si * #hx1 - #ci * #hy1)) + #kk1;
            });
            ops.muls += 9;
            ops.adds += 9;
        }
    }
    // The link vectors l_a u_a and the columns upwards from the diagonal.
    let entry = |a: usize, b: usize| format_ident!("m_{}_{}", a.min(b), a.max(b));
    for a in 0..n.saturating_sub(1) {
        let l = cx.param(ParameterKind::Length, Some(a));
        let (si, ci, ex, ey) = (id("s", a), id("c", a), id("ex", a), id("ey", a));
        s.push(quote!(let #ex = #l * #si; let #ey = #l * #ci;));
        ops.muls += 2;
    }
    for b in 0..n {
        let (kk, hx, hy) = (id("kk", b), id("hx", b), id("hy", b));
        let diag = entry(b, b);
        s.push(quote!(let #diag = #kk;));
        for a in (0..b).rev() {
            let (this, below) = (entry(a, b), entry(a + 1, b));
            let (ex, ey) = (id("ex", a), id("ey", a));
            s.push(quote!(let #this = #below + (#ex * #hx - #ey * #hy);));
            ops.muls += 2;
            ops.adds += 2;
        }
    }
    let entries = (0..n * n).map(|k| entry(k / n, k % n));
    let nlit = Literal::usize_unsuffixed(n);
    let body = quote! {
        #(#s)*
        #rt::nalgebra::SMatrix::<T, #nlit, #nlit>::from_row_slice(&[#(#entries),*])
    };
    (body, ops)
}

/// How many values [`hoisted_values`] gives: three per link where `mass_matrix` is the
/// composite rigid body algorithm and the parameters are fields, else none.
pub(crate) fn hoisted_len(d: &Dynamics, mode: ParamsMode) -> usize {
    if mode == ParamsMode::Fields && composite_applies(d) {
        3 * d.dof()
    } else {
        0
    }
}

/// The body of `hoisted_values(p)`: what the composite rigid body algorithm of [`composite`]
/// needs from the parameters alone, once per parameter set, from the tip (`μ_b = m_b +
/// μ_{b+1}`, `μ_{n+1} = 0`): `[w_b, A_b, 2 l_b]` for each link `b`, with `w_b = m_b r_b + l_b
/// μ_{b+1}` and `A_b = I_b + m_b r_b² + l_b² μ_{b+1}`. An empty array where
/// [`hoisted_len`] is 0.
pub(crate) fn hoisted_values(d: &Dynamics, mode: ParamsMode, rt: &TokenStream) -> TokenStream {
    if hoisted_len(d, mode) == 0 {
        return quote!([]);
    }
    let cx = Ctx { d, mode, rt };
    let n = d.dof();
    let two = cx.literal(2.0);
    let mut s = Vec::new();
    for b in (0..n).rev() {
        let m = cx.param(ParameterKind::Mass, Some(b));
        let r = cx.param(ParameterKind::Com, Some(b));
        let l = cx.param(ParameterKind::Length, Some(b));
        let inertia = cx.param(ParameterKind::Inertia, Some(b));
        let (mu, mr, w, a, two_l) = (
            id("mu", b),
            id("mr", b),
            id("w", b),
            id("a", b),
            id("two_l", b),
        );
        s.push(quote!(let #mr = #m * #r; let #two_l = #two * #l;));
        if b + 1 == n {
            s.push(quote! {
                let #mu = #m;
                let #w = #mr;
                let #a = #inertia + #mr * #r;
            });
        } else {
            let mu1 = id("mu", b + 1);
            s.push(quote! {
                let #mu = #m + #mu1;
                let #w = #mr + #l * #mu1;
                let #a = #inertia + #mr * #r + #l * (#l * #mu1);
            });
        }
    }
    let values = (0..n).flat_map(|b| [id("w", b), id("a", b), id("two_l", b)]);
    quote! {
        #(#s)*
        [#(#values),*]
    }
}
