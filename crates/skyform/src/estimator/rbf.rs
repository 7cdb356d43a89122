//! RBF neural-network estimate of f_z (eq 13–14) with the predefined-time adaptive law
//! of eq 35:
//!
//! Ŵ̇ = Γ h(I) s_z − c_w sig(Ŵ)^{1+η₂} − α₂ υ Ŵ,
//! k₂ = π/(η₂T_c2√(α₂β₂)), C = (2+η₂)/(1+η₂), υ = k₂^{2/(2−η₂)}/2,
//! c_w = (½)^{1+η₂/2} k₂ 2^{η₂/2} β₂ C n^{η₂/2}.

use crate::control::{PtsmcPosition, Surface};
use crate::math::{Real, Vec3, V3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Maximum number of RBF nodes (keeps the per-agent state on the stack).
pub const MAX_NODES: usize = 64;

/// One input signal of the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RbfInput {
    /// Position error e_z (m).
    Ez,
    /// Its rate ė_z (m/s).
    EzDot,
    /// Sliding variable s_z (m/s).
    Sz,
}

impl RbfInput {
    /// The input on axis `k` (z = 2 is the paper's; x, y for `axes = "xyz"`).
    fn read(self, s: &Surface, k: usize) -> f64 {
        match self {
            RbfInput::Ez => s.e[k],
            RbfInput::EzDot => s.e_dot[k],
            RbfInput::Sz => s.s[k],
        }
    }
}

/// Which axes the network estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RbfAxes {
    /// f_z only (the paper).
    #[default]
    Z,
    /// Beyond the paper: one copy of the network per axis, each driven by that axis's
    /// e, ė, s (the inputs are read on the axis: `ez` means e_x for the x copy).
    Xyz,
}

/// Network configuration (paper values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RbfParams {
    /// Input signals, in the order of the rows of `centers`. Paper: [e_z, ė_z, s_z].
    pub inputs: Vec<RbfInput>,
    /// Centres: one row per input, one column per node. Paper: 3 × 5.
    pub centers: Vec<Vec<f64>>,
    /// Gaussian width b. Paper: 8.
    pub width: f64,
    /// Learning rate Γ multiplying h(I)s_z. \[choice\] 1 = the paper.
    pub learning_rate: f64,
    /// Override of c_w (otherwise derived from the position PTSMC gains).
    pub c_w: Option<f64>,
    /// Override of the leakage α₂υ (otherwise derived from the position PTSMC gains).
    pub leakage: Option<f64>,
    /// Estimated axes: `"z"` (the paper) or `"xyz"` (skyform's). Default z.
    pub axes: RbfAxes,
    /// Beyond the paper: conditional integration (docs/model.md §10.10). No learning on an
    /// axis while the skyform position law's tilt and thrust limit holds its command and
    /// S pushes the command further into the limit. Default false (the paper).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub anti_windup: bool,
}

impl Default for RbfParams {
    fn default() -> Self {
        Self {
            inputs: vec![RbfInput::Ez, RbfInput::EzDot, RbfInput::Sz],
            centers: vec![
                vec![-6.0, -3.0, 0.0, 3.0, 6.0],
                vec![-4.0, -2.0, 0.0, 2.0, 4.0],
                vec![-8.0, -4.0, 0.0, 4.0, 8.0],
            ],
            width: 8.0,
            learning_rate: 1.0,
            c_w: None,
            leakage: None,
            axes: RbfAxes::Z,
            anti_windup: false,
        }
    }
}

impl RbfParams {
    /// Number of nodes n (columns of `centers`).
    pub fn nodes(&self) -> usize {
        self.centers.first().map_or(0, Vec::len)
    }
}

/// A ready network: centres laid out node-major, leakage constants resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfNetwork {
    pub(crate) inputs: Vec<RbfInput>,
    /// centres[j * inputs + i]
    pub(crate) centers: Vec<f64>,
    nodes: usize,
    pub(crate) inv_two_b2: f64,
    pub(crate) gamma: f64,
    pub(crate) c_w: f64,
    pub(crate) leak: f64,
    pub(crate) power: f64,
    axes: RbfAxes,
    anti_windup: bool,
}

impl RbfNetwork {
    /// Builds the network; the leakage constants follow eq 35 from the position gains
    /// (T_c2, α₂, β₂, η₂) unless overridden. `params` must be valid (see the scenario checks).
    pub fn new(params: &RbfParams, gains: &PtsmcPosition) -> Self {
        let n = params.nodes();
        let m = params.inputs.len();
        let mut centers = vec![0.0; n * m];
        for (i, row) in params.centers.iter().enumerate() {
            for (j, c) in row.iter().enumerate() {
                centers[j * m + i] = *c;
            }
        }
        let eta = gains.eta2;
        let k2 = PI / (eta * gains.tc2 * (gains.alpha2 * gains.beta2).sqrt());
        let big_c = (2.0 + eta) / (1.0 + eta);
        let upsilon = k2.powf(2.0 / (2.0 - eta)) / 2.0;
        let c_w = 0.5f64.powf(1.0 + eta / 2.0)
            * k2
            * 2f64.powf(eta / 2.0)
            * gains.beta2
            * big_c
            * (n as f64).powf(eta / 2.0);
        Self {
            inputs: params.inputs.clone(),
            centers,
            nodes: n,
            inv_two_b2: 1.0 / (2.0 * params.width * params.width),
            gamma: params.learning_rate,
            c_w: params.c_w.unwrap_or(c_w),
            leak: params.leakage.unwrap_or(gains.alpha2 * upsilon),
            power: 1.0 + eta,
            axes: params.axes,
            anti_windup: params.anti_windup,
        }
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// The estimated axes (indices into x, y, z): [2] for the paper, [0, 1, 2] for `"xyz"`.
    pub fn axes(&self) -> &'static [usize] {
        match self.axes {
            RbfAxes::Z => &[2],
            RbfAxes::Xyz => &[0, 1, 2],
        }
    }

    /// Weights per agent: nodes × estimated axes.
    pub fn states(&self) -> usize {
        self.nodes * self.axes().len()
    }

    /// Whether learning stops while the command is held by a limit (docs/model.md §10.10).
    pub fn anti_windup(&self) -> bool {
        self.anti_windup
    }

    /// Conditional integration (docs/model.md §10.10): on each estimated axis k whose excess
    /// Δ_k = U_k − U_c,k (the limited command minus the law's own) has the sign of S_k, the
    /// driving terms Γ h s_k are zeroed. A drive along S_k moves f̂_k with S_k and so U_c,k
    /// against it (eq 30 subtracts f̂): with Δ_k S_k > 0 it would push U_c,k further past
    /// the limit, which is the wind-up; the leakage terms of eq 35 still act.
    pub fn hold_windup(&self, excess: &Vec3, s: &Vec3, drive: &mut [f64]) {
        let n = self.nodes;
        for (j, &k) in self.axes().iter().enumerate() {
            if excess[k] * s[k] > 0.0 {
                drive[j * n..(j + 1) * n].fill(0.0);
            }
        }
    }

    /// c_w of eq 35.
    pub fn c_w(&self) -> f64 {
        self.c_w
    }

    /// α₂υ of eq 35.
    pub fn leakage(&self) -> f64 {
        self.leak
    }

    /// The input vector I read from the position surface (the z axis, the paper's).
    pub fn input(&self, s: &Surface) -> [f64; 3] {
        self.input_on(s, 2)
    }

    /// The input vector I read from the position surface on axis `axis`.
    pub fn input_on(&self, s: &Surface, axis: usize) -> [f64; 3] {
        let mut x = [0.0; 3];
        for (k, inp) in self.inputs.iter().enumerate().take(3) {
            x[k] = inp.read(s, axis);
        }
        x
    }

    /// Hidden layer h_j = exp(−‖I − c_j‖²/(2b²)) (eq 13), written into `h` (length n).
    pub fn hidden(&self, input: &[f64], h: &mut [f64]) {
        let m = self.inputs.len();
        for (j, hj) in h.iter_mut().enumerate().take(self.nodes) {
            let c = &self.centers[j * m..(j + 1) * m];
            let d2: f64 = c.iter().zip(input).map(|(c, x)| (x - c) * (x - c)).sum();
            *hj = (-d2 * self.inv_two_b2).exp();
        }
    }

    /// f̂ = Ŵᵀ h (eq 14).
    pub fn estimate(weights: &[f64], h: &[f64]) -> f64 {
        weights.iter().zip(h).map(|(w, h)| w * h).sum()
    }

    /// The driving term Γ h(I) s_z, held over one step, written into `drive`.
    pub fn drive(&self, h: &[f64], s_z: f64, drive: &mut [f64]) {
        for (d, h) in drive.iter_mut().zip(h) {
            *d = self.gamma * h * s_z;
        }
    }

    /// Ŵ̇ = drive − c_w sig(Ŵ)^{1+η₂} − α₂υŴ (eq 35), written into `dw`.
    pub fn weight_rate(&self, drive: &[f64], w: &[f64], dw: &mut [f64]) {
        self.weight_rate_of(drive, w, dw);
    }

    /// f̂ = Ŵᵀh(I) (eq 13–14) of one estimated axis, for one agent or a block, with
    /// h_j = exp(−‖I − c_j‖²/(2b²)); the driving terms Γ h_j s of the axis's sliding
    /// variable `s_axis` are written into `drive` (length n).
    #[inline(always)]
    pub fn estimate_of<R: Real>(&self, input: &[R; 3], s_axis: R, w: &[R], drive: &mut [R]) -> R {
        let m = self.inputs.len();
        let mut f = R::zero();
        for j in 0..self.nodes {
            let c = &self.centers[j * m..(j + 1) * m];
            let mut d2 = (input[0] - c[0]) * (input[0] - c[0]);
            for (k, ck) in c.iter().enumerate().skip(1) {
                d2 = d2 + (input[k] - *ck) * (input[k] - *ck);
            }
            let h = (-d2 * self.inv_two_b2).exp();
            f = if j == 0 { w[0] * h } else { f + w[j] * h };
            drive[j] = h * self.gamma * s_axis;
        }
        f
    }

    /// [`RbfNetwork::weight_rate`] for one agent or a block.
    #[inline(always)]
    pub fn weight_rate_of<R: Real>(&self, drive: &[R], w: &[R], dw: &mut [R]) {
        for ((d, w), out) in drive.iter().zip(w).zip(dw.iter_mut()) {
            let sig = w.abs().powf(self.power) * w.sign();
            *out = *d - sig * self.c_w - *w * self.leak;
        }
    }

    /// The input vector I of axis `axis` from a loop's errors (eq 13).
    #[inline(always)]
    pub fn input_of<R: Real>(&self, e: &V3<R>, e_dot: &V3<R>, s: &V3<R>, axis: usize) -> [R; 3] {
        let pick = |v: &V3<R>| [v.x, v.y, v.z][axis];
        let mut input = [R::zero(); 3];
        for (k, inp) in self.inputs.iter().enumerate().take(3) {
            input[k] = match inp {
                RbfInput::Ez => pick(e),
                RbfInput::EzDot => pick(e_dot),
                RbfInput::Sz => pick(s),
            };
        }
        input
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net() -> RbfNetwork {
        RbfNetwork::new(&RbfParams::default(), &PtsmcPosition::default())
    }

    #[test]
    fn hidden_layer_matches_hand_computed_gaussians() {
        let n = net();
        let mut h = [0.0; 5];
        n.hidden(&[0.0, 0.0, 0.0], &mut h);
        // node 3 sits at the origin; node 1 at (−6, −4, −8): ‖·‖² = 116
        assert!((h[2] - 1.0).abs() < 1e-15);
        assert!((h[0] - (-116.0f64 / 128.0).exp()).abs() < 1e-15);
        assert!((h[1] - (-29.0f64 / 128.0).exp()).abs() < 1e-15);
        n.hidden(&[1.0, -2.0, 0.5], &mut h);
        // node 4 at (3, 2, 4): (1−3)² + (−2−2)² + (0.5−4)² = 4 + 16 + 12.25
        assert!((h[3] - (-32.25f64 / 128.0).exp()).abs() < 1e-15);
    }

    #[test]
    fn paper_leakage_constants() {
        let n = net();
        let eta: f64 = 0.35;
        let k2 = PI / (eta * 5.0 * 2f64.sqrt());
        let ups = k2.powf(2.0 / (2.0 - eta)) / 2.0;
        assert!((n.leakage() - ups).abs() < 1e-12);
        let cw =
            0.5f64.powf(1.175) * k2 * 2f64.powf(0.175) * 2.0 * (2.35 / 1.35) * 5f64.powf(0.175);
        assert!((n.c_w() - cw).abs() < 1e-12);
        // the same constants as numbers, worked out from spec eq 35 with the paper's gains
        // (T_c2 = 5, α₂ = 1, β₂ = 2, η₂ = 0.35, 5 nodes) — they do not move with the code
        assert!(
            (n.leakage() - 0.667_639_333_405).abs() < 1e-11,
            "{}",
            n.leakage()
        );
        assert!((n.c_w() - 2.928_536_698_634).abs() < 1e-11, "{}", n.c_w());
    }

    #[test]
    fn leakage_is_the_gradient_of_its_potential() {
        // −(c_w sig(W)^{1+η} + α₂υW) = −dΦ/dW with Φ = c_w|W|^{2+η}/(2+η) + α₂υW²/2.
        let n = net();
        let phi = |w: f64| n.c_w() * w.abs().powf(2.35) / 2.35 + n.leakage() * w * w / 2.0;
        for &w in &[-3.0, -0.4, 0.01, 0.7, 2.5] {
            let h = 1e-6;
            let fd = (phi(w + h) - phi(w - h)) / (2.0 * h);
            let mut dw = [0.0];
            n.weight_rate(&[0.0], &[w], &mut dw);
            assert!(
                (dw[0] + fd).abs() < 1e-9 * (1.0 + fd.abs()),
                "w={w}: {} vs {}",
                dw[0],
                -fd
            );
        }
    }

    #[test]
    fn law_drives_estimate_toward_positive_error() {
        // s_z > 0 means f_z exceeds f̂_z: the weights must grow.
        let n = net();
        let s = Surface {
            e: Vec3::zeros(),
            e_dot: Vec3::zeros(),
            s: Vec3::new(0.0, 0.0, 0.5),
        };
        let mut h = [0.0; 5];
        n.hidden(&n.input(&s), &mut h);
        let mut drive = [0.0; 5];
        n.drive(&h, s.s.z, &mut drive);
        let mut dw = [0.0; 5];
        n.weight_rate(&drive, &[0.0; 5], &mut dw);
        assert!(dw.iter().all(|d| *d > 0.0));
    }

    #[test]
    fn xyz_axes_read_each_axis_and_triple_the_weights() {
        let p = RbfParams {
            inputs: vec![RbfInput::Sz],
            centers: vec![vec![0.0]],
            width: 100.0,
            axes: RbfAxes::Xyz,
            ..RbfParams::default()
        };
        let n = RbfNetwork::new(&p, &PtsmcPosition::default());
        assert_eq!((n.axes(), n.states()), (&[0usize, 1, 2][..], 3));
        let s = Surface {
            e: Vec3::zeros(),
            e_dot: Vec3::zeros(),
            s: Vec3::new(0.1, -0.2, 0.3),
        };
        assert_eq!(n.input_on(&s, 0)[0], 0.1);
        assert_eq!(n.input_on(&s, 1)[0], -0.2);
        assert_eq!(n.input(&s)[0], 0.3);
        let paper = RbfNetwork::new(&RbfParams::default(), &PtsmcPosition::default());
        assert_eq!((paper.axes(), paper.states()), (&[2usize][..], 5));
    }
}
