//! Standards tables of rail and wheel roughness, digits exactly as printed.
//!
//! Wavelengths are kept in the unit the source prints (cm for ISO 3095 Figure 2, mm for
//! CNOSSOS-EU Table G-1), including the Directive's non-standard wheel labels 120, 12, 3.2
//! and 1.2 mm. The accessors return [`BandSpectrum`]s on contiguous [`Band`]s; a test checks
//! that every printed label names its band through [`Band::from_nominal_wavelength`].

use serde::Serialize;

use crate::band::Band;
use crate::spectrum::BandSpectrum;

/// ISO 3095:2013 Figure 2, nominal band-centre wavelengths in **cm**, 40 cm down to 0.315 cm
/// (22 one-third-octave bands, k = 4 ... 25).
///
/// Source: ISO 3095:2013 *Acoustics — Railway applications — Measurement of noise emitted
/// by railbound vehicles*, 6.2.5 and Figure 2 (reference-track rail roughness limit), as
/// transcribed by jmrplens/phonometry (`rolling_stock_noise.py`,
/// `REFERENCE_TRACK_ROUGHNESS_LIMIT_DB`; its test data `FIGURE_2_WAVELENGTHS_CM`) and
/// identical to NoiseModelling `RailwayCnossosEU_2020.json` RailRoughness "3" ("EN ISO 3095
/// 2013"). The figure's axis labels 3.15, 1.25, 0.63 and 0.315 cm as 3.2, 1.3, 0.6 and 0.3.
/// EN 15610:2009 Annex B.9.2 prints the same 22 values as the "2007 TSI limit".
pub const ISO3095_2013_LIMIT_WAVELENGTHS_CM: [f64; 22] = [
    40.0, 31.5, 25.0, 20.0, 16.0, 12.5, 10.0, 8.0, 6.3, 5.0, 4.0, 3.15, 2.5, 2.0, 1.6, 1.25, 1.0,
    0.8, 0.63, 0.5, 0.4, 0.315,
];

/// ISO 3095:2013 Figure 2 limit, dB re 1 um, one value per entry of
/// [`ISO3095_2013_LIMIT_WAVELENGTHS_CM`] (same source). ISO 3095:2013 prints nothing above
/// 0.40 m or below 3.15 mm.
pub const ISO3095_2013_LIMIT_DB: [f64; 22] = [
    17.1, 15.0, 13.0, 11.0, 9.0, 7.0, 4.9, 2.9, 0.9, -1.1, -3.2, -5.0, -5.6, -6.2, -6.8, -7.4,
    -8.0, -8.6, -9.2, -9.8, -10.4, -11.0,
];

/// CNOSSOS-EU Table G-1 (rail roughness `L_r,TR`), nominal wavelengths in **mm**, 2000 mm
/// down to 0.8 mm (35 bands, k = -3 ... 31).
///
/// Source: Commission Directive (EU) 2015/996, Annex II Appendix G, Table G-1 (second table,
/// rail), as replaced by Commission Delegated Directive (EU) 2021/1226 Annex point (20)(a);
/// transcribed by jmrplens/phonometry (`cnossos_rail.py`, `_WAVELENGTHS_STANDARD`,
/// `_TABLE_G1B`) and by NoiseModelling `RailwayCnossosEU_2020.json` (RailRoughness "3" and
/// "4"), which agree.
pub const CNOSSOS_RAIL_WAVELENGTHS_MM: [f64; 35] = [
    2000.0, 1600.0, 1250.0, 1000.0, 800.0, 630.0, 500.0, 400.0, 315.0, 250.0, 200.0, 160.0, 125.0,
    100.0, 80.0, 63.0, 50.0, 40.0, 31.5, 25.0, 20.0, 16.0, 12.5, 10.0, 8.0, 6.3, 5.0, 4.0, 3.15,
    2.5, 2.0, 1.6, 1.25, 1.0, 0.8,
];

/// CNOSSOS-EU Table G-1 rail class **E** ("EN ISO 3095:2013, well maintained and very
/// smooth"), dB re 1 um, per [`CNOSSOS_RAIL_WAVELENGTHS_MM`] (same source).
///
/// Between 400 mm and 3.15 mm these are the ISO 3095:2013 values. The flat 17.1 dB above 400
/// mm and the -0.6 dB per band continuation below 3.15 mm are the **CNOSSOS extension** of the
/// ISO limit, not ISO data.
pub const CNOSSOS_RAIL_E_DB: [f64; 35] = [
    17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 15.0, 13.0, 11.0, 9.0, 7.0, 4.9, 2.9, 0.9,
    -1.1, -3.2, -5.0, -5.6, -6.2, -6.8, -7.4, -8.0, -8.6, -9.2, -9.8, -10.4, -11.0, -11.6, -12.2,
    -12.8, -13.4, -14.0, -14.0,
];

/// CNOSSOS-EU Table G-1 rail class **M** ("EU average network, normally maintained"), dB re
/// 1 um, per [`CNOSSOS_RAIL_WAVELENGTHS_MM`] (same source; the M column as replaced in 2021).
pub const CNOSSOS_RAIL_M_DB: [f64; 35] = [
    35.0, 31.0, 28.0, 25.0, 23.0, 20.0, 17.0, 13.5, 10.5, 9.0, 6.5, 5.5, 5.0, 3.5, 2.0, 0.1, -0.2,
    -0.3, -0.8, -3.0, -5.0, -7.0, -8.0, -9.0, -10.0, -12.0, -13.0, -14.0, -15.0, -16.0, -17.0,
    -18.0, -19.0, -19.0, -19.0,
];

/// CNOSSOS-EU Table G-1 (wheel roughness `L_r,VEH`), wavelengths in **mm** exactly as the
/// Directive prints them, 1000 mm down to 0.8 mm (32 bands, k = 0 ... 31): note 120, 12, 3.2
/// and 1.2 mm where the standard series reads 125, 12.5, 3.15 and 1.25.
///
/// Source: Commission Directive (EU) 2015/996, Annex II Appendix G, Table G-1 (first table,
/// wheel), as re-issued by the corrigendum of OJ L 5, 10.1.2018 (not replaced by (EU)
/// 2021/1226); transcribed by jmrplens/phonometry (`cnossos_rail.py`, `_WAVELENGTHS_WHEEL`,
/// `_TABLE_G1A`). NoiseModelling `RailwayCnossosEU_2020.json` Vehicle.WheelRoughness "3",
/// "4", "5" holds the same columns unrounded on the 2000 to 0.8 mm grid (e.g. 2.1685 for
/// 2.2, 11.110 for 11.1).
pub const CNOSSOS_WHEEL_WAVELENGTHS_MM: [f64; 32] = [
    1000.0, 800.0, 630.0, 500.0, 400.0, 315.0, 250.0, 200.0, 160.0, 120.0, 100.0, 80.0, 63.0, 50.0,
    40.0, 31.5, 25.0, 20.0, 16.0, 12.0, 10.0, 8.0, 6.3, 5.0, 4.0, 3.2, 2.5, 2.0, 1.6, 1.2, 1.0,
    0.8,
];

/// CNOSSOS-EU Table G-1 wheel column **c**, cast-iron block (tread) braked, dB re 1 um, per
/// [`CNOSSOS_WHEEL_WAVELENGTHS_MM`] (same source).
pub const CNOSSOS_WHEEL_CAST_IRON_DB: [f64; 32] = [
    2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.4, 0.6, 2.6, 5.8, 8.8, 11.1, 11.0, 9.8, 7.5, 5.1,
    3.0, 1.3, 0.2, -0.7, -1.2, -1.0, 0.3, 0.2, 1.3, 3.1, 3.1, 3.1, 3.1, 3.1,
];

/// CNOSSOS-EU Table G-1 wheel column **k**, composite or sinter block braked, dB re 1 um, per
/// [`CNOSSOS_WHEEL_WAVELENGTHS_MM`] (same source).
pub const CNOSSOS_WHEEL_COMPOSITE_DB: [f64; 32] = [
    -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.3, -4.6, -4.9, -5.2, -6.3,
    -6.8, -7.2, -7.3, -7.3, -7.1, -6.9, -6.7, -6.0, -3.7, -2.4, -2.6, -2.5, -2.5, -2.5, -2.5, -2.5,
];

/// CNOSSOS-EU Table G-1 wheel column **n**, non-tread braked (disc, drum or magnetic), dB re
/// 1 um, per [`CNOSSOS_WHEEL_WAVELENGTHS_MM`] (same source).
pub const CNOSSOS_WHEEL_DISC_DB: [f64; 32] = [
    -5.9, -5.9, -5.9, -5.9, -5.9, -5.9, 2.3, 2.8, 2.6, 1.2, 2.1, 0.9, -0.3, -1.6, -2.9, -4.9, -7.0,
    -8.6, -9.3, -9.5, -10.1, -10.3, -10.3, -10.8, -10.9, -9.5, -9.5, -9.5, -9.5, -9.5, -9.5, -9.5,
];

/// CNOSSOS-EU rail roughness classes of Table G-1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum RailClass {
    /// "E": EN ISO 3095:2013, well maintained and very smooth.
    E,
    /// "M": EU average network, normally maintained.
    M,
}

/// CNOSSOS-EU wheel roughness classes of Table G-1, by brake type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum WheelClass {
    /// "c": cast-iron block (tread) braked.
    CastIron,
    /// "k": composite or sinter block braked.
    Composite,
    /// "n": non-tread braked (disc, drum, magnetic).
    Disc,
}

/// Index of the first (longest) band of each table; the tables are contiguous, which a test
/// checks label by label against [`Band::from_nominal_wavelength`].
const ISO_FIRST_INDEX: i32 = 4;
const CNOSSOS_RAIL_FIRST_INDEX: i32 = -3;
const CNOSSOS_WHEEL_FIRST_INDEX: i32 = 0;

fn table(first_index: i32, levels: &[f64]) -> BandSpectrum {
    let bands = (0..levels.len())
        .map(|i| Band::new(first_index + i as i32))
        .collect();
    BandSpectrum {
        bands,
        levels_db: levels.to_vec(),
    }
}

/// The ISO 3095:2013 Figure 2 limit: 22 bands from 0.40 m to 3.15 mm, dB re 1 um
/// ([`ISO3095_2013_LIMIT_DB`]).
pub fn iso3095_2013_limit() -> BandSpectrum {
    table(ISO_FIRST_INDEX, &ISO3095_2013_LIMIT_DB)
}

/// The ISO 3095:2013 limit inside its range (0.40 m to 3.15 mm), extended with the CNOSSOS-EU
/// class E values outside it: 35 bands from 2 m to 0.8 mm.
///
/// The extension (flat 17.1 dB from 2 m to 0.5 m; -11.6 to -14.0 dB from 2.5 mm to 0.8 mm) is
/// CNOSSOS data, not ISO data (domain.md 1.2). This is the default rail synthesis target: the
/// paper's 4 m segments need wavelengths up to 1 m.
pub fn iso3095_2013_limit_extended() -> BandSpectrum {
    let iso = iso3095_2013_limit();
    let cnossos = cnossos_rail(RailClass::E);
    let levels_db = cnossos
        .iter()
        .map(|(b, l)| iso.level_at(b).unwrap_or(l))
        .collect();
    BandSpectrum {
        bands: cnossos.bands,
        levels_db,
    }
}

/// A CNOSSOS-EU Table G-1 rail roughness class, 35 bands from 2 m to 0.8 mm, dB re 1 um.
pub fn cnossos_rail(class: RailClass) -> BandSpectrum {
    let levels: &[f64] = match class {
        RailClass::E => &CNOSSOS_RAIL_E_DB,
        RailClass::M => &CNOSSOS_RAIL_M_DB,
    };
    table(CNOSSOS_RAIL_FIRST_INDEX, levels)
}

/// A CNOSSOS-EU Table G-1 wheel roughness class, 32 bands from 1 m to 0.8 mm, dB re 1 um.
///
/// Johansson's (2006) X2 wheel spectrum used in the paper was not found; domain.md 3.2
/// suggests the cast-iron class, optionally raised by a few dB, as a labelled proxy.
pub fn cnossos_wheel(class: WheelClass) -> BandSpectrum {
    let levels: &[f64] = match class {
        WheelClass::CastIron => &CNOSSOS_WHEEL_CAST_IRON_DB,
        WheelClass::Composite => &CNOSSOS_WHEEL_COMPOSITE_DB,
        WheelClass::Disc => &CNOSSOS_WHEEL_DISC_DB,
    };
    table(CNOSSOS_WHEEL_FIRST_INDEX, levels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn level(s: &BandSpectrum, nominal_m: f64) -> f64 {
        let band = Band::from_nominal_wavelength(nominal_m).expect("a band label");
        s.level_at(band).expect("band in table")
    }

    #[test]
    fn printed_values_retyped() {
        // Re-typed from domain.md 1.1, 1.2 and 3.2 (and the sources they cite). Printed to one
        // decimal; comparison with 1e-12 only absorbs the literal's binary rounding.
        let iso = iso3095_2013_limit();
        for (w, l) in [
            (0.40, 17.1),
            (0.063, 0.9),
            (0.04, -3.2),
            (0.0315, -5.0),
            (0.01, -8.0),
            (0.00315, -11.0),
        ] {
            assert_relative_eq!(level(&iso, w), l, epsilon = 1e-12);
        }
        let e = cnossos_rail(RailClass::E);
        let m = cnossos_rail(RailClass::M);
        for (w, le, lm) in [
            (2.0, 17.1, 35.0),
            (0.4, 17.1, 13.5),
            (0.05, -1.1, -0.2),
            (0.0025, -11.6, -16.0),
            (0.0008, -14.0, -19.0),
        ] {
            assert_relative_eq!(level(&e, w), le, epsilon = 1e-12);
            assert_relative_eq!(level(&m, w), lm, epsilon = 1e-12);
        }
        let c = cnossos_wheel(WheelClass::CastIron);
        let k = cnossos_wheel(WheelClass::Composite);
        let n = cnossos_wheel(WheelClass::Disc);
        for (w, lc, lk, ln) in [
            (1.0, 2.2, -4.0, -5.9),
            (0.125, 0.6, -4.0, 1.2),
            (0.05, 11.1, -4.9, -1.6),
            (0.25, 2.2, -4.0, 2.3),
            (0.0125, 1.3, -7.3, -9.5),
            (0.00315, 0.2, -2.4, -9.5),
            (0.0008, 3.1, -2.5, -9.5),
        ] {
            assert_relative_eq!(level(&c, w), lc, epsilon = 1e-12);
            assert_relative_eq!(level(&k, w), lk, epsilon = 1e-12);
            assert_relative_eq!(level(&n, w), ln, epsilon = 1e-12);
        }
    }

    #[test]
    fn tables_map_onto_contiguous_bands() {
        let cases = [
            (iso3095_2013_limit(), 4, 25),
            (iso3095_2013_limit_extended(), -3, 31),
            (cnossos_rail(RailClass::E), -3, 31),
            (cnossos_rail(RailClass::M), -3, 31),
            (cnossos_wheel(WheelClass::CastIron), 0, 31),
            (cnossos_wheel(WheelClass::Composite), 0, 31),
            (cnossos_wheel(WheelClass::Disc), 0, 31),
        ];
        for (s, first, last) in cases {
            s.check().unwrap();
            let idx: Vec<i32> = s.bands.iter().map(|b| b.index).collect();
            assert_eq!(idx, (first..=last).collect::<Vec<_>>());
        }
        // Every printed label names the band its position implies (the Directive's 120, 12,
        // 3.2 and 1.2 mm included).
        let labels: [(&[f64], f64, i32); 3] = [
            (&ISO3095_2013_LIMIT_WAVELENGTHS_CM, 0.01, ISO_FIRST_INDEX),
            (&CNOSSOS_RAIL_WAVELENGTHS_MM, 1e-3, CNOSSOS_RAIL_FIRST_INDEX),
            (
                &CNOSSOS_WHEEL_WAVELENGTHS_MM,
                1e-3,
                CNOSSOS_WHEEL_FIRST_INDEX,
            ),
        ];
        for (wavelengths, to_m, first) in labels {
            for (i, &w) in wavelengths.iter().enumerate() {
                assert_eq!(
                    Band::from_nominal_wavelength(w * to_m),
                    Some(Band::new(first + i as i32)),
                    "{w}"
                );
            }
        }
        assert_eq!(Band::from_nominal_wavelength(0.120), Some(Band::new(9)));
    }

    #[test]
    fn iso_limit_equals_cnossos_e_inside_and_extension_is_cnossos_outside() {
        let iso = iso3095_2013_limit();
        let ext = iso3095_2013_limit_extended();
        let e = cnossos_rail(RailClass::E);
        for (b, l) in ext.iter() {
            // domain.md 1.2: the E column is the ISO limit between 0.4 m and 3.15 mm.
            assert_relative_eq!(l, e.level_at(b).unwrap(), epsilon = 1e-12);
            if let Some(li) = iso.level_at(b) {
                assert_relative_eq!(l, li, epsilon = 1e-12);
            }
        }
        // Shape claims of domain.md 1.1: exactly -0.6 dB per band below 3.15 cm.
        let short: Vec<f64> = iso.levels_db[11..].to_vec();
        for w in short.windows(2) {
            assert_relative_eq!(w[1] - w[0], -0.6, epsilon = 1e-9);
        }
    }
}
