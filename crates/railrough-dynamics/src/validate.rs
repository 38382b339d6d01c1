//! Physical ranges of the model parameters: one check shared by the model file reader, the
//! `--track` reader and the simulator.
//!
//! Every parameter must be finite and lie in a range that spans several orders of magnitude
//! beyond any railway vehicle or track (so no real model is refused), but inside which the
//! receptances, the transfer function and the band levels stay finite in f64. A value such
//! as a wheel mass of 1e308 kg or a bending stiffness of 5e-324 N m^2 gives infinite or
//! zero transfer functions, and then band levels of minus infinity that would be reported
//! as if they were results. As a last guard for combinations of in-range values, the
//! transfer function is evaluated at a few probe frequencies and must be finite and
//! non-zero there.
//!
//! Parameter names in errors are those of the model file, `table.key`.

use std::f64::consts::PI;

use crate::error::DynamicsError;
use crate::model::{Model, RailShear, Supports, Track, Vehicle};

/// One parameter's allowed range: `min < value <= max` (or `min <= value` with
/// `min_inclusive`), in the parameter's SI unit.
/// The allowed range of one model parameter: finite, above `min` (or at it, when
/// `min_inclusive`) and at most `max`, in `unit`. The table [`LIMITS`] is the one source of
/// the ranges: the checks below, the model-file reader's messages and the key list that
/// `railrough keys` prints read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// `table.key` as in the model file.
    pub name: &'static str,
    /// Lower bound, in `unit`.
    pub min: f64,
    /// Whether `min` itself is allowed.
    pub min_inclusive: bool,
    /// Upper bound (allowed), in `unit`.
    pub max: f64,
    /// SI unit of the value.
    pub unit: &'static str,
    /// Why the bound is there, when it is not obvious (starts with a space, or empty).
    pub note: &'static str,
    /// The range as the error message says it: `must be finite, > 1e-3 and <= 1e6 kg ...`.
    pub allowed: &'static str,
}

impl Limit {
    /// Whether `value` is in range.
    pub fn admits(&self, value: f64) -> bool {
        let above_min = if self.min_inclusive {
            value >= self.min
        } else {
            value > self.min
        };
        value.is_finite() && above_min && value <= self.max
    }

    fn check(&self, value: f64) -> Result<(), DynamicsError> {
        if self.admits(value) {
            Ok(())
        } else {
            Err(DynamicsError::InvalidModel {
                name: self.name,
                value,
                allowed: self.allowed,
            })
        }
    }

    /// The range without the unit's prefix words: `> 0.001 and <= 1e6` (`>=` for an
    /// inclusive minimum).
    pub fn range_text(&self) -> String {
        let op = if self.min_inclusive { ">=" } else { ">" };
        format!("{op} {:e} and <= {:e}", self.min, self.max)
    }
}

macro_rules! limit {
    ($name:literal, ">=", $($rest:tt)*) => {
        limit!(@ $name, true, ">=", $($rest)*)
    };
    ($name:literal, ">", $($rest:tt)*) => {
        limit!(@ $name, false, ">", $($rest)*)
    };
    (@ $name:literal, $inclusive:literal, $op:literal, $min:expr, $min_text:literal, $max:expr, $max_text:literal, $unit:literal, $note:literal) => {
        Limit {
            name: $name,
            min: $min,
            min_inclusive: $inclusive,
            max: $max,
            unit: $unit,
            note: $note,
            allowed: concat!(
                "must be finite, ", $op, " ", $min_text, " and <= ", $max_text, " ", $unit, $note
            ),
        }
    };
}

/// Every model parameter's range, in model-file order.
pub const LIMITS: &[Limit] = &[
    limit!(
        "vehicle.wheel_mass",
        ">",
        1e-3,
        "1e-3",
        1e6,
        "1e6",
        "kg",
        ""
    ),
    limit!(
        "vehicle.bogie_mass",
        ">",
        1e-3,
        "1e-3",
        1e7,
        "1e7",
        "kg",
        ""
    ),
    limit!(
        "vehicle.suspension_stiffness",
        ">",
        1.0,
        "1",
        1e12,
        "1e12",
        "N/m",
        ""
    ),
    limit!(
        "vehicle.suspension_damping",
        ">=",
        0.0,
        "0",
        1e10,
        "1e10",
        "N s/m",
        ""
    ),
    limit!(
        "vehicle.wheel_diameter",
        ">",
        1e-2,
        "0.01",
        10.0,
        "10",
        "m",
        ""
    ),
    limit!(
        "track.contact_stiffness",
        ">",
        1e3,
        "1e3",
        1e13,
        "1e13",
        "N/m",
        ""
    ),
    limit!("track.rail_mass", ">", 1e-2, "0.01", 1e5, "1e5", "kg/m", ""),
    limit!(
        "track.rail_bending_stiffness",
        ">",
        1.0,
        "1",
        1e11,
        "1e11",
        "N m^2",
        ""
    ),
    limit!(
        "track.foundation_stiffness",
        ">",
        1.0,
        "1",
        1e13,
        "1e13",
        "N/m^2",
        ""
    ),
    limit!(
        "track.foundation_damping",
        ">",
        1e-3,
        "1e-3",
        1e11,
        "1e11",
        "N s/m^2",
        " (without foundation damping the rail receptance is infinite at the cut-on frequency)"
    ),
    limit!(
        "track.rail_shear_stiffness",
        ">",
        1e3,
        "1e3",
        1e13,
        "1e13",
        "N",
        ""
    ),
    limit!(
        "track.rail_rotary_inertia",
        ">",
        1e-9,
        "1e-9",
        1e3,
        "1e3",
        "kg m",
        ""
    ),
    limit!(
        "track.sleeper_spacing",
        ">",
        1e-2,
        "0.01",
        10.0,
        "10",
        "m",
        ""
    ),
    limit!(
        "track.pad_stiffness",
        ">",
        1e3,
        "1e3",
        1e13,
        "1e13",
        "N/m",
        ""
    ),
    limit!(
        "track.pad_damping",
        ">",
        1e-3,
        "1e-3",
        1e10,
        "1e10",
        "N s/m",
        " (without damping the rail receptance is infinite at the edges of the pass bands)"
    ),
    limit!(
        "track.sleeper_mass",
        ">",
        1e-2,
        "0.01",
        1e5,
        "1e5",
        "kg",
        ""
    ),
    limit!(
        "track.ballast_stiffness",
        ">",
        1e3,
        "1e3",
        1e13,
        "1e13",
        "N/m",
        ""
    ),
    limit!(
        "track.ballast_damping",
        ">",
        1e-3,
        "1e-3",
        1e10,
        "1e10",
        "N s/m",
        " (without damping the rail receptance is infinite at the edges of the pass bands)"
    ),
];

/// The range of a model parameter by its `table.key` name; `None` for a name that is not
/// a model parameter.
pub fn limit(name: &str) -> Option<&'static Limit> {
    LIMITS.iter().find(|l| l.name == name)
}

/// Checks `value` against the range of `name`, one of the names in [`LIMITS`].
fn check(name: &'static str, value: f64) -> Result<(), DynamicsError> {
    match limit(name) {
        Some(l) => l.check(value),
        None => Err(DynamicsError::InvalidModel {
            name,
            value,
            allowed: "a model parameter with a range in LIMITS",
        }),
    }
}

const PROBE_FREQUENCIES_HZ: [f64; 5] = [1.0, 10.0, 100.0, 1_000.0, 10_000.0];

impl Vehicle {
    /// Checks every vehicle parameter against its range in [`LIMITS`].
    ///
    /// # Errors
    /// [`DynamicsError::InvalidModel`] naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        check("vehicle.wheel_mass", self.m_w)?;
        check("vehicle.bogie_mass", self.m_b)?;
        check("vehicle.suspension_stiffness", self.k1)?;
        check("vehicle.suspension_damping", self.c1)?;
        check("vehicle.wheel_diameter", self.wheel_diameter)
    }
}

impl RailShear {
    /// Checks the Timoshenko parameters against their ranges in [`LIMITS`].
    ///
    /// # Errors
    /// [`DynamicsError::InvalidModel`] naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        check("track.rail_shear_stiffness", self.kappa_ga)?;
        check("track.rail_rotary_inertia", self.rho_i)
    }
}

impl Supports {
    /// Checks the support parameters against their ranges in [`LIMITS`].
    ///
    /// # Errors
    /// [`DynamicsError::InvalidModel`] naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        check("track.sleeper_spacing", self.spacing)?;
        check("track.pad_stiffness", self.pad_stiffness)?;
        check("track.pad_damping", self.pad_damping)?;
        check("track.sleeper_mass", self.sleeper_mass)?;
        check("track.ballast_stiffness", self.ballast_stiffness)?;
        check("track.ballast_damping", self.ballast_damping)
    }
}

impl Track {
    /// Checks the track parameters of its model against their ranges in [`LIMITS`].
    ///
    /// # Errors
    /// [`DynamicsError::InvalidModel`] naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        check("track.contact_stiffness", self.k_h)?;
        check("track.rail_mass", self.m_r)?;
        check("track.rail_bending_stiffness", self.ei)?;
        if self.model.is_layered() {
            let supports = self.supports.ok_or(DynamicsError::InvalidModel {
                name: "track.supports",
                value: f64::NAN,
                allowed: "a layered track needs sleeper_spacing, pad and ballast values",
            })?;
            supports.validate()?;
            if let Some(shear) = self.shear {
                shear.validate()?;
            }
        } else {
            check("track.foundation_stiffness", self.k_f)?;
            check("track.foundation_damping", self.c_f)?;
        }
        Ok(())
    }
}

impl Model {
    /// Checks the vehicle and the track against their physical ranges, then that the
    /// transfer function |H| and the static track stiffness are finite and non-zero at
    /// the probe frequencies (1 Hz to 10 kHz), so every result computed from the model is
    /// finite.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidModel`] naming the first parameter out of range, or
    /// `model.transfer_function` when the combination of values gives a non-finite or
    /// zero transfer function.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        self.vehicle.validate()?;
        self.track.validate()?;
        let k0 = crate::p2::static_track_stiffness(&self.track);
        if !(k0.is_finite() && k0 > 0.0) {
            return Err(DynamicsError::InvalidModel {
                name: "model.static_track_stiffness",
                value: k0,
                allowed: "must be finite and > 0 N/m; the track values do not combine into a \
                          usable track",
            });
        }
        for f_hz in PROBE_FREQUENCIES_HZ {
            let h = self.transfer_function(2.0 * PI * f_hz).norm();
            if !(h.is_finite() && h > 0.0) {
                return Err(DynamicsError::InvalidModel {
                    name: "model.transfer_function",
                    value: h,
                    allowed: "must be finite and > 0 at 1 Hz to 10 kHz; the model values do \
                              not combine into a usable model",
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RailModel;

    #[test]
    fn table1_is_valid() {
        assert!(Model::table1().validate().is_ok());
    }

    #[test]
    fn extreme_values_are_refused_with_the_file_key() {
        type Setter = fn(&mut Model);
        let cases: [(Setter, &str); 6] = [
            (|m| m.vehicle.m_w = 1e308, "vehicle.wheel_mass"),
            (|m| m.track.k_h = 1e-300, "track.contact_stiffness"),
            (|m| m.track.ei = 5e-324, "track.rail_bending_stiffness"),
            (|m| m.vehicle.k1 = 1e30, "vehicle.suspension_stiffness"),
            (|m| m.track.c_f = 0.0, "track.foundation_damping"),
            (|m| m.vehicle.c1 = f64::NAN, "vehicle.suspension_damping"),
        ];
        for (set, key) in cases {
            let mut m = Model::table1();
            set(&mut m);
            match m.validate() {
                Err(DynamicsError::InvalidModel { name, .. }) => assert_eq!(name, key),
                other => panic!("{key}: {other:?}"),
            }
        }
    }

    #[test]
    fn layered_fields_are_checked() {
        let supports = Supports {
            spacing: 0.6,
            pad_stiffness: 120e6,
            pad_damping: 15e3,
            sleeper_mass: 135.0,
            ballast_stiffness: 50e6,
            ballast_damping: 40e3,
        };
        let t = &Model::table1().track;
        let track = Track::layered(
            RailModel::TwoLayer,
            t.k_h,
            t.m_r,
            t.ei,
            Some(RailShear {
                kappa_ga: 2.5e8,
                rho_i: 0.24,
            }),
            supports,
        );
        assert!(track.validate().is_ok());
        let mut bad = track;
        bad.supports = Some(Supports {
            ballast_damping: 0.0,
            ..supports
        });
        assert!(bad.validate().is_err());
        let mut bad = track;
        bad.shear = Some(RailShear {
            kappa_ga: f64::INFINITY,
            rho_i: 0.24,
        });
        assert!(bad.validate().is_err());
        let mut bad = track;
        bad.supports = None;
        assert!(bad.validate().is_err());
    }
}
