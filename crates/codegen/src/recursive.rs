//! Inverse dynamics as unrolled, straight-line recursive Newton–Euler code.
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
//! Tests check it against the Lagrangian form it replaces.

use armdyn_symbolic::{Dynamics, Quantity};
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

    fn param(&self, q: Quantity, link: Option<usize>) -> TokenStream {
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

/// The body of `inverse_dynamics` (`with_acceleration`) or `bias_forces` (q̈ = 0).
pub(crate) fn body(
    d: &Dynamics,
    mode: ParamsMode,
    rt: &TokenStream,
    with_acceleration: bool,
    simd: bool,
) -> (TokenStream, OpCount) {
    let cx = Ctx { d, mode, rt };
    let n = d.dof();
    let mut ops = OpCount::default();
    let mut s = Vec::new();
    if mode == ParamsMode::Fields {
        s.push(quote!(let p = &self.params;));
    }
    let id = |name: &str, i: usize| format_ident!("{}_{}", name, i);
    let g = cx.param(Quantity::Gravity, None);
    let zero = cx.literal(0.0);
    s.push(quote!(let ax_0 = #zero; let ay_0 = #g;));
    // Forward pass: angles, rates, accelerations of each joint and centre of mass.
    for i in 0..n {
        let j = Literal::usize_unsuffixed(i);
        let (phi, om, al) = (id("phi", i), id("om", i), id("al", i));
        let (si, ci) = (id("s", i), id("c", i));
        if i == 0 {
            s.push(quote!(let #phi = q[0]; let #om = qd[0];));
        } else {
            let (pp, po) = (id("phi", i - 1), id("om", i - 1));
            s.push(quote!(let #phi = #pp + q[#j]; let #om = #po + qd[#j];));
            ops.adds += 2;
        }
        s.push(if simd {
            quote!(let (#si, #ci) = #phi.simd_sin_cos();)
        } else {
            quote!(let (#si, #ci) = #phi.sin_cos();)
        });
        ops.trig += 1;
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
        let r = cx.param(Quantity::Com, Some(i));
        let m = cx.param(Quantity::Mass, Some(i));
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
            let l = cx.param(Quantity::Length, Some(i));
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
        let r = cx.param(Quantity::Com, Some(i));
        let inertia = cx.param(Quantity::Inertia, Some(i));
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
            let l = cx.param(Quantity::Length, Some(i));
            let (px, py, pn) = (id("fx", i + 1), id("fy", i + 1), id("n", i + 1));
            s.push(quote! {
                let #fx = #mx + #px;
                let #fy = #my + #py;
                let #nn = #own + #l * (#si * #py + #ci * #px) + #pn;
            });
            ops.muls += 3;
            ops.adds += 5;
        }
        let b = cx.param(Quantity::Damping, Some(i));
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
