//! Hairer's DOP853: the explicit Dormand–Prince Runge–Kutta method of order 8 with embedded
//! error estimators of orders 5 and 3 and a continuous extension of order 7 (Hairer, Nørsett &
//! Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., II.5 and II.6; the
//! coefficients are those of Hairer's `dop853.f`). It is `ode113`'s place in the lecture's table
//! of solvers: for tight tolerances, where its order 8 takes far fewer steps than the
//! Dormand–Prince 5(4) pair of [`integrate_dopri5`](crate::ode::integrate_dopri5).
//!
//! A step of size `h` from `(t, x)` has 12 stages `kᵢ = f(t + cᵢh, x + h Σⱼ<ᵢ aᵢⱼ kⱼ)`,
//! `k₁ = f(t, x)` being the last evaluation of the previous step (FSAL: `k₁₃ = f(t + h, x₁)`),
//! so 12 evaluations per accepted step. The solution is `x₁ = x + h Σ bᵢ kᵢ` (order 8).
//!
//! Nothing here allocates on the heap; outputs go to an [`Observer`].

// The coefficients keep the 30 digits of `dop853.f`, more than an f64 holds.
#![allow(clippy::excessive_precision)]

use armdyn_runtime::nalgebra::SMatrix;

use crate::driver::{self, Attempt, Dense, End, PiController, Stepper};
use crate::ode::{
    Dopri5Params, Observer, OdeError, OdeSystem, OutputTimes, Stats, all_finite, eval,
};

// Nodes cᵢ (c₁ = 0, c₁₂ = c₁₃ = 1) and the 3 extra nodes of the dense output.
const C2: f64 = 0.526001519587677318785587544488e-01;
const C3: f64 = 0.789002279381515978178381316732e-01;
const C4: f64 = 0.118350341907227396726757197510e+00;
const C5: f64 = 0.281649658092772603273242802490e+00;
const C6: f64 = 0.333333333333333333333333333333e+00;
const C7: f64 = 0.25e+00;
const C8: f64 = 0.307692307692307692307692307692e+00;
const C9: f64 = 0.651282051282051282051282051282e+00;
const C10: f64 = 0.6e+00;
const C11: f64 = 0.857142857142857142857142857142e+00;
const C14: f64 = 0.1e+00;
const C15: f64 = 0.2e+00;
const C16: f64 = 0.777777777777777777777777777778e+00;

const A21: f64 = 5.26001519587677318785587544488e-2;
const A31: f64 = 1.97250569845378994544595329183e-2;
const A32: f64 = 5.91751709536136983633785987549e-2;
const A41: f64 = 2.95875854768068491816892993775e-2;
const A43: f64 = 8.87627564304205475450678981324e-2;
const A51: f64 = 2.41365134159266685502369798665e-1;
const A53: f64 = -8.84549479328286085344864962717e-1;
const A54: f64 = 9.24834003261792003115737966543e-1;
const A61: f64 = 3.7037037037037037037037037037e-2;
const A64: f64 = 1.70828608729473871279604482173e-1;
const A65: f64 = 1.25467687566822425016691814123e-1;
const A71: f64 = 3.7109375e-2;
const A74: f64 = 1.70252211019544039314978060272e-1;
const A75: f64 = 6.02165389804559606850219397283e-2;
const A76: f64 = -1.7578125e-2;
const A81: f64 = 3.70920001185047927108779319836e-2;
const A84: f64 = 1.70383925712239993810214054705e-1;
const A85: f64 = 1.07262030446373284651809199168e-1;
const A86: f64 = -1.53194377486244017527936158236e-2;
const A87: f64 = 8.27378916381402288758473766002e-3;
const A91: f64 = 6.24110958716075717114429577812e-1;
const A94: f64 = -3.36089262944694129406857109825e0;
const A95: f64 = -8.68219346841726006818189891453e-1;
const A96: f64 = 2.75920996994467083049415600797e1;
const A97: f64 = 2.01540675504778934086186788979e1;
const A98: f64 = -4.34898841810699588477366255144e1;
const A101: f64 = 4.77662536438264365890433908527e-1;
const A104: f64 = -2.48811461997166764192642586468e0;
const A105: f64 = -5.90290826836842996371446475743e-1;
const A106: f64 = 2.12300514481811942347288949897e1;
const A107: f64 = 1.52792336328824235832596922938e1;
const A108: f64 = -3.32882109689848629194453265587e1;
const A109: f64 = -2.03312017085086261358222928593e-2;
const A111: f64 = -9.3714243008598732571704021658e-1;
const A114: f64 = 5.18637242884406370830023853209e0;
const A115: f64 = 1.09143734899672957818500254654e0;
const A116: f64 = -8.14978701074692612513997267357e0;
const A117: f64 = -1.85200656599969598641566180701e1;
const A118: f64 = 2.27394870993505042818970056734e1;
const A119: f64 = 2.49360555267965238987089396762e0;
const A1110: f64 = -3.0467644718982195003823669022e0;
const A121: f64 = 2.27331014751653820792359768449e0;
const A124: f64 = -1.05344954667372501984066689879e1;
const A125: f64 = -2.00087205822486249909675718444e0;
const A126: f64 = -1.79589318631187989172765950534e1;
const A127: f64 = 2.79488845294199600508499808837e1;
const A128: f64 = -2.85899827713502369474065508674e0;
const A129: f64 = -8.87285693353062954433549289258e0;
const A1210: f64 = 1.23605671757943030647266201528e1;
const A1211: f64 = 6.43392746015763530355970484046e-1;

// Weights bᵢ of the 8th-order solution (b₂ … b₅ = 0).
const B1: f64 = 5.42937341165687622380535766363e-2;
const B6: f64 = 4.45031289275240888144113950566e0;
const B7: f64 = 1.89151789931450038304281599044e0;
const B8: f64 = -5.8012039600105847814672114227e0;
const B9: f64 = 3.1116436695781989440891606237e-1;
const B10: f64 = -1.52160949662516078556178806805e-1;
const B11: f64 = 2.01365400804030348374776537501e-1;
const B12: f64 = 4.47106157277725905176885569043e-2;

// The 3rd-order estimator: b − b̂₃ has b̂₃ = (bhh₁, 0, …, bhh₂ at k₉, …, bhh₃ at k₁₂).
const BHH1: f64 = 0.244094488188976377952755905512e+00;
const BHH2: f64 = 0.733846688281611857341361741547e+00;
const BHH3: f64 = 0.220588235294117647058823529412e-01;

// The 5th-order estimator's weights e = b − b̂₅.
const ER1: f64 = 0.1312004499419488073250102996e-01;
const ER6: f64 = -0.1225156446376204440720569753e+01;
const ER7: f64 = -0.4957589496572501915214079952e+00;
const ER8: f64 = 0.1664377182454986536961530415e+01;
const ER9: f64 = -0.3503288487499736816886487290e+00;
const ER10: f64 = 0.3341791187130174790297318841e+00;
const ER11: f64 = 0.8192320648511571246570742613e-01;
const ER12: f64 = -0.2235530786388629525884427845e-01;

// The three extra stages of the continuous extension.
const A141: f64 = 5.61675022830479523392909219681e-2;
const A147: f64 = 2.53500210216624811088794765333e-1;
const A148: f64 = -2.46239037470802489917441475441e-1;
const A149: f64 = -1.24191423263816360469010140626e-1;
const A1410: f64 = 1.5329179827876569731206322685e-1;
const A1411: f64 = 8.20105229563468988491666602057e-3;
const A1412: f64 = 7.56789766054569976138603589584e-3;
const A1413: f64 = -8.298e-3;
const A151: f64 = 3.18346481635021405060768473261e-2;
const A156: f64 = 2.83009096723667755288322961402e-2;
const A157: f64 = 5.35419883074385676223797384372e-2;
const A158: f64 = -5.49237485713909884646569340306e-2;
const A1511: f64 = -1.08347328697249322858509316994e-4;
const A1512: f64 = 3.82571090835658412954920192323e-4;
const A1513: f64 = -3.40465008687404560802977114492e-4;
const A1514: f64 = 1.41312443674632500278074618366e-1;
const A161: f64 = -4.28896301583791923408573538692e-1;
const A166: f64 = -4.69762141536116384314449447206e0;
const A167: f64 = 7.68342119606259904184240953878e0;
const A168: f64 = 4.06898981839711007970213554331e0;
const A169: f64 = 3.56727187455281109270669543021e-1;
const A1613: f64 = -1.39902416515901462129418009734e-3;
const A1614: f64 = 2.9475147891527723389556272149e0;
const A1615: f64 = -9.15095847217987001081870187138e0;

// Dense output: dᵢⱼ for the 4 highest coefficients, on k₁, k₆ … k₁₆.
const D: [[f64; 12]; 4] = [
    [
        -0.84289382761090128651353491142e+01,
        0.56671495351937776962531783590e+00,
        -0.30689499459498916912797304727e+01,
        0.23846676565120698287728149680e+01,
        0.21170345824450282767155149946e+01,
        -0.87139158377797299206789907490e+00,
        0.22404374302607882758541771650e+01,
        0.63157877876946881815570249290e+00,
        -0.88990336451333310820698117400e-01,
        0.18148505520854727256656404962e+02,
        -0.91946323924783554000451984436e+01,
        -0.44360363875948939664310572000e+01,
    ],
    [
        0.10427508642579134603413151009e+02,
        0.24228349177525818288430175319e+03,
        0.16520045171727028198505394887e+03,
        -0.37454675472269020279518312152e+03,
        -0.22113666853125306036270938578e+02,
        0.77334326684722638389603898808e+01,
        -0.30674084731089398182061213626e+02,
        -0.93321305264302278729567221706e+01,
        0.15697238121770843886131091075e+02,
        -0.31139403219565177677282850411e+02,
        -0.93529243588444783865713862664e+01,
        0.35816841486394083752465898540e+02,
    ],
    [
        0.19985053242002433820987653617e+02,
        -0.38703730874935176555105901742e+03,
        -0.18917813819516756882830838328e+03,
        0.52780815920542364900561016686e+03,
        -0.11573902539959630126141871134e+02,
        0.68812326946963000169666922661e+01,
        -0.10006050966910838403183860980e+01,
        0.77771377980534432092869265740e+00,
        -0.27782057523535084065932004339e+01,
        -0.60196695231264120758267380846e+02,
        0.84320405506677161018159903784e+02,
        0.11992291136182789328035130030e+02,
    ],
    [
        -0.25693933462703749003312586129e+02,
        -0.15418974869023643374053993627e+03,
        -0.23152937917604549567536039109e+03,
        0.35763911791061412378285349910e+03,
        0.93405324183624310003907691704e+02,
        -0.37458323136451633156875139351e+02,
        0.10409964950896230045147246184e+03,
        0.29840293426660503123344363579e+02,
        -0.43533456590011143754432175058e+02,
        0.96324553959188282948394950600e+02,
        -0.39177261675615439165231486172e+02,
        -0.14972683625798562581422125276e+03,
    ],
];

/// One DOP853 step from `(t, x)` to `t + h`, before `f` is evaluated at the new point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dop853Step<const R: usize, const C: usize> {
    t: f64,
    h: f64,
    x: SMatrix<f64, R, C>,
    /// The 8th-order solution `x₁ = x + h Σ bᵢ kᵢ`.
    pub x_new: SMatrix<f64, R, C>,
    /// The 5th-order error estimate `e₅ = h Σ (bᵢ − b̂ᵢ⁽⁵⁾) kᵢ`.
    pub error5: SMatrix<f64, R, C>,
    /// The 3rd-order error estimate `e₃ = h Σ (bᵢ − b̂ᵢ⁽³⁾) kᵢ`.
    pub error3: SMatrix<f64, R, C>,
    // k₁, k₆ … k₁₂ (k₂ … k₅ enter neither the solution nor the dense output).
    k: [SMatrix<f64, R, C>; 8],
}

impl<const R: usize, const C: usize> Dop853Step<R, C> {
    /// Hairer's error of the step, from both estimators: with `scᵢ = atol + rtol ·
    /// max(|xᵢ|, |x₁ᵢ|)`, `E₅ = Σ (e₅ᵢ/scᵢ)²` and `E₃ = Σ (e₃ᵢ/scᵢ)²`,
    /// `err = E₅ / √(n (E₅ + 0.01 E₃))` (0 when both vanish). It behaves like `h⁸` for small
    /// `h` (the ratio `e₅²/√(e₅² + 0.01e₃²)` of an `h⁶` and an `h⁴` quantity), while staying an
    /// honest 5th-order estimate for large `h`.
    pub fn error_norm(&self, rtol: f64, atol: f64) -> f64 {
        let (mut e5, mut e3) = (0.0, 0.0);
        for i in 0..R * C {
            let sc = atol + rtol * self.x[i].abs().max(self.x_new[i].abs());
            // With atol = 0 a zero component has sc = 0; its exact zero error counts as zero.
            let ratio = |e: f64| if e == 0.0 { 0.0 } else { e / sc };
            e5 += ratio(self.error5[i]).powi(2);
            e3 += ratio(self.error3[i]).powi(2);
        }
        let deno = e5 + 0.01 * e3;
        if deno == 0.0 {
            0.0
        } else {
            e5 / (deno * (R * C) as f64).sqrt()
        }
    }

    /// The continuous extension of the step, given `k₁₃ = f(t + h, x₁)`: three more
    /// evaluations of `f`.
    ///
    /// # Errors
    ///
    /// [`OdeError::Rhs`] if `f` fails at one of them.
    pub fn dense<S: OdeSystem<R, C>>(
        &self,
        sys: &S,
        k13: &SMatrix<f64, R, C>,
        stats: &mut Stats,
    ) -> Result<Dop853Dense<R, C>, OdeError<S::Error, R, C>> {
        let (t, h, x) = (self.t, self.h, &self.x);
        let [k1, k6, k7, k8, k9, k10, k11, k12] = self.k;
        let k13 = *k13;
        let k14 = eval(
            sys,
            t + C14 * h,
            &(x + (k1 * A141
                + k7 * A147
                + k8 * A148
                + k9 * A149
                + k10 * A1410
                + k11 * A1411
                + k12 * A1412
                + k13 * A1413)
                * h),
            stats,
        )?;
        let k15 = eval(
            sys,
            t + C15 * h,
            &(x + (k1 * A151
                + k6 * A156
                + k7 * A157
                + k8 * A158
                + k11 * A1511
                + k12 * A1512
                + k13 * A1513
                + k14 * A1514)
                * h),
            stats,
        )?;
        let k16 = eval(
            sys,
            t + C16 * h,
            &(x + (k1 * A161
                + k6 * A166
                + k7 * A167
                + k8 * A168
                + k9 * A169
                + k13 * A1613
                + k14 * A1614
                + k15 * A1615)
                * h),
            stats,
        )?;
        let ks = [k1, k6, k7, k8, k9, k10, k11, k12, k13, k14, k15, k16];
        let dx = self.x_new - x;
        let mut r = [
            *x,
            dx,
            k1 * h - dx,
            dx * 2.0 - (k13 + k1) * h,
            dx,
            dx,
            dx,
            dx,
        ];
        for (row, d) in r[4..].iter_mut().zip(&D) {
            let mut sum = SMatrix::<f64, R, C>::zeros();
            for (k, &dij) in ks.iter().zip(d) {
                sum += k * dij;
            }
            *row = sum * h;
        }
        Ok(Dop853Dense { t, h, r })
    }
}

/// The 7th-order continuous extension of a DOP853 step on `[t, t + h]`:
/// `x(t + θh) ≈ r₀ + θ (r₁ + (1−θ) (r₂ + θ (r₃ + (1−θ) (r₄ + θ (r₅ + (1−θ) (r₆ + θ r₇))))))`
/// with `r₀ = x₀`, `r₁ = x₁ − x₀`, `r₂ = h k₁ − r₁`, `r₃ = 2r₁ − h (k₁₃ + k₁)` and
/// `r₃₊ₘ = h Σᵢ dₘᵢ kᵢ` (m = 1…4, over k₁, k₆ … k₁₆).
///
/// It matches `x₀`, `x₁` and the derivatives `k₁`, `k₁₃` at both ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dop853Dense<const R: usize, const C: usize> {
    t: f64,
    h: f64,
    r: [SMatrix<f64, R, C>; 8],
}

impl<const R: usize, const C: usize> Dop853Dense<R, C> {
    /// The interval `[t, t + h]` the extension covers, as `(t, h)`.
    pub fn interval(&self) -> (f64, f64) {
        (self.t, self.h)
    }

    /// The interpolated state at time `s` (meant for `s ∈ [t, t + h]`).
    pub fn eval(&self, s: f64) -> SMatrix<f64, R, C> {
        let theta = (s - self.t) / self.h;
        let theta1 = 1.0 - theta;
        let [r0, r1, r2, r3, r4, r5, r6, r7] = &self.r;
        let inner = r5 + (r6 + r7 * theta) * theta1;
        let inner = r3 + (r4 + inner * theta) * theta1;
        r0 + (r1 + (r2 + inner * theta) * theta1) * theta
    }
}

/// One DOP853 step of size `h` from `(t, x)` with `k1 = f(t, x)` already known: 11 new
/// evaluations of `f`. `f(t + h, x₁)`, the next step's `k₁`, is left to the caller.
///
/// # Errors
///
/// [`OdeError::Rhs`] if `f` fails at a stage.
pub fn dop853_step<S: OdeSystem<R, C>, const R: usize, const C: usize>(
    sys: &S,
    t: f64,
    x: &SMatrix<f64, R, C>,
    k1: &SMatrix<f64, R, C>,
    h: f64,
    stats: &mut Stats,
) -> Result<Dop853Step<R, C>, OdeError<S::Error, R, C>> {
    let k1 = *k1;
    let at = |c: f64| t + c * h;
    let k2 = eval(sys, at(C2), &(x + k1 * (h * A21)), stats)?;
    let k3 = eval(sys, at(C3), &(x + (k1 * A31 + k2 * A32) * h), stats)?;
    let k4 = eval(sys, at(C4), &(x + (k1 * A41 + k3 * A43) * h), stats)?;
    let k5 = eval(
        sys,
        at(C5),
        &(x + (k1 * A51 + k3 * A53 + k4 * A54) * h),
        stats,
    )?;
    let k6 = eval(
        sys,
        at(C6),
        &(x + (k1 * A61 + k4 * A64 + k5 * A65) * h),
        stats,
    )?;
    let k7 = eval(
        sys,
        at(C7),
        &(x + (k1 * A71 + k4 * A74 + k5 * A75 + k6 * A76) * h),
        stats,
    )?;
    let k8 = eval(
        sys,
        at(C8),
        &(x + (k1 * A81 + k4 * A84 + k5 * A85 + k6 * A86 + k7 * A87) * h),
        stats,
    )?;
    let k9 = eval(
        sys,
        at(C9),
        &(x + (k1 * A91 + k4 * A94 + k5 * A95 + k6 * A96 + k7 * A97 + k8 * A98) * h),
        stats,
    )?;
    let k10 = eval(
        sys,
        at(C10),
        &(x + (k1 * A101 + k4 * A104 + k5 * A105 + k6 * A106 + k7 * A107 + k8 * A108 + k9 * A109)
            * h),
        stats,
    )?;
    let k11 = eval(
        sys,
        at(C11),
        &(x + (k1 * A111
            + k4 * A114
            + k5 * A115
            + k6 * A116
            + k7 * A117
            + k8 * A118
            + k9 * A119
            + k10 * A1110)
            * h),
        stats,
    )?;
    let k12 = eval(
        sys,
        t + h,
        &(x + (k1 * A121
            + k4 * A124
            + k5 * A125
            + k6 * A126
            + k7 * A127
            + k8 * A128
            + k9 * A129
            + k10 * A1210
            + k11 * A1211)
            * h),
        stats,
    )?;
    let increment =
        k1 * B1 + k6 * B6 + k7 * B7 + k8 * B8 + k9 * B9 + k10 * B10 + k11 * B11 + k12 * B12;
    let x_new = x + increment * h;
    let error5 = (k1 * ER1
        + k6 * ER6
        + k7 * ER7
        + k8 * ER8
        + k9 * ER9
        + k10 * ER10
        + k11 * ER11
        + k12 * ER12)
        * h;
    let error3 = (increment - k1 * BHH1 - k9 * BHH2 - k12 * BHH3) * h;
    Ok(Dop853Step {
        t,
        h,
        x: *x,
        x_new,
        error5,
        error3,
        k: [k1, k6, k7, k8, k9, k10, k11, k12],
    })
}

/// Hairer's initial step guess for an order-8 method (`HINIT` of `dop853.f`): with the
/// weighted RMS norms `d₀ = ‖x₀‖`, `d₁ = ‖f₀‖`, `h₀ = 0.01 d₀/d₁`, one explicit Euler step
/// gives `d₂ = ‖f(t₀ + h₀, x₀ + h₀ f₀) − f₀‖ / h₀`, then `h₁ = (0.01 / max(d₁, d₂))^{1/8}` and
/// `h = min(100 h₀, h₁, max_step, t_end − t₀)`.
fn initial_step<S: OdeSystem<R, C>, const R: usize, const C: usize>(
    sys: &S,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    f0: &SMatrix<f64, R, C>,
    params: &Dopri5Params,
    span: f64,
    stats: &mut Stats,
) -> Result<f64, OdeError<S::Error, R, C>> {
    let norm = |v: &SMatrix<f64, R, C>| {
        let mut sum = 0.0;
        for i in 0..R * C {
            let sc = params.atol + params.rtol * x0[i].abs();
            let r = if v[i] == 0.0 { 0.0 } else { v[i] / sc };
            sum += r * r;
        }
        (sum / (R * C) as f64).sqrt()
    };
    let (d0, d1) = (norm(x0), norm(f0));
    let mut h0 = if d0 <= 1e-10 || d1 <= 1e-10 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(params.max_step).min(span);
    let f1 = eval(sys, t0 + h0, &(x0 + f0 * h0), stats)?;
    let d2 = norm(&(f1 - f0)) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(1.0 / 8.0)
    };
    let h = (100.0 * h0).min(h1).min(params.max_step).min(span);
    Ok(if h.is_finite() && h > 0.0 { h } else { 1e-6 })
}

/// Integrates `ẋ = f(t, x)` from `(t0, x0)` to `t_end` with the adaptive DOP853 method and
/// reports `x` at each of the sorted `output_times` (within `[t0, t_end]`) from the 7th-order
/// continuous extension ([`Dop853Dense`]) of the step that contains it, computed (3 more
/// evaluations) only for steps that contain an output time strictly inside them. Steps are
/// not shortened for outputs; the last step ends at `t_end` exactly. Returns the state at
/// `t_end`.
///
/// The error of a step is [`Dop853Step::error_norm`]; a step is accepted when `err ≤ 1`. The
/// controller is Hairer's for order 8: the next step is `h · fac`,
/// `fac = safety · err_prev^β / err^(1/8 − 0.2 β)` clamped to `[min_factor, max_factor]`, a
/// rejected step is retried with `h · max(min_factor, safety / err^(1/8 − 0.2 β))`, and the
/// step after a rejection does not grow. The fields of `params` mean what they mean for
/// [`integrate_dopri5`](crate::ode::integrate_dopri5); Hairer's DOP853 uses safety 0.9,
/// factors in `[1/3, 6]` and β = 0 ([`Dopri5Params::dop853`]).
///
/// # Errors
///
/// [`OdeError::Options`] for invalid arguments; [`OdeError::Rhs`] when `f` or the observer
/// fails (also at the extra stages of the continuous extension, which are evaluated only where
/// an output lies); [`OdeError::NonFiniteState`]; [`OdeError::StepSizeUnderflow`];
/// [`OdeError::TooManySteps`].
#[allow(clippy::too_many_arguments)]
pub fn integrate_dop853<S, O, const R: usize, const C: usize>(
    sys: &S,
    params: &Dopri5Params,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &[f64],
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    O: Observer<R, C, S::Error> + ?Sized,
{
    integrate_dop853_at(sys, params, t0, x0, t_end, output_times, observer, stats)
}

/// [`integrate_dop853`] with any [`OutputTimes`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_dop853_at<S, T, O, const R: usize, const C: usize>(
    sys: &S,
    params: &Dopri5Params,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &T,
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    T: OutputTimes + ?Sized,
    O: Observer<R, C, S::Error> + ?Sized,
{
    params.validate().map_err(OdeError::Options)?;
    let params = params.effective();
    let mut stepper = Dop853Stepper {
        params,
        control: PiController::new(
            (
                params.safety,
                params.min_factor,
                params.max_factor,
                params.beta,
            ),
            1.0 / 8.0 - 0.2 * params.beta,
            params.max_step,
        ),
        k1: SMatrix::zeros(),
        accepted: None,
    };
    match driver::drive(
        sys,
        &mut stepper,
        t0,
        x0,
        t_end,
        output_times,
        None,
        observer,
        stats,
    )? {
        End::Done(x) | End::Stopped { x, .. } => Ok(x),
    }
}

/// DOP853 as a [`Stepper`]: 12 stages with FSAL, Hairer's two-estimator error norm and the PI
/// controller of [`Dopri5Params`]; the dense output's three extra stages only when asked.
struct Dop853Stepper<const R: usize, const C: usize> {
    params: Dopri5Params,
    control: PiController,
    /// `f(t, x)` at the current point.
    k1: SMatrix<f64, R, C>,
    /// The step just accepted with its error norm and `k₁₃ = f(t + h, x₁)` (the `k1` of the
    /// next step).
    accepted: Option<(Dop853Step<R, C>, f64)>,
}

impl<const R: usize, const C: usize> Dense<R, C> for Dop853Dense<R, C> {
    fn at(&self, s: f64) -> SMatrix<f64, R, C> {
        self.eval(s)
    }
}

impl<S: OdeSystem<R, C>, const R: usize, const C: usize> Stepper<S, R, C> for Dop853Stepper<R, C> {
    type Dense = Dop853Dense<R, C>;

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
        self.k1 = eval(sys, t0, x0, stats)?;
        match self.params.initial_step {
            Some(h) => Ok(h.min(self.params.max_step)),
            None => initial_step(sys, t0, x0, &self.k1, &self.params, t_end - t0, stats),
        }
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
        // A failure at a trial stage (or at the new point) rejects the step, as a non-finite
        // error estimate does: the step shrinks towards the failure.
        let step = match dop853_step(sys, t, x, &self.k1, *h, stats) {
            Ok(step) => step,
            Err(error) => {
                stats.rejected += 1;
                self.control.failed(h);
                return Ok(Attempt::Rejected(Some(error)));
            }
        };
        let err = step.error_norm(self.params.rtol, self.params.atol);
        if err <= 1.0 {
            if !all_finite(&step.x_new) {
                stats.accepted += 1;
                return Err(OdeError::NonFiniteState {
                    t: t + *h,
                    x: step.x_new,
                });
            }
            let t_new = if last { t_end } else { t + *h };
            let k13 = match eval(sys, t_new, &step.x_new, stats) {
                Ok(k) => k,
                Err(error) => {
                    stats.rejected += 1;
                    self.control.failed(h);
                    return Ok(Attempt::Rejected(Some(error)));
                }
            };
            stats.accepted += 1;
            self.accepted = Some((step, err));
            self.k1 = k13;
            Ok(Attempt::Accepted {
                t_new,
                x_new: step.x_new,
            })
        } else {
            stats.rejected += 1;
            self.control.rejected(h, err);
            Ok(Attempt::Rejected(None))
        }
    }

    fn dense(
        &mut self,
        sys: &S,
        stats: &mut Stats,
    ) -> Result<Dop853Dense<R, C>, OdeError<S::Error, R, C>> {
        let (step, _) = self
            .accepted
            .as_ref()
            .expect("dense output of an accepted step");
        step.dense(sys, &self.k1, stats)
    }

    fn advance(
        &mut self,
        _sys: &S,
        _t: f64,
        _x: &SMatrix<f64, R, C>,
        h: &mut f64,
        _stats: &mut Stats,
    ) -> Result<bool, OdeError<S::Error, R, C>> {
        let (_, err) = self.accepted.as_ref().expect("an accepted step");
        *h = self.control.accepted(*h, *err);
        Ok(false)
    }
}

impl Dopri5Params {
    /// Hairer's DOP853 defaults with the given tolerances: no maximum step, automatic first
    /// step, safety 0.9, factors in `[1/3, 6]`, β = 0, at most 10⁷ steps.
    pub fn dop853(rtol: f64, atol: f64) -> Self {
        Dopri5Params {
            min_factor: 1.0 / 3.0,
            max_factor: 6.0,
            beta: 0.0,
            ..Dopri5Params::new(rtol, atol)
        }
    }
}
