//! Compound adaptive fuzzy quantized dynamic surface control (seed 002, docs/model.md#seed-002-controllers).
//!
//! Position (i = X, Y, Z; output feedback): a high-gain observer gives x̂_{i,2}
//! from the position alone ([`super::observer`]). With S_{i,1} = x_{i,1} − y_ri:
//!   α_i = −k_{i,1} S_{i,1} + ẏ_ri,  τ ż_i + z_i = α_i        (DSC filter, Table I)
//!   S_{i,2} = x̂_{i,2} − z_i
//!   U_i = −k_{i,2} S_{i,2} − S_{i,1} + ż_i − ϑ̂_iᵀψ_i(ξ_i)    (FLS for f_i + d_i, eq. 9–13)
//!   ϑ̂̇_i = r_i (ψ_i S_{i,2} − σ_i ϑ̂_i)                       (σ-modification)
//! plus g on Z. Attitude references (seed 002 §III, solving eq. 22):
//!   θ_r = atan((U_X cψ_r + U_Y sψ_r)/U_Z), φ_r = atan((U_X sψ_r − U_Y cψ_r) cθ_r/U_Z),
//!   U4 = U_Z/(cφ_r cθ_r), thrust = m U4.
//! Attitude (j = φ, θ, ψ; state feedback): the same DSC step with
//! S_{2j−1} = x_{2j−1} − x_{(2j−1)r}, S_{2j} = x_{2j} − z_{2j}, torque = I·U_j.
//! The hysteresis quantizer (eq. 7) is the plant-side block `[sim.quantizer]`; the
//! controller compensates it (Appendix A: Q(U) = ι1 U + ι2, [`QuantComp`]).
//! Ours (the seed's values were lost): gains by the shared pole rule, 5 Gaussian
//! sets per input with centres −2..2 and unit spread (μ = e^(−(ξ−c)²/2), seed 002 §II-C).

use super::prelude::*;

use super::parts::observer::HighGainObserver;
use super::parts::robust_adaptive::euclidean_norm;

pub const NAME: &str = "fuzzy-dsc";
pub const SUMMARY: &str = "Adaptive fuzzy dynamic surface control with a high-gain velocity observer";
pub const SOURCE: &str = "seed 002 (docs/model.md#seed-002-controllers)";
/// This controller's `[controller.<name>]` table.
pub type Gains = FuzzyDscGains;

param_table! {
    /// k1 = k2 give the linearised error poles: s² + (k1+k2)s + k1k2 + 1.
    pub struct FuzzyDscGains {
        k1_xy: "1/s" = 1.75, [0.0, 1e4], tunable, "k_{i,1}, X/Y first surface gain (poles ~2 rad/s)";
        k2_xy: "1/s" = 1.75, [0.0, 1e4], tunable, "k_{i,2}, X/Y second surface gain";
        k1_z: "1/s" = 2.83, [0.0, 1e4], tunable, "k_{Z,1} (poles ~3 rad/s)";
        k2_z: "1/s" = 2.83, [0.0, 1e4], tunable, "k_{Z,2}";
        k1_att: "1/s" = 20.0, [0.0, 1e4], tunable, "k_{2j-1}, attitude first surface gain (poles ~20 rad/s)";
        k2_att: "1/s" = 20.0, [0.0, 1e4], tunable, "k_{2j}, attitude second surface gain";
        tau_pos: "s" = 0.02, [1e-5, 10.0], tunable, "DSC low-pass time constant, position (seed 002 Table I)";
        tau_att: "s" = 0.005, [1e-5, 10.0], tunable, "DSC low-pass time constant, attitude (seed 002 Table II)";
        r_pos: "1" = 5.0, [0.0, 1e6], tunable, "Fuzzy weight adaptation rate r, position";
        r_att: "1" = 50.0, [0.0, 1e6], tunable, "Fuzzy weight adaptation rate r, attitude";
        sigma: "1/s" = 0.01, [0.0, 1e3], tunable, "sigma-modification of the fuzzy weights";
        observer_eps: "s" = 0.02, [1e-5, 1.0], tunable, "High-gain observer epsilon (poles at -1/eps)";
        quant_comp: "1" = 1.0, [0.0, 1.0], tunable, "1 = compensate the hysteresis quantizer (seed 002 Appendix A: Q(U) = i1 U + i2, i1 >= lambda, /i2/ <= a): adaptive gain j_hat ~ 1/i1 and a robust term on i2; 0 = off";
        quant_rho_min: "1" = 0.3, [0.01, 0.999], fixed, "Design lower bound on the quantizer density rho: lambda = 2 rho_min/(1 + rho_min) = 1 - delta (seed 002 Appendix A)";
        quant_a_thrust: "N" = 0.05, [0.0, 1e3], fixed, "Design bound a_bar on the thrust quantizer's dead zone (at least its a)";
        quant_a_torque: "N.m" = 1e-4, [0.0, 1e3], fixed, "Design bound a_bar on the torque quantizers' dead zone (at least their a)";
        quant_mu_pos: "m/s" = 0.05, [1e-6, 1e3], fixed, "Width mu of the robust term tanh(S_Z2/mu) against i2, altitude";
        quant_mu_att: "rad/s" = 0.05, [1e-6, 1e3], fixed, "Width mu of the robust term tanh(S_2j/mu) against i2, attitude";
        quant_rate: "1" = 0.0, [0.0, 1e6], tunable, "Adaptation rate r_j of the quantizer-gain estimate j_hat (sigma-modified towards 1); 0 by default: j_hat also learns the model uncertainty, drifts to its bound and crashed seed002-position at rho = 0.3 with 0.01 (docs/results.md)";
    }
}

/// Gaussian sets per input and number of inputs per approximator.
const SETS: usize = 5;
/// Rules per approximator: ξ = [rate, S2], SETS² rules.
pub const RULES: usize = SETS * SETS;
const CENTERS: [f64; SETS] = [-2.0, -1.0, 0.0, 1.0, 2.0];

/// Normalised fuzzy basis ψ_l(ξ) = μ_l/Σμ, μ_l = Π_k e^(−(ξ_k − c_lk)²/2) (seed 002 §II-C, eq. 9).
pub fn fuzzy_basis(xi: [f64; 2], out: &mut [f64; RULES]) {
    let m: [[f64; SETS]; 2] = std::array::from_fn(|k| {
        std::array::from_fn(|l| (-(xi[k] - CENTERS[l]).powi(2) / 2.0).exp())
    });
    let mut sum = 0.0;
    for a in 0..SETS {
        for b in 0..SETS {
            let v = m[0][a] * m[1][b];
            out[a * SETS + b] = v;
            sum += v;
        }
    }
    let sum = sum.max(1e-300);
    for v in out.iter_mut() {
        *v /= sum;
    }
}

/// One DSC channel: filter state, fuzzy weights and the quantizer-gain estimate.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct DscChannel {
    z: f64,
    started: bool,
    theta: Vec<f64>,
    /// ĵ ≈ 1/ι1, the inverse of the quantizer's effective gain (seed 002 Appendix A).
    j_hat: f64,
}

/// The quantizer compensation of one channel (seed 002 Appendix A, our reading of
/// the lost Tables I–II; docs/model.md#seed-002-controllers). The quantizer acts on
/// the wrench w the controller sends: Q(w) = ι1 w + ι2 with ι1 ∈ [1 − δ, 1 + δ]
/// (so ι1 ≥ λ = 1 − δ) outside the dead zone and |ι2| ≤ ā inside it. For a desired
/// wrench w_d and the surface S2 (ṡ2 ∝ Q(w)), the sent wrench is
///   w = ĵ w_d − (ā/λ) tanh(S2/μ),   ĵ̇ = r (−S2 w_d/scale − σ (ĵ − 1)),
/// ĵ projected onto [1/(1 + δ), 1/λ]: ĵ learns 1/ι1 (V ∋ ι1 j̃²/(2r)) and the tanh
/// term dominates ι2 (S2 ι1 (ā/λ) tanh(S2/μ) ≥ ā |S2| − 0.2785 ā μ).
#[derive(Clone, Copy, Debug)]
struct QuantComp {
    lambda: f64,
    delta: f64,
    rate: f64,
    sigma: f64,
}

impl QuantComp {
    fn from(g: &FuzzyDscGains) -> Option<Self> {
        (g.quant_comp >= 0.5).then(|| {
            let delta = (1.0 - g.quant_rho_min) / (1.0 + g.quant_rho_min);
            QuantComp {
                lambda: 1.0 - delta,
                delta,
                rate: g.quant_rate,
                sigma: g.sigma,
            }
        })
    }

    /// The wrench to send for the desired `w_d` (in units where `scale` converts the
    /// surface's acceleration to the wrench), updating ĵ of `ch`.
    #[allow(clippy::too_many_arguments)]
    fn apply(
        &self,
        ch: &mut DscChannel,
        w_d: f64,
        s2: f64,
        a_bar: f64,
        mu: f64,
        scale: f64,
        dt: f64,
    ) -> f64 {
        let w = ch.j_hat * w_d - a_bar / self.lambda * (s2 / mu).tanh();
        let drive = -s2 * w_d / scale - self.sigma * (ch.j_hat - 1.0);
        ch.j_hat = (ch.j_hat + dt * self.rate * drive)
            .clamp(1.0 / (1.0 + self.delta), 1.0 / self.lambda);
        w
    }
}

impl DscChannel {
    fn new() -> Self {
        DscChannel {
            z: 0.0,
            started: false,
            theta: vec![0.0; RULES],
            j_hat: 1.0,
        }
    }

    /// One DSC step for ẍ = U + f: returns (U, S1, S2, ϑ̂ᵀψ). `decay` is the
    /// filter's e^(−dt/τ) over the step (the same for every channel of a loop).
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        s1: f64,
        rate: f64,
        ref_rate: f64,
        k1: f64,
        k2: f64,
        tau: f64,
        decay: f64,
        r: f64,
        sigma: f64,
        dt: f64,
    ) -> (f64, f64, f64) {
        let alpha = -k1 * s1 + ref_rate; // virtual control
        if !self.started {
            self.z = alpha; // initialising technique (seed 002 §IV)
            self.started = true;
        }
        let z_dot = (alpha - self.z) / tau; // τ ż + z = α
        let s2 = rate - self.z;
        let mut psi = [0.0; RULES];
        fuzzy_basis([rate, s2], &mut psi);
        let y: f64 = psi.iter().zip(&self.theta).map(|(a, b)| a * b).sum();
        let u = -k2 * s2 - s1 + z_dot - y;
        for (t, p) in self.theta.iter_mut().zip(psi.iter()) {
            // seed 002 σ-modification (docs/model.md#seed-002-controllers) leaks ϑ̂ when ψ S stays at 0: flush (crate::subnormal)
            *t = crate::subnormal::flush_tiny(*t + dt * r * (p * s2 - sigma * *t));
        }
        // exact update of the first-order filter over the step
        self.z = alpha + (self.z - alpha) * decay;
        (u, s2, y)
    }

    fn norm(&self) -> f64 {
        euclidean_norm(&self.theta)
    }
}

/// Seed 002 §III attitude references and U4 from the position virtual inputs.
pub fn seed002_attitude(u: [f64; 3], psi_r: f64, tilt_max: f64) -> (f64, f64, f64) {
    let uz = u[2].max(0.1); // guard: a free-fall request is clamped (docs/model.md#virtual-control)
    let (s, c) = psi_r.sin_cos();
    let theta = ((u[0] * c + u[1] * s) / uz)
        .atan()
        .clamp(-tilt_max, tilt_max);
    let phi = ((u[0] * s - u[1] * c) * theta.cos() / uz)
        .atan()
        .clamp(-tilt_max, tilt_max);
    (phi, theta, uz / (phi.cos() * theta.cos()))
}

const SIGNALS: &[VarSpec] = &signal_table![
    x_dot_hat: "m/s", "High-gain observer estimate of x_dot";
    y_dot_hat: "m/s", "High-gain observer estimate of y_dot";
    z_dot_hat: "m/s", "High-gain observer estimate of z_dot";
    dsc_surface_S2_x: "m/s", "Second surface S_{X,2}";
    dsc_surface_S2_y: "m/s", "Second surface S_{Y,2}";
    dsc_surface_S2_z: "m/s", "Second surface S_{Z,2}";
    dsc_surface_S2_phi: "rad/s", "Second surface S_2, roll";
    dsc_surface_S2_theta: "rad/s", "Second surface S_4, pitch";
    dsc_surface_S2_psi: "rad/s", "Second surface S_6, yaw";
    fuzzy_weights_norm_x: "m/s2", "Norm of the fuzzy weights, X (seed 002 Fig. 12)", adapted;
    fuzzy_weights_norm_y: "m/s2", "Norm of the fuzzy weights, Y", adapted;
    fuzzy_weights_norm_z: "m/s2", "Norm of the fuzzy weights, Z", adapted;
    fuzzy_weights_norm_phi: "rad/s2", "Norm of the fuzzy weights, roll", adapted;
    fuzzy_weights_norm_theta: "rad/s2", "Norm of the fuzzy weights, pitch", adapted;
    fuzzy_weights_norm_psi: "rad/s2", "Norm of the fuzzy weights, yaw", adapted;
    U_X: "m/s2", "Position virtual input U_X (seed 002 eq. 14)";
    U_Y: "m/s2", "Position virtual input U_Y";
    U_Z: "m/s2", "Position virtual input U_Z (with g)";
    quant_gain_hat_phi: "1", "j_hat, estimate of 1/i1 of the roll torque quantizer (seed 002 Appendix A)";
    quant_gain_hat_theta: "1", "j_hat, pitch torque";
    quant_gain_hat_psi: "1", "j_hat, yaw torque";
    quant_gain_hat_thrust: "1", "j_hat, thrust";
];

/// The observers and DSC channels (three translation, three rotation) and the
/// acceleration the loop last asked for (the observers' known input).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FuzzyDscState {
    observers: [HighGainObserver; 3],
    channels: Vec<DscChannel>,
    last_acc: [f64; 3],
}

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    let state = FuzzyDscState {
        observers: [HighGainObserver::new(cfg.fuzzy_dsc.observer_eps); 3],
        channels: Vec::new(),
        last_acc: [0.0; 3],
    };
    Box::new(Cascade::new((NAME, SIGNALS), cfg.fuzzy_dsc.clone(), state, cfg, ctx))
}

impl CascadeLaw for FuzzyDscGains {
    type State = FuzzyDscState;

    fn reset(&self, st: &mut FuzzyDscState) {
        st.observers = [HighGainObserver::new(self.observer_eps); 3];
        st.channels = (0..6).map(|_| DscChannel::new()).collect();
        st.last_acc = [0.0; 3];
    }

    fn step(&self, st: &mut FuzzyDscState, parts: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x, dt) = (input.setpoint, input.state, input.dt);
        let (g, p) = (self, &parts.nominal);
        // position: output feedback through the high-gain observers
        // the DSC filters' e^(−dt/τ) over this step (seed 002 §IV, τ ż + z = α)
        let decay_pos = (-dt / g.tau_pos).exp();
        let decay_att = (-dt / g.tau_att).exp();
        let mut u = [0.0; 3];
        for i in 0..3 {
            // ε is tunable: the observers take it from the gains at every step
            st.observers[i].eps = g.observer_eps;
            let (_, v_hat) = st.observers[i].update(x[i], st.last_acc[i], dt);
            let (k1, k2) = if i < 2 {
                (g.k1_xy, g.k2_xy)
            } else {
                (g.k1_z, g.k2_z)
            };
            let s1 = x[i] - sp.pos[i];
            let (ui, s2, _) = st.channels[i].step(
                s1, v_hat, sp.vel[i], k1, k2, g.tau_pos, decay_pos, g.r_pos, g.sigma, dt,
            );
            u[i] = ui;
            parts.signals[i] = v_hat;
            parts.signals[3 + i] = s2;
            parts.signals[9 + i] = st.channels[i].norm();
        }
        let uz = u[2] + p.g;
        let (phi_r, theta_r, u4) = seed002_attitude([u[0], u[1], uz], sp.yaw, parts.common.tilt_max);
        // the observer's known input: the acceleration the loop asked for (eq. 14 form)
        st.last_acc = [u[0], u[1], u4 * phi_r.cos() * theta_r.cos() - p.g];
        let (eta, thrust_override) = parts.attitude.targets(sp, phi_r, theta_r, dt);
        let inertia = [p.ixx, p.iyy, p.izz];
        let comp = QuantComp::from(g);
        let mut tau = [0.0; 3];
        for j in 0..3 {
            let (r, r1, _) = eta[j];
            let s1 = if j == 2 {
                wrap_angle(x[3 + j] - r)
            } else {
                x[3 + j] - r
            };
            let (uj, s2, _) = st.channels[3 + j].step(
                s1,
                x[9 + j],
                r1,
                g.k1_att,
                g.k2_att,
                g.tau_att,
                decay_att,
                g.r_att,
                g.sigma,
                dt,
            );
            tau[j] = match comp {
                Some(c) => c.apply(
                    &mut st.channels[3 + j],
                    inertia[j] * uj,
                    s2,
                    g.quant_a_torque,
                    g.quant_mu_att,
                    inertia[j],
                    dt,
                ),
                None => inertia[j] * uj,
            };
            parts.signals[6 + j] = s2;
            parts.signals[18 + j] = st.channels[3 + j].j_hat;
            parts.signals[12 + j] = st.channels[3 + j].norm();
        }
        parts.signals[15] = u[0];
        parts.signals[16] = u[1];
        parts.signals[17] = uz;
        // attitude tasks: U4 = U_Z/(cφ cθ) with the actual attitude (altitude hold)
        let u4 = if sp.attitude.is_some() {
            uz.max(0.1) / (x[3].cos() * x[4].cos()).max(0.5)
        } else {
            u4
        };
        let thrust = match (thrust_override, comp) {
            (Some(t), _) => t,
            (None, Some(c)) => c.apply(
                &mut st.channels[2],
                p.mass * u4,
                parts.signals[5],
                g.quant_a_thrust,
                g.quant_mu_pos,
                p.mass,
                dt,
            ),
            (None, None) => p.mass * u4,
        };
        parts.signals[21] = st.channels[2].j_hat;
        [thrust, tau[0], tau[1], tau[2]]
    }
}
