//! The control laws lane by lane: the predefined-time manifold and reaching terms (eq 25,
//! 28–30, 46–53), the command filter (spec §5) and the RBF network (eq 13–14, 35), for
//! blocks of any width `W`. Each is the scalar code's expression with the same operations
//! in the same order; only `powf`, `exp` and `sin_cos` are the lane-wise [`vmath`] ones.

use super::lanes::{F, V3};
use super::vmath;
use crate::control::{PtsmcAttitude, PtsmcPosition};
use crate::estimator::rbf::RbfInput;
use crate::estimator::RbfNetwork;
use crate::plant::NominalModel;

/// α V^{−η/2} + β V^{η/2} with V = ½n² and the power V^{η/2} (`ptsmc::power_gain`):
/// 0 at n = 0; below n = 1e-150 (where V underflows) the lane is computed as the scalar
/// code does, with glibc.
#[inline(always)]
fn power_gain<const W: usize>(n: F<W>, alpha: f64, beta: f64, eta: f64) -> F<W> {
    let h = eta / 2.0;
    let p = vmath::powf(0.5 * n * n, h);
    let mut g = alpha / p + beta * p;
    let tiny = n.lt(F::splat(1e-150));
    if tiny.any() {
        for i in 0..W {
            let n = n.0[i];
            if n < 1e-150 {
                g.0[i] = alpha * 2f64.powf(h) * n.powf(-eta) + beta * 2f64.powf(-h) * n.powf(eta);
            }
        }
    }
    n.eq(F::zero()).select(F::zero(), g)
}

/// The manifold Ψ of eq 25 (`ptsmc::PredefinedTime`) and the reaching term of eq 30/53.
#[derive(Debug, Clone, Copy)]
pub struct Manifold {
    k: f64,
    alpha: f64,
    beta: f64,
    eta: f64,
    eps: f64,
    /// (½ε²)^{η/2} by glibc: V^{η/2} of Ψ̇ where ‖E‖ < ε_sing.
    p_eps: f64,
    /// reaching gain k′, α, cβ, η
    reach: (f64, f64, f64, f64),
}

impl Manifold {
    fn new(m: crate::control::ptsmc::PredefinedTime, reach: (f64, f64, f64, f64)) -> Self {
        let v = 0.5 * m.eps * m.eps;
        Self {
            k: m.k,
            alpha: m.alpha,
            beta: m.beta,
            eta: m.eta,
            eps: m.eps,
            p_eps: v.powf(m.eta / 2.0),
            reach,
        }
    }

    /// The position loop's manifold and reaching term (eq 25, 30).
    pub fn position(c: &PtsmcPosition) -> Self {
        let cb = 2f64.powf(c.eta2 / 2.0) * c.beta2;
        Self::new(c.manifold(), (c.k2_prime(), c.alpha2, cb, c.eta2))
    }

    /// The attitude loop's (eq 47, 53).
    pub fn attitude(c: &PtsmcAttitude) -> Self {
        Self::new(
            c.manifold(),
            (c.k4_prime(), c.alpha4, 1.0 * c.beta4, c.eta4),
        )
    }

    /// Errors and sliding variable S = Ė + Ψ(E) (eq 28 / 47), and V^{η/2} of Ψ̇.
    #[inline(always)]
    pub fn surface<const W: usize>(&self, e: V3<W>, e_dot: V3<W>) -> Surface<W> {
        let n = e.norm();
        let psi = e.scale(self.k * power_gain(n, self.alpha, self.beta, self.eta));
        // Ψ̇ evaluates V at max(‖E‖, ε): the same V^{η/2} unless ‖E‖ < ε
        let h = self.eta / 2.0;
        let small = n.lt(F::splat(self.eps)).or(n.is_nan());
        let p = if small.any() {
            let nn = n.max(F::splat(self.eps));
            let p = vmath::powf(0.5 * nn * nn, h);
            n.lt(F::splat(self.eps)).select(F::splat(self.p_eps), p)
        } else {
            vmath::powf(0.5 * n * n, h)
        };
        Surface {
            e,
            e_dot,
            s: e_dot.plus(&psi),
            n,
            p,
        }
    }

    /// Ψ̇ = k [g′(V)(EᵀĖ) E + g(V) Ė] (`PredefinedTime::psi_dot`).
    #[inline(always)]
    pub fn psi_dot<const W: usize>(&self, s: &Surface<W>) -> V3<W> {
        let n = s.n.max(F::splat(self.eps));
        let v = 0.5 * n * n;
        let h = self.eta / 2.0;
        let p = s.p;
        let g = self.alpha / p + self.beta * p;
        let gp = h * (self.beta * p - self.alpha / p) / v;
        s.e.scale(gp * s.e.dot(&s.e_dot))
            .plus(&s.e_dot.scale(g))
            .scale1(self.k)
    }

    /// k′(α V^{−η/2} + cβ V^{η/2}) S (eq 30 / 53).
    #[inline(always)]
    pub fn reaching<const W: usize>(&self, s: &V3<W>) -> V3<W> {
        let (k, alpha, beta, eta) = self.reach;
        s.scale(k * power_gain(s.norm(), alpha, beta, eta))
    }
}

/// One loop's surface in lanes.
#[derive(Debug, Clone, Copy)]
pub struct Surface<const W: usize> {
    /// E.
    pub e: V3<W>,
    /// Ė.
    pub e_dot: V3<W>,
    /// S.
    pub s: V3<W>,
    /// ‖E‖ (`math::norm`).
    n: F<W>,
    /// V^{η/2} at max(‖E‖, ε_sing).
    p: F<W>,
}

/// U of eq 30 (`PtsmcPosition::control`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn position_control<const W: usize>(
    m: &Manifold,
    c: &PtsmcPosition,
    model: &NominalModel,
    s: &Surface<W>,
    vel: &V3<W>,
    a_d: &V3<W>,
    f_hat_z: F<W>,
) -> V3<W> {
    let reach = m.reaching(&s.s);
    let k = V3::splat(&model.drag_per_mass);
    let g = V3::splat(&model.gravity_vector());
    let f_hat = V3::new(F::zero(), F::zero(), f_hat_z);
    let sw = match c.boundary_layer {
        None => V3::new(s.s.x.sign(), s.s.y.sign(), s.s.z.sign()),
        Some(d) => V3::new(s.s.x.sat(d), s.s.y.sat(d), s.s.z.sat(d)),
    };
    reach
        .negate()
        .plus(a_d)
        .plus(&k.cmul(vel))
        .plus(&g)
        .minus(&m.psi_dot(s))
        .minus(&f_hat)
        .minus(&sw.scale1(c.epsilon_n))
}

/// τ of eq 53 (`PtsmcAttitude::control`).
#[inline(always)]
pub fn attitude_control<const W: usize>(m: &Manifold, s: &Surface<W>, a_ddot: &V3<W>) -> V3<W> {
    a_ddot.minus(&m.psi_dot(s)).minus(&m.reaching(&s.s))
}

/// ẍ_f of the command filter (`CommandFilter::accel`).
#[inline(always)]
pub fn filter_accel<const W: usize>(omega: f64, input: &V3<W>, x: &V3<W>, v: &V3<W>) -> V3<W> {
    input
        .minus(x)
        .scale1(omega * omega)
        .minus(&v.scale1(2.0 * omega))
}

/// The RBF network's constants.
#[derive(Debug, Clone)]
pub struct Rbf {
    inputs: Vec<RbfInput>,
    centers: Vec<f64>,
    nodes: usize,
    inv_two_b2: f64,
    gamma: f64,
    c_w: f64,
    leak: f64,
    power: f64,
}

impl Rbf {
    /// From a ready network.
    pub fn new(net: &RbfNetwork) -> Self {
        Self {
            inputs: net.inputs.clone(),
            centers: net.centers.clone(),
            nodes: net.nodes(),
            inv_two_b2: net.inv_two_b2,
            gamma: net.gamma,
            c_w: net.c_w,
            leak: net.leak,
            power: net.power,
        }
    }

    /// f̂_z = Ŵᵀh (eq 13–14) and the driving terms Γ h s_z, written into `drive`.
    #[inline(always)]
    pub fn estimate<const W: usize>(&self, s: &Surface<W>, w: &[F<W>], drive: &mut [F<W>]) -> F<W> {
        let m = self.inputs.len();
        let mut input = [F::zero(); 3];
        for (k, inp) in self.inputs.iter().enumerate().take(3) {
            input[k] = match inp {
                RbfInput::Ez => s.e.z,
                RbfInput::EzDot => s.e_dot.z,
                RbfInput::Sz => s.s.z,
            };
        }
        let mut f = F::zero();
        for j in 0..self.nodes {
            let c = &self.centers[j * m..(j + 1) * m];
            let mut d2 = (input[0] - c[0]) * (input[0] - c[0]);
            for (k, ck) in c.iter().enumerate().skip(1) {
                d2 = d2 + (input[k] - *ck) * (input[k] - *ck);
            }
            let h = vmath::exp(-d2 * self.inv_two_b2);
            f = if j == 0 { w[0] * h } else { f + w[j] * h };
            drive[j] = self.gamma * h * s.s.z;
        }
        f
    }

    /// Ŵ̇ = drive − c_w sig(Ŵ)^{1+η₂} − α₂υŴ (eq 35), `RbfNetwork::weight_rate`.
    #[inline(always)]
    pub fn weight_rate<const W: usize>(&self, drive: &[F<W>], w: &[F<W>], dw: &mut [F<W>]) {
        for j in 0..self.nodes {
            let sig = vmath::powf(w[j].abs(), self.power) * w[j].sign();
            dw[j] = drive[j] - self.c_w * sig - self.leak * w[j];
        }
    }
}
