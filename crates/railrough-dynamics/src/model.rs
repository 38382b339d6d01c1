//! Vehicle and track parameters: the paper's Fig. 1(a) model.
//!
//! All quantities are SI. Per-length track quantities are per metre of one rail.

use serde::{Deserialize, Serialize};

/// The 2-DoF vehicle: an unsprung wheel mass under a primary suspension that carries a
/// bogie mass with nothing above it (paper Fig. 1(a)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// Unsprung mass per wheel m_w, kg.
    pub m_w: f64,
    /// Sprung (bogie) mass above the primary suspension m_b, kg.
    pub m_b: f64,
    /// Primary suspension stiffness k_1, N/m.
    pub k1: f64,
    /// Primary suspension damping c_1, N s/m.
    pub c1: f64,
    /// Wheel diameter D, m (the circumference pi D sets the wheel roughness period).
    pub wheel_diameter: f64,
}

/// Which rail model gives the rail point receptance.
///
/// This is the seam for further track models: the pipeline only ever asks a [`Track`]
/// for [`Track::rail_receptance`], so a new variant (for example a Timoshenko beam on a
/// discrete pad/sleeper/ballast support) only has to add its parameters and its receptance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RailModel {
    /// Infinite Euler-Bernoulli beam on a continuous viscoelastic (Winkler) foundation.
    #[default]
    #[serde(rename = "euler-winkler")]
    EulerWinkler,
}

impl RailModel {
    /// The name used in model files.
    pub fn name(self) -> &'static str {
        match self {
            RailModel::EulerWinkler => "euler-winkler",
        }
    }

    /// All model names accepted in model files.
    pub const NAMES: &'static [&'static str] = &["euler-winkler"];
}

/// Track: rail beam, foundation and the linearised wheel-rail contact spring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Rail model used for the rail receptance.
    pub model: RailModel,
    /// Linearised wheel-rail contact stiffness k_H, N/m.
    pub k_h: f64,
    /// Rail mass per length m'_r, kg/m.
    pub m_r: f64,
    /// Rail bending stiffness EI, N m^2.
    pub ei: f64,
    /// Foundation stiffness per length k'_f, N/m^2.
    pub k_f: f64,
    /// Foundation damping per length c'_f, N s/m^2.
    pub c_f: f64,
}

/// A vehicle running on a track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub vehicle: Vehicle,
    pub track: Track,
}

impl Model {
    /// The paper's Table 1 (directly fastened underground track, after Grassie & Edwards
    /// 2008), with the 1.1 m wheel of the paper's Section 5.
    pub fn table1() -> Model {
        Model {
            vehicle: Vehicle {
                m_w: 600.0,
                m_b: 1000.0,
                k1: 1.40e6,
                c1: 30.0e3,
                wheel_diameter: 1.1,
            },
            track: Track {
                model: RailModel::EulerWinkler,
                k_h: 1.35e9,
                m_r: 56.0,
                ei: 4.86e6,
                k_f: 77.0e6,
                c_f: 32.8e3,
            },
        }
    }

    /// The same model with other foundation stiffness (N/m^2) and damping (N s/m^2).
    pub fn with_foundation(mut self, k_f: f64, c_f: f64) -> Model {
        self.track.k_f = k_f;
        self.track.c_f = c_f;
        self
    }

    /// Wheel circumference pi D, m.
    pub fn wheel_circumference(&self) -> f64 {
        std::f64::consts::PI * self.vehicle.wheel_diameter
    }
}
