//! The key list (`MODEL_KEYS`, printed by `railrough keys`) against the reader: every key
//! the reader takes is listed once, and the range listed is the range the reader enforces.

use railrough_io::{
    parse_model, IoError, LAYERED_TRACK_KEYS, MODEL_KEYS, OPTIONAL_VEHICLE_KEYS, TRACK_KEYS,
    VEHICLE_KEYS,
};

const EULER: &str = "[vehicle]\nwheel_mass = 600.0\nbogie_mass = 1000.0\n\
    suspension_stiffness = 1.4e6\nsuspension_damping = 30e3\nwheel_diameter = 1.1\n\
    [track]\ncontact_stiffness = 1.35e9\nrail_mass = 56.0\nrail_bending_stiffness = 4.86e6\n\
    foundation_stiffness = 77e6\nfoundation_damping = 32.8e3\n";

const DISCRETE: &str = "[vehicle]\nwheel_mass = 600.0\nbogie_mass = 1000.0\n\
    suspension_stiffness = 1.4e6\nsuspension_damping = 30e3\nwheel_diameter = 1.1\n\
    [track]\nmodel = \"discrete\"\ncontact_stiffness = 1.35e9\nrail_mass = 60.2\n\
    rail_bending_stiffness = 6.42e6\nrail_shear_stiffness = 2.5e8\nrail_rotary_inertia = 0.24\n\
    sleeper_spacing = 0.6\npad_stiffness = 300e6\npad_damping = 30e3\nsleeper_mass = 140.0\n\
    ballast_stiffness = 60e6\nballast_damping = 50e3\n";

#[test]
fn every_key_the_reader_takes_is_listed_once() {
    let mut taken: Vec<(&str, &str)> = VEHICLE_KEYS
        .iter()
        .chain(OPTIONAL_VEHICLE_KEYS)
        .map(|k| ("vehicle", *k))
        .collect();
    for k in TRACK_KEYS.iter().chain(LAYERED_TRACK_KEYS) {
        if !taken.contains(&("track", k)) {
            taken.push(("track", k));
        }
    }
    let listed: Vec<(&str, &str)> = MODEL_KEYS.iter().map(|k| (k.table, k.key)).collect();
    for k in &taken {
        assert_eq!(
            listed.iter().filter(|l| *l == k).count(),
            1,
            "{k:?} listed once"
        );
    }
    for k in &listed {
        assert!(taken.contains(k), "{k:?} is listed but not read");
    }
    for k in MODEL_KEYS {
        let (unit, range) = k.unit_and_range();
        assert!(!range.is_empty(), "{}: no range", k.key);
        assert!(!unit.is_empty() || k.key == "model", "{}: no unit", k.key);
    }
}

/// The file with `key = value` replacing the key's line.
fn with_value(file: &str, key: &str, value: f64) -> String {
    file.lines()
        .map(|l| {
            if l.split('=').next().map(str::trim) == Some(key) {
                format!("{key} = {value:e}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn listed_ranges_are_the_ranges_the_reader_enforces() {
    let mut checked = 0;
    for k in MODEL_KEYS.iter().filter(|k| k.other.is_none()) {
        let file = if k.models == "euler-winkler" || k.models == "all" {
            EULER
        } else {
            DISCRETE
        };
        let name = format!("{}.{}", k.table, k.key);
        let limit = railrough_dynamics::validate::limit(&name).expect("a listed parameter");
        // Just past each bound (a factor 1.5: the bounds are orders of magnitude apart).
        let below = if limit.min_inclusive {
            if limit.min == 0.0 {
                -1e-9
            } else {
                limit.min / 1.5
            }
        } else {
            limit.min
        };
        for bad in [below, limit.max * 1.5] {
            match parse_model(&with_value(file, k.key, bad)) {
                Err(IoError::OutOfRange { key, .. }) => assert_eq!(key, k.key),
                other => panic!("{name} = {bad:e}: {other:?}"),
            }
        }
        checked += 1;
    }
    assert_eq!(
        checked,
        MODEL_KEYS.len() - 2,
        "all but model and static_wheel_load"
    );
}
