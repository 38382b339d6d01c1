//! The JSON files one job reads from another: the identified track (an identification
//! report) and the stored wheel spectrum (written from a separation).

use crate::error::{Error, Message};
use crate::Event;
use railrough_derive::{TrackParams, WheelSpectrum, WHEEL_SPECTRUM_KIND};
use railrough_dynamics::Model;
use std::path::Path;

/// "cannot use <option> <path>".
fn context(option: &'static str, path: &Path) -> Message {
    Message::text("cannot use ")
        .option(option)
        .and(format!(" {}", path.display()))
}

fn invalid(option: &'static str, path: &Path, what: impl std::fmt::Display) -> Error {
    Error::invalid(context(option, path).and(format!(": {what}")))
}

fn read_text(option: &'static str, path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|cause| Error::Read {
        context: context(option, path),
        cause,
    })
}

/// Reads the stretches of an identification report (the JSON of
/// [`crate::IdentifyReport`], or a bare array of its sections), each checked against the
/// model's ranges with its foundation values (k'_f N/m^2, c'_f N s/m^2).
pub fn read_track_file(path: &Path, model: &Model) -> Result<Vec<TrackParams>, Error> {
    let text = read_text("track", path)?;
    let doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| invalid("track", path, format!("invalid JSON: {e}")))?;
    let list = match &doc {
        serde_json::Value::Array(a) => a,
        serde_json::Value::Object(o) => match o.get("sections") {
            Some(serde_json::Value::Array(a)) => a,
            _ => {
                return Err(invalid(
                    "track",
                    path,
                    "expected an object with a \"sections\" array, as `railrough identify \
                     --json` prints",
                ))
            }
        },
        _ => {
            return Err(invalid(
                "track",
                path,
                "expected an object with a \"sections\" array",
            ))
        }
    };
    let mut out = Vec::with_capacity(list.len());
    for (i, v) in list.iter().enumerate() {
        if v.get("bands").is_some() || v.get("track_source").is_some() {
            return Err(invalid(
                "track",
                path,
                format!(
                    "section {i} holds band levels: this is a `railrough derive --json` \
                     document, not the identified track of `railrough identify --json`"
                ),
            ));
        }
        let p: TrackParams = serde_json::from_value(v.clone()).map_err(|e| {
            invalid(
                "track",
                path,
                format!(
                    "section {i}: {e} (each needs start_m, end_m, foundation_stiffness, \
                     foundation_damping; trustworthy is optional)"
                ),
            )
        })?;
        let ok = p.start_m.is_finite()
            && p.end_m > p.start_m
            && p.end_m.is_finite()
            && p.foundation_stiffness.is_finite()
            && p.foundation_stiffness > 0.0
            && p.foundation_damping.is_finite()
            && p.foundation_damping >= 0.0;
        if !ok {
            return Err(invalid(
                "track",
                path,
                format!(
                    "section {i}: start_m {} < end_m {} m, foundation_stiffness {} > 0 N/m^2 \
                     and foundation_damping {} >= 0 N s/m^2 are required",
                    p.start_m, p.end_m, p.foundation_stiffness, p.foundation_damping
                ),
            ));
        }
        // The model's own ranges, shared with the simulator.
        model
            .with_foundation(p.foundation_stiffness, p.foundation_damping)
            .validate()
            .map_err(|cause| Error::Dynamics {
                context: context("track", path).and(format!(": section {i}")),
                cause,
            })?;
        out.push(p);
    }
    if out.is_empty() {
        return Err(invalid("track", path, "it holds no identified section"));
    }
    Ok(out)
}

/// Reads a stored wheel spectrum; warns (through `events`) when its circumference is not
/// the model's wheel.
pub fn read_wheel_spectrum(
    path: &Path,
    model: &Model,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<WheelSpectrum, Error> {
    let text = read_text("wheel_spectrum", path)?;
    let w: WheelSpectrum = serde_json::from_str(&text).map_err(|e| {
        invalid(
            "wheel_spectrum",
            path,
            format!("not a wheel spectrum as `railrough separate` writes it: {e}"),
        )
    })?;
    if w.kind != WHEEL_SPECTRUM_KIND || w.version != 1 {
        return Err(invalid(
            "wheel_spectrum",
            path,
            format!(
                "kind \"{}\" version {}; expected kind \"{WHEEL_SPECTRUM_KIND}\" version 1",
                w.kind, w.version
            ),
        ));
    }
    if w.bands
        .iter()
        .any(|b| !(b.wavelength_m > 0.0 && b.level_db.is_finite()))
    {
        return Err(invalid(
            "wheel_spectrum",
            path,
            "every band needs a positive wavelength_m (m) and a finite level_db (dB re 1 um)",
        ));
    }
    let c = model.wheel_circumference();
    if (w.circumference_m / c - 1.0).abs() > 0.01 {
        events(Event::Warning(&format!(
            "the wheel spectrum was averaged over a {:.4} m circumference, the model's wheel \
             has {:.4} m; is it the same wheel?",
            w.circumference_m, c
        )));
    }
    Ok(w)
}
