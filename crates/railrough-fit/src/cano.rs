//! The single-mass baseline of Cano et al. (2015), as described by the paper (Section 4) and
//! domain.md 4(d).
//!
//! Cano et al. read the P2 frequency off the ABA spectrum and treat the wheel and the
//! participating track mass as one mass M on one spring: K = (2 pi f_P2)^2 M. The original
//! paper (Proc. ICE Transport 169(1), 2015) was not available, so the participating mass is
//! our choice: the rail mass that a Winkler beam moves at low frequency,
//! m_t = 3 m'_r / (2 beta_0), beta_0 = (k'_f / (4 EI))^(1/4) (domain.md 4(e); 59.5 kg for
//! Table 1), with beta_0 from the model file's k'_f. A continuous foundation has no sleeper
//! mass, so none is added. The contact spring is in series with the track and is ignored,
//! as in a single-spring model; this biases K low by the factor k_H/(k_H + K0), 0.925
//! for Table 1.

use railrough_dynamics::Model;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The Cano et al. single-mass estimate of the track stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CanoEstimate {
    /// P2 frequency used, Hz.
    pub peak_frequency_hz: f64,
    /// Wheel (unsprung) mass m_w, kg.
    pub wheel_mass_kg: f64,
    /// Participating rail mass 3 m'_r/(2 beta_0), kg, with beta_0 from the model's k'_f.
    pub participating_rail_mass_kg: f64,
    /// The single mass M = m_w + participating rail mass, kg.
    pub mass_kg: f64,
    /// Track point stiffness K = (2 pi f)^2 M, N/m.
    pub track_stiffness_n_per_m: f64,
    /// Foundation stiffness per length implied by K for an Euler-Winkler rail,
    /// k'_f = (K^4/(64 EI))^(1/3), N/m^2 (the inverse of K0 = (64 EI k'_f^3)^(1/4)).
    pub foundation_stiffness: f64,
}

/// Participating rail mass 3 m'_r/(2 beta_0) of an Euler-Winkler track, kg, with
/// beta_0 = (k'_f/(4 EI))^(1/4) in 1/m.
pub fn participating_rail_mass(model: &Model) -> f64 {
    let t = &model.track;
    let beta0 = (t.k_f / (4.0 * t.ei)).powf(0.25);
    1.5 * t.m_r / beta0
}

/// Cano et al. estimate from the P2 frequency `peak_hz` (Hz) found in the ABA spectrum, with
/// M = m_w + [`participating_rail_mass`] (see the module docs for this choice).
///
/// # Panics
/// If `peak_hz` is not finite and positive (a programmer error: pass a detected peak).
pub fn cano_estimate(model: &Model, peak_hz: f64) -> CanoEstimate {
    assert!(
        peak_hz.is_finite() && peak_hz > 0.0,
        "cano_estimate needs a positive finite peak frequency, got {peak_hz}"
    );
    cano_estimate_with_mass(model, peak_hz, participating_rail_mass(model))
}

/// Cano et al. estimate with an explicit participating track mass (kg), for instance 0 for
/// the wheel alone.
///
/// # Panics
/// If `peak_hz` is not finite and positive, or the mass is negative or not finite.
pub fn cano_estimate_with_mass(
    model: &Model,
    peak_hz: f64,
    participating_mass_kg: f64,
) -> CanoEstimate {
    assert!(
        peak_hz.is_finite() && peak_hz > 0.0,
        "cano_estimate needs a positive finite peak frequency, got {peak_hz}"
    );
    assert!(
        participating_mass_kg.is_finite() && participating_mass_kg >= 0.0,
        "participating mass must be finite and >= 0, got {participating_mass_kg}"
    );
    let mass_kg = model.vehicle.m_w + participating_mass_kg;
    let k = (TAU * peak_hz).powi(2) * mass_kg;
    CanoEstimate {
        peak_frequency_hz: peak_hz,
        wheel_mass_kg: model.vehicle.m_w,
        participating_rail_mass_kg: participating_mass_kg,
        mass_kg,
        track_stiffness_n_per_m: k,
        foundation_stiffness: (k.powi(4) / (64.0 * model.track.ei)).cbrt(),
    }
}
