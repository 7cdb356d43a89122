//! The predefined-time terms every PTSMC loop is built from (eq 25, 28, 30, 47, 53;
//! Lemma 1; docs/model.md §4), written once for any [`Real`]: at `f64` for one agent, at
//! [`crate::math::lanes::F`] for a block of agents in the batched kernel — the manifold Ψ
//! with its rate Ψ̇, and the reaching term.

use crate::math::{Mask, Real, Vec3, V3};
use std::f64::consts::PI;

/// Default ε_sing: negative powers of ‖E‖ that multiply anything but E itself are
/// evaluated at max(‖E‖, ε_sing) (docs/model.md).
pub const EPS_SING: f64 = 1e-6;

/// k = π / (2 η T √(αβ)): the gain of a predefined-time term that converges within T
/// (Lemma 1; eq 25, 30, 47, 53).
pub fn predefined_gain(tc: f64, alpha: f64, beta: f64, eta: f64) -> f64 {
    PI / (2.0 * eta * tc * (alpha * beta).sqrt())
}

/// The predefined-time manifold Ψ(E) = k (α V^{−η/2} + β V^{η/2}) E with V = ½‖E‖²
/// and k = π / (2 η T_c √(αβ)) (eq 25, Lemma 1): Ė = −Ψ(E) reaches 0 within T_c.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredefinedTime {
    /// Gain k.
    pub k: f64,
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// η ∈ (0, 1).
    pub eta: f64,
    /// Singularity guard ε_sing.
    pub eps: f64,
}

/// One loop's errors and sliding variable, with what Ψ̇ reuses of them.
#[derive(Debug, Clone, Copy)]
pub struct Sliding<R> {
    /// E.
    pub e: V3<R>,
    /// Ė.
    pub e_dot: V3<R>,
    /// S = Ė + Ψ(E) (eq 28 / 47).
    pub s: V3<R>,
    /// ‖E‖ (`math::norm`).
    n: R,
    /// V^{η/2} at max(‖E‖, ε_sing).
    p: R,
}

impl<R: Copy> Sliding<R> {
    /// The same errors with the sliding variable `s` computed elsewhere (bit for bit the
    /// same S: the one-agent laws keep the [`super::Surface`] the estimator read).
    pub fn with_s(self, s: V3<R>) -> Self {
        Self { s, ..self }
    }
}

impl PredefinedTime {
    /// The manifold whose reduced dynamics converge within `tc` seconds.
    pub fn new(tc: f64, alpha: f64, beta: f64, eta: f64, eps: f64) -> Self {
        Self {
            k: predefined_gain(tc, alpha, beta, eta),
            alpha,
            beta,
            eta,
            eps,
        }
    }

    /// Ψ(E) = k(αV^{−η/2} + βV^{η/2})E, continuous and exactly 0 at E = 0. One `powf`.
    ///
    /// ```
    /// use skyform::control::PtsmcPosition;
    /// use skyform::math::Vec3;
    /// let m = PtsmcPosition::default().manifold();
    /// assert_eq!(m.psi(&Vec3::zeros()), Vec3::zeros());
    /// // Ψ points along E
    /// assert!(m.psi(&Vec3::new(0.1, 0.0, 0.0)).x > 0.0);
    /// ```
    pub fn psi(&self, e: &Vec3) -> Vec3 {
        let e = V3::from(*e);
        e.scale(power_gain(e.norm(), self.alpha, self.beta, self.eta) * self.k)
            .into()
    }

    /// Ψ̇ = k [g′(V)(EᵀĖ) E + g(V) Ė] with V evaluated at max(‖E‖, ε_sing),
    /// g(V) = αV^{−η/2} + βV^{η/2}, g′(V) = (η/2)(βV^{η/2−1} − αV^{−η/2−1}). One `powf`.
    pub fn psi_dot(&self, e: &Vec3, e_dot: &Vec3) -> Vec3 {
        let (e, e_dot) = (V3::from(*e), V3::from(*e_dot));
        let n = e.norm();
        let p = self.power_at(n);
        self.rate(&e, &e_dot, n, p).into()
    }

    /// E, Ė, S = Ė + Ψ(E) (eq 28 / 47) and the power Ψ̇ reuses.
    #[inline(always)]
    pub fn sliding<R: Real>(&self, e: V3<R>, e_dot: V3<R>) -> Sliding<R> {
        let n = e.norm();
        let psi = e.scale(power_gain(n, self.alpha, self.beta, self.eta) * self.k);
        Sliding {
            e,
            e_dot,
            s: e_dot.plus(&psi),
            n,
            p: self.power_at(n),
        }
    }

    /// Ψ̇ of a loop's errors.
    #[inline(always)]
    pub fn psi_dot_of<R: Real>(&self, s: &Sliding<R>) -> V3<R> {
        self.rate(&s.e, &s.e_dot, s.n, s.p)
    }

    /// V^{η/2} with V = ½ max(n, ε_sing)²; below ε_sing the constant by glibc.
    #[inline(always)]
    fn power_at<R: Real>(&self, n: R) -> R {
        let h = self.eta / 2.0;
        let eps = R::splat(self.eps);
        let small = n.lt(eps).or(n.is_nan());
        if small.any() {
            let nn = n.max(eps);
            let p = (R::splat(0.5) * nn * nn).powf(h);
            let p_eps = (0.5 * self.eps * self.eps).powf(h);
            R::select(n.lt(eps), R::splat(p_eps), p)
        } else {
            (R::splat(0.5) * n * n).powf(h)
        }
    }

    /// k [g′(V)(EᵀĖ) E + g(V) Ė] given ‖E‖ and V^{η/2} at max(‖E‖, ε_sing).
    #[inline(always)]
    fn rate<R: Real>(&self, e: &V3<R>, e_dot: &V3<R>, n: R, p: R) -> V3<R> {
        let n = n.max(R::splat(self.eps));
        let v = R::splat(0.5) * n * n;
        let h = self.eta / 2.0;
        let g = R::splat(self.alpha) / p + p * self.beta;
        let gp = (p * self.beta - R::splat(self.alpha) / p) * h / v;
        e.scale(gp * e.dot(e_dot))
            .plus(&e_dot.scale(g))
            .scale1(self.k)
    }
}

/// α V^{−η/2} + β V^{η/2} with V = ½n², written so that it never overflows: the caller
/// multiplies it by a vector of norm n, and n·V^{−η/2} ~ n^{1−η} → 0 as n → 0.
/// 0 at n = 0 (the product's limit); below n = 1e-150, where V underflows,
/// V^{±η/2} = 2^{∓η/2} n^{±η} by glibc.
#[inline(always)]
fn power_gain<R: Real>(n: R, alpha: f64, beta: f64, eta: f64) -> R {
    let h = eta / 2.0;
    let p = (R::splat(0.5) * n * n).powf(h);
    let mut g = R::splat(alpha) / p + p * beta;
    let tiny = n.lt(R::splat(1e-150));
    if tiny.any() {
        let below =
            n.map(|n| alpha * 2f64.powf(h) * n.powf(-eta) + beta * 2f64.powf(-h) * n.powf(eta));
        g = R::select(tiny, below, g);
    }
    R::select(n.eq(R::zero()), R::zero(), g)
}

/// The predefined-time reaching term k′(α V^{−η/2} + c β V^{η/2}) S with V = ½‖S‖²
/// (eq 30 with c = 2^{η/2}; eq 53 with c = 1). Continuous and 0 at S = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reaching {
    /// k′ = π / (2 η T √(αβ)).
    pub k: f64,
    /// α.
    pub alpha: f64,
    /// c β.
    pub c_beta: f64,
    /// η.
    pub eta: f64,
}

impl Reaching {
    /// The term of predefined time `tc`, with c multiplying β.
    pub fn new(tc: f64, alpha: f64, beta: f64, eta: f64, c: f64) -> Self {
        Self {
            k: predefined_gain(tc, alpha, beta, eta),
            alpha,
            c_beta: c * beta,
            eta,
        }
    }

    /// k′(α V^{−η/2} + c β V^{η/2}) S.
    #[inline(always)]
    pub fn term<R: Real>(&self, s: &V3<R>) -> V3<R> {
        s.scale(power_gain(s.norm(), self.alpha, self.c_beta, self.eta) * self.k)
    }
}
