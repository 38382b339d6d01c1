//! The model file: the README's example, every error, and the writer's round trip.

use std::path::Path;

use proptest::prelude::*;
use railrough_dynamics::{Model, RailModel};
use railrough_io::{
    model_to_toml, parse_model, parse_model_from_table, parse_toml_table, read_model, IoError,
    OPTIONAL_VEHICLE_KEYS, TRACK_KEYS, VEHICLE_KEYS,
};

/// The model file of the README's "File formats", verbatim.
const INTERFACE_EXAMPLE: &str = r#"
[vehicle]
wheel_mass = 600.0              # kg, unsprung mass per wheel
bogie_mass = 1000.0             # kg, sprung mass above the primary suspension
suspension_stiffness = 1.40e6   # N/m
suspension_damping = 30.0e3     # N s/m
wheel_diameter = 1.1            # m

[track]
# model = "euler-winkler"        # optional: the rail model; this is the default
contact_stiffness = 1.35e9        # N/m, linearised wheel-rail contact
rail_mass = 56.0                  # kg/m
rail_bending_stiffness = 4.86e6   # N m^2
foundation_stiffness = 77.0e6     # N/m^2, per metre of rail
foundation_damping = 32.8e3       # N s/m^2, per metre of rail
"#;

fn model_bits(m: &Model) -> [u64; 10] {
    let v = &m.vehicle;
    let t = &m.track;
    [
        v.m_w,
        v.m_b,
        v.k1,
        v.c1,
        v.wheel_diameter,
        t.k_h,
        t.m_r,
        t.ei,
        t.k_f,
        t.c_f,
    ]
    .map(f64::to_bits)
}

/// The example with the line holding `key =` replaced by `replacement` (or removed).
fn with_line(key: &str, replacement: Option<&str>) -> String {
    let mut found = false;
    let out: Vec<String> = INTERFACE_EXAMPLE
        .lines()
        .filter_map(|l| {
            if l.starts_with(&format!("{key} ")) {
                found = true;
                replacement.map(str::to_string)
            } else {
                Some(l.to_string())
            }
        })
        .collect();
    assert!(found, "no line for {key}");
    out.join("\n")
}

fn err(text: &str) -> (IoError, String) {
    let e = parse_model(text).expect_err("the model should be rejected");
    let msg = e.to_string();
    (e, msg)
}

#[test]
fn interface_example_reads_as_table1() {
    let m = parse_model(INTERFACE_EXAMPLE).unwrap();
    // The same decimal literals through the same f64 parser: identical bits.
    assert_eq!(model_bits(&m), model_bits(&Model::table1()));
    assert_eq!(m.track.model, RailModel::EulerWinkler);
}

#[test]
fn model_key_is_optional_and_named_models_are_read() {
    let explicit = INTERFACE_EXAMPLE.replace("# model = ", "model = ");
    let m = parse_model(&explicit).unwrap();
    assert_eq!(m.track.model, RailModel::EulerWinkler);
}

#[test]
fn integers_are_accepted_as_numbers() {
    let text = with_line("wheel_mass", Some("wheel_mass = 600"));
    let m = parse_model(&text).unwrap();
    assert_eq!(m.vehicle.m_w.to_bits(), 600.0f64.to_bits());
}

#[test]
fn static_wheel_load_is_accepted_and_ignored() {
    let plain = parse_model(INTERFACE_EXAMPLE).unwrap();
    let text = INTERFACE_EXAMPLE.replace(
        "wheel_diameter = 1.1",
        "wheel_diameter = 1.1\nstatic_wheel_load = 70.0e3",
    );
    assert_eq!(parse_model(&text).unwrap(), plain);
    for bad in ["-1.0", "nan", "\"heavy\""] {
        let text = INTERFACE_EXAMPLE.replace(
            "wheel_diameter = 1.1",
            &format!("wheel_diameter = 1.1\nstatic_wheel_load = {bad}"),
        );
        let (_, msg) = err(&text);
        assert!(msg.contains("static_wheel_load"), "{bad}: {msg}");
    }
}

#[test]
fn unknown_key_names_key_table_and_allowed_keys() {
    let text = INTERFACE_EXAMPLE.replace(
        "wheel_diameter = 1.1",
        "wheel_diameter = 1.1\nwheel_diam = 1.0",
    );
    let (e, msg) = err(&text);
    match &e {
        IoError::UnknownKey {
            table,
            key,
            allowed,
            ..
        } => {
            assert_eq!((table.as_str(), key.as_str()), ("vehicle", "wheel_diam"));
            assert_eq!(
                allowed,
                &VEHICLE_KEYS
                    .iter()
                    .chain(OPTIONAL_VEHICLE_KEYS)
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
            );
        }
        other => panic!("wrong variant {other:?}"),
    }
    assert!(
        msg.contains("`wheel_diam`") && msg.contains("[vehicle]") && msg.contains("wheel_diameter"),
        "{msg}"
    );

    let text = INTERFACE_EXAMPLE.replace(
        "rail_mass = 56.0",
        "rail_mass = 56.0\nsleeper_spacing = 0.6",
    );
    let (e, msg) = err(&text);
    assert!(
        matches!(&e, IoError::UnknownKey { table, key, .. } if table == "track" && key == "sleeper_spacing"),
        "{e:?}"
    );
    assert!(msg.contains("foundation_damping"), "{msg}");
}

#[test]
fn unknown_tables_and_top_level_keys_are_errors() {
    let (e, msg) = err(&format!("{INTERFACE_EXAMPLE}\n[wheel]\nradius = 0.5\n"));
    assert!(
        matches!(&e, IoError::UnknownTable { table, .. } if table == "wheel"),
        "{e:?}"
    );
    assert!(
        msg.contains("[wheel]") && msg.contains("vehicle, track"),
        "{msg}"
    );

    let (e, msg) = err(&format!("speed = 20.0\n{INTERFACE_EXAMPLE}"));
    assert!(
        matches!(&e, IoError::UnknownKey { table, key, .. } if table.is_empty() && key == "speed"),
        "{e:?}"
    );
    assert!(msg.contains("top level"), "{msg}");

    // A sub-table is a key of its parent.
    let (e, _) = err(&format!(
        "{INTERFACE_EXAMPLE}\n[track.pad]\nstiffness = 1e9\n"
    ));
    assert!(
        matches!(&e, IoError::UnknownKey { table, key, .. } if table == "track" && key == "pad"),
        "{e:?}"
    );
}

#[test]
fn every_missing_key_is_named() {
    for (table, keys) in [("vehicle", VEHICLE_KEYS), ("track", TRACK_KEYS)] {
        for &key in keys.iter().filter(|&&k| k != "model") {
            let (e, msg) = err(&with_line(key, None));
            assert!(
                matches!(&e, IoError::MissingKey { table: t, key: k, .. } if t == table && k == key),
                "{key}: {e:?}"
            );
            assert!(msg.contains(key) && msg.contains(table), "{msg}");
        }
    }
}

#[test]
fn missing_table_is_named() {
    let vehicle_only = INTERFACE_EXAMPLE.split("[track]").next().unwrap();
    let (e, msg) = err(vehicle_only);
    assert!(
        matches!(&e, IoError::MissingTable { table, .. } if table == "track"),
        "{e:?}"
    );
    assert!(msg.contains("[track]"), "{msg}");
}

#[test]
fn wrong_types_name_key_and_expected_type() {
    let (e, msg) = err(&with_line("rail_mass", Some("rail_mass = \"56\"")));
    assert!(
        matches!(&e, IoError::WrongType { key, expected: "a number", found: "string", .. } if key == "rail_mass"),
        "{e:?}"
    );
    assert!(
        msg.contains("rail_mass") && msg.contains("a number"),
        "{msg}"
    );

    let (e, _) = err(&with_line("wheel_mass", Some("wheel_mass = [600.0]")));
    assert!(
        matches!(&e, IoError::WrongType { key, .. } if key == "wheel_mass"),
        "{e:?}"
    );

    let (e, _) = err(&INTERFACE_EXAMPLE.replace("# model = \"euler-winkler\"", "model = 1"));
    assert!(
        matches!(&e, IoError::WrongType { key, .. } if key == "model"),
        "{e:?}"
    );

    let (e, msg) = err("vehicle = 3\n[track]\n");
    assert!(
        matches!(&e, IoError::WrongType { key, expected: "a table", .. } if key == "vehicle"),
        "{e:?}"
    );
    assert!(msg.contains("a table"), "{msg}");
}

#[test]
fn out_of_range_values_name_key_value_and_range() {
    let positive = [
        ("wheel_mass", "vehicle"),
        ("bogie_mass", "vehicle"),
        ("suspension_stiffness", "vehicle"),
        ("wheel_diameter", "vehicle"),
        ("contact_stiffness", "track"),
        ("rail_mass", "track"),
        ("rail_bending_stiffness", "track"),
        ("foundation_stiffness", "track"),
        ("foundation_damping", "track"),
    ];
    for (key, table) in positive {
        for bad in ["0.0", "-1.5", "nan", "inf", "-inf"] {
            let (e, msg) = err(&with_line(key, Some(&format!("{key} = {bad}"))));
            match &e {
                IoError::OutOfRange {
                    table: t,
                    key: k,
                    allowed,
                    ..
                } => {
                    assert_eq!((t.as_str(), k.as_str()), (table, key));
                    assert_eq!(*allowed, "> 0 and finite");
                }
                other => panic!("{key} = {bad}: wrong variant {other:?}"),
            }
            assert!(msg.contains(key) && msg.contains("> 0 and finite"), "{msg}");
        }
    }
    // Suspension damping may be zero, not negative.
    let m = parse_model(&with_line(
        "suspension_damping",
        Some("suspension_damping = 0"),
    ))
    .unwrap();
    assert_eq!(m.vehicle.c1.to_bits(), 0.0f64.to_bits());
    let (e, msg) = err(&with_line(
        "suspension_damping",
        Some("suspension_damping = -1.0"),
    ));
    assert!(
        matches!(&e, IoError::OutOfRange { allowed: ">= 0 and finite", value, .. } if (*value + 1.0).abs() < 1e-15),
        "{e:?}"
    );
    assert!(msg.contains("-1"), "{msg}");
}

#[test]
fn zero_foundation_damping_says_why() {
    let (_, msg) = err(&with_line(
        "foundation_damping",
        Some("foundation_damping = 0.0"),
    ));
    assert!(msg.contains("cut-on"), "{msg}");
}

#[test]
fn unknown_rail_model_lists_the_models() {
    let (e, msg) =
        err(&INTERFACE_EXAMPLE.replace("# model = \"euler-winkler\"", "model = \"timoshenko\""));
    assert!(
        matches!(&e, IoError::UnknownRailModel { name, .. } if name == "timoshenko"),
        "{e:?}"
    );
    assert!(
        msg.contains("timoshenko") && msg.contains("euler-winkler"),
        "{msg}"
    );
}

#[test]
fn syntax_error_gives_line_and_column() {
    let text = "[vehicle]\nwheel_mass = 600.0\nbogie_mass = = 3\n";
    let (e, msg) = err(text);
    assert!(matches!(e, IoError::TomlSyntax { line: 3, .. }), "{e:?}");
    assert!(msg.contains("line 3"), "{msg}");
    assert!(!msg.contains('\n'), "one line: {msg}");
}

#[test]
fn read_model_names_the_file() {
    let dir = std::env::temp_dir().join(format!("railrough-io-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("model.toml");
    std::fs::write(&path, with_line("rail_mass", None)).unwrap();
    let e = read_model(&path).unwrap_err();
    assert_eq!(e.path(), Some(path.as_path()));
    assert!(
        e.to_string().starts_with(&path.display().to_string()),
        "{e}"
    );
    std::fs::write(&path, INTERFACE_EXAMPLE).unwrap();
    assert_eq!(
        model_bits(&read_model(&path).unwrap()),
        model_bits(&Model::table1())
    );
    std::fs::remove_dir_all(&dir).unwrap();

    let missing = Path::new("/nonexistent/model.toml");
    let e = read_model(missing).unwrap_err();
    assert!(matches!(e, IoError::Read { .. }), "{e:?}");
    assert!(e.to_string().contains("/nonexistent/model.toml"), "{e}");
}

#[test]
fn simulation_file_tables_are_allowed_when_named() {
    let sim = format!(
        "{INTERFACE_EXAMPLE}\n[run]\nspeed = 20.0\nlength = 67.0\nsample_rate = 25600.0\n\n[roughness]\nrail_profile = \"rail.csv\"\n"
    );
    let table = parse_toml_table(&sim).unwrap();
    let m = parse_model_from_table(&table, &["run", "roughness"]).unwrap();
    assert_eq!(model_bits(&m), model_bits(&Model::table1()));

    let e = parse_model_from_table(&table, &["run"]).unwrap_err();
    assert!(
        matches!(&e, IoError::UnknownTable { table, allowed, .. } if table == "roughness" && allowed.len() == 3),
        "{e:?}"
    );
    let e = e.with_path(Path::new("sim.toml"));
    assert!(
        e.to_string()
            .starts_with("sim.toml: unknown table [roughness]"),
        "{e}"
    );
}

#[test]
fn writer_round_trips_table1() {
    let m = Model::table1();
    let text = model_to_toml(&m);
    let back = parse_model(&text).unwrap();
    assert_eq!(model_bits(&back), model_bits(&m));
    assert_eq!(back.track.model, m.track.model);
}

/// Decimal exponents spanning each parameter's allowed range (Model::validate), in the
/// order of the proptest's values: m_w, m_b, k1, c1, D, k_h, m_r, EI, k_f, c_f.
const EXPONENT_RANGES: [(f64, f64); 10] = [
    (-2.0, 5.0),
    (-2.0, 6.0),
    (1.0, 11.0),
    (-3.0, 9.0),
    (-1.0, 0.0),
    (4.0, 12.0),
    (-1.0, 4.0),
    (1.0, 10.0),
    (1.0, 12.0),
    (-2.0, 10.0),
];

proptest! {
    /// Any valid model written and read back is the same model, bit for bit, across the
    /// whole allowed range of magnitudes (the shortest round-trip formatting must stay a
    /// TOML float).
    #[test]
    fn writer_round_trips_any_valid_model(
        fractions in proptest::array::uniform10(0.0f64..1.0),
        mantissas in proptest::array::uniform10(1.0f64..10.0),
        zero_c1 in any::<bool>(),
    ) {
        let x: Vec<f64> = fractions
            .iter()
            .zip(&mantissas)
            .zip(&EXPONENT_RANGES)
            .map(|((f, m), (lo, hi))| m * 10f64.powf((lo + f * (hi - lo)).round()))
            .collect();
        let mut m = Model::table1();
        m.vehicle.m_w = x[0];
        m.vehicle.m_b = x[1];
        m.vehicle.k1 = x[2];
        m.vehicle.c1 = if zero_c1 { 0.0 } else { x[3] };
        m.vehicle.wheel_diameter = x[4];
        m.track.k_h = x[5];
        m.track.m_r = x[6];
        m.track.ei = x[7];
        m.track.k_f = x[8];
        m.track.c_f = x[9];
        prop_assume!(m.validate().is_ok());
        let back = parse_model(&model_to_toml(&m)).unwrap();
        prop_assert_eq!(model_bits(&back), model_bits(&m));
    }

    /// Any value from 1e-300 to 1e300 in any key is either a valid model or an
    /// out-of-range error naming a key: never a panic, never a model that validation
    /// refuses.
    #[test]
    fn any_magnitude_is_a_valid_model_or_a_range_error(
        vals in proptest::array::uniform10(-300.0f64..300.0),
        mantissas in proptest::array::uniform10(1.0f64..10.0),
    ) {
        let x: Vec<f64> = vals.iter().zip(&mantissas).map(|(e, m)| m * 10f64.powf(e.round())).collect();
        let mut m = Model::table1();
        m.vehicle.m_w = x[0];
        m.vehicle.m_b = x[1];
        m.vehicle.k1 = x[2];
        m.vehicle.c1 = x[3];
        m.vehicle.wheel_diameter = x[4];
        m.track.k_h = x[5];
        m.track.m_r = x[6];
        m.track.ei = x[7];
        m.track.k_f = x[8];
        m.track.c_f = x[9];
        match parse_model(&model_to_toml(&m)) {
            Ok(back) => prop_assert!(back.validate().is_ok()),
            Err(e) => prop_assert!(matches!(e, IoError::OutOfRange { .. }), "{e}"),
        }
    }
}

#[test]
fn layered_models_read_their_keys_and_round_trip() {
    let text = include_str!("../../../examples/discrete-uic60.toml");
    let m = parse_model(text).unwrap();
    assert_eq!(m.track.model, railrough_dynamics::RailModel::Discrete);
    let s = m.track.supports.unwrap();
    assert!((s.spacing - 0.6).abs() < 1e-15);
    assert!((m.track.shear.unwrap().kappa_ga - 2.5e8).abs() < 1e-6);
    assert_eq!(parse_model(&model_to_toml(&m)).unwrap(), m);
    // Euler-Bernoulli rail: both shear keys absent.
    let euler = text
        .lines()
        .filter(|l| !l.starts_with("rail_shear") && !l.starts_with("rail_rotary"))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(parse_model(&euler).unwrap().track.shear.is_none());
    // One shear key without the other names the missing one.
    let half = text
        .lines()
        .filter(|l| !l.starts_with("rail_rotary"))
        .collect::<Vec<_>>()
        .join("\n");
    let e = parse_model(&half).unwrap_err().to_string();
    assert!(e.contains("rail_rotary_inertia"), "{e}");
    // A Winkler key in a layered model is an unknown key there.
    let e = parse_model(&format!("{text}\nfoundation_stiffness = 1e8\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("foundation_stiffness"), "{e}");
    // Two-layer takes the same keys.
    let two = text.replace("\"discrete\"", "\"two-layer\"");
    assert_eq!(
        parse_model(&two).unwrap().track.model,
        railrough_dynamics::RailModel::TwoLayer
    );
}
