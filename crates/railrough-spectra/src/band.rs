//! Base-10 one-third-octave bands of wavelength (EN 15610, EN 61260-1, EN ISO 266).

use serde::Serialize;

/// Reference roughness r0 = 1 um, in metres: band levels are `10 lg(r_rms^2 / r0^2)` dB
/// (EN 15610:2009 3.3, Formula 1).
pub const R0_M: f64 = 1e-6;

/// Half a band in decades of wavenumber: the edges sit at the centre times `10^(±1/20)`.
const HALF_BAND_DECADES: f64 = 0.05;

/// How far (in band indices) a wavelength label may sit from an exact band centre and still
/// name that band. Printed labels differ from exact centres by up to 0.23 of a band
/// (EN 15610 Annex B.9.2 types 3.15 mm as 0.003 m); neighbouring centres are 1 apart.
const LABEL_TOLERANCE_BANDS: f64 = 0.3;

/// R10 preferred numbers times 100 (EN ISO 266), indexed by the band's position in its decade
/// counted from the long-wavelength end: 1, 0.8, 0.63, ... read as 100, 800, 630 with the
/// decade applied separately.
const R10_HUNDREDTHS: [u32; 10] = [100, 125, 160, 200, 250, 315, 400, 500, 630, 800];

/// A one-third-octave band of wavelength on the base-10 grid.
///
/// Band `index` k has centre wavenumber `10^(k/10)` cycles/m (centre wavelength `10^(-k/10)`
/// m) and edges at the centre wavenumber times `10^(±1/20)`. k = 0 is the 1 m band, k = 10
/// the 0.1 m band, k = 25 the 3.15 mm band; larger k means shorter wavelength.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Band {
    /// Band index k: centre wavenumber `10^(k/10)` cycles/m.
    pub index: i32,
}

impl Band {
    /// The band with index k.
    pub const fn new(index: i32) -> Band {
        Band { index }
    }

    /// Centre wavenumber `10^(k/10)`, cycles/m.
    pub fn centre_wavenumber(self) -> f64 {
        10f64.powf(f64::from(self.index) / 10.0)
    }

    /// Lower band edge `10^((k - 1/2)/10)`, cycles/m (the long-wavelength edge).
    ///
    /// Computed from the edge's own exponent, so it is bit-identical to the upper edge of the
    /// band below ([`Band::upper_wavenumber`] of index k - 1).
    pub fn lower_wavenumber(self) -> f64 {
        edge_wavenumber(2 * i64::from(self.index) - 1)
    }

    /// Upper band edge `10^((k + 1/2)/10)`, cycles/m (the short-wavelength edge).
    pub fn upper_wavenumber(self) -> f64 {
        edge_wavenumber(2 * i64::from(self.index) + 1)
    }

    /// Bandwidth in wavenumber, cycles/m: `(10^0.05 - 10^-0.05)` times the centre, i.e.
    /// 0.230768 times the centre wavenumber.
    pub fn bandwidth(self) -> f64 {
        self.upper_wavenumber() - self.lower_wavenumber()
    }

    /// Exact centre wavelength `10^(-k/10)`, m.
    pub fn centre_wavelength_m(self) -> f64 {
        10f64.powf(-f64::from(self.index) / 10.0)
    }

    /// Nominal centre wavelength, m: the R10 label (EN ISO 266 preferred numbers read as
    /// wavelengths), e.g. 1, 0.8, 0.63, 0.5, 0.4, 0.315, ... 0.0063, 0.005, 0.004, 0.00315.
    ///
    /// The result is the double nearest the decimal label (0.63, not 0.6309573...), so it
    /// prints as the label.
    pub fn nominal_wavelength_m(self) -> f64 {
        // Wavelength exponent in tenths of a decade: centre wavelength = 10^(-k/10).
        let tenths = -i64::from(self.index);
        let decade = tenths.div_euclid(10);
        let step = tenths.rem_euclid(10) as usize;
        let mantissa = f64::from(R10_HUNDREDTHS[step]);
        // The label is mantissa * 10^(decade - 2). Dividing or multiplying two exactly
        // representable integers rounds once, so the result is the double nearest the label.
        let exponent = decade - 2;
        if exponent >= 0 {
            mantissa * pow10_exact(exponent as u32)
        } else {
            mantissa / pow10_exact((-exponent) as u32)
        }
    }

    /// Long-wavelength band edge `10^(-(k - 1/2)/10)`, m (the reciprocal of the lower
    /// wavenumber edge).
    pub fn long_edge_wavelength_m(self) -> f64 {
        edge_wavenumber(-(2 * i64::from(self.index) - 1))
    }

    /// Short-wavelength band edge `10^(-(k + 1/2)/10)`, m (the reciprocal of the upper
    /// wavenumber edge).
    pub fn short_edge_wavelength_m(self) -> f64 {
        edge_wavenumber(-(2 * i64::from(self.index) + 1))
    }

    /// Band-centre frequency in Hz (not rad/s) at a speed in m/s: `f = v * 10^(k/10)`.
    pub fn centre_frequency_hz(self, speed_mps: f64) -> f64 {
        speed_mps * self.centre_wavenumber()
    }

    /// The band a wavelength label names, tolerant to the rounding of printed labels.
    ///
    /// Accepts any wavelength within 0.3 of a band index of an exact band centre (a factor
    /// `10^0.03` = 1.072 either side). That covers exact centres (0.0063096), R10 labels
    /// (0.0063, 0.63, 0.00315) and the coarser labels printed in the sources (0.006 m and
    /// 0.003 m in EN 15610 Annex B.9.2; 120, 12, 3.2 and 1.2 mm in CNOSSOS-EU Table G-1).
    /// Returns `None` for a wavelength between bands, or that is not finite and positive.
    pub fn from_nominal_wavelength(wavelength_m: f64) -> Option<Band> {
        if !(wavelength_m.is_finite() && wavelength_m > 0.0) {
            return None;
        }
        let x = -10.0 * wavelength_m.log10();
        let k = x.round();
        if (x - k).abs() <= LABEL_TOLERANCE_BANDS && k.abs() < f64::from(i32::MAX) {
            Some(Band { index: k as i32 })
        } else {
            None
        }
    }

    /// The band whose edges contain a wavenumber in cycles/m (a wavenumber exactly on an edge
    /// belongs to the band above it). `None` if the wavenumber is not finite and positive.
    pub fn containing_wavenumber(wavenumber_cpm: f64) -> Option<Band> {
        if !(wavenumber_cpm.is_finite() && wavenumber_cpm > 0.0) {
            return None;
        }
        let k = (10.0 * wavenumber_cpm.log10() + 0.5).floor();
        if k.abs() >= f64::from(i32::MAX) {
            return None;
        }
        let mut band = Band { index: k as i32 };
        // The logarithm can land a rounding error on the wrong side of an edge.
        if wavenumber_cpm < band.lower_wavenumber() {
            band.index -= 1;
        } else if wavenumber_cpm >= band.upper_wavenumber() {
            band.index += 1;
        }
        Some(band)
    }

    /// The band whose edges contain a wavelength in m. `None` if not finite and positive.
    pub fn containing_wavelength_m(wavelength_m: f64) -> Option<Band> {
        if !(wavelength_m.is_finite() && wavelength_m > 0.0) {
            return None;
        }
        Band::containing_wavenumber(1.0 / wavelength_m)
    }
}

impl std::fmt::Display for Band {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} m", self.nominal_wavelength_m())
    }
}

/// `10^(half_steps / 20)`: band edges are odd multiples of half a band.
fn edge_wavenumber(half_steps: i64) -> f64 {
    10f64.powf(half_steps as f64 * HALF_BAND_DECADES)
}

fn pow10_exact(e: u32) -> f64 {
    // Powers of ten up to 10^22 are exact doubles; band labels need far fewer.
    10f64.powi(e as i32)
}

/// All bands from the one nearest `longest_nominal_m` down to the one nearest
/// `shortest_nominal_m`, ordered from long to short wavelength (increasing index).
///
/// Each end is snapped to the band whose centre is nearest in log wavelength, so labels such
/// as 0.63 or 0.00315 select their bands. Returns an empty list when either wavelength is not
/// finite and positive, or when the shortest is longer than the longest.
pub fn bands_from_to(longest_nominal_m: f64, shortest_nominal_m: f64) -> Vec<Band> {
    let (Some(long), Some(short)) = (
        nearest_band(longest_nominal_m),
        nearest_band(shortest_nominal_m),
    ) else {
        return Vec::new();
    };
    band_range(long, short)
}

/// All bands from `longest` to `shortest` inclusive, long to short wavelength; empty if
/// `shortest` has a longer wavelength than `longest`.
pub fn band_range(longest: Band, shortest: Band) -> Vec<Band> {
    (longest.index..=shortest.index).map(Band::new).collect()
}

fn nearest_band(wavelength_m: f64) -> Option<Band> {
    if !(wavelength_m.is_finite() && wavelength_m > 0.0) {
        return None;
    }
    let k = (-10.0 * wavelength_m.log10()).round();
    (k.abs() < f64::from(i32::MAX)).then(|| Band::new(k as i32))
}

/// Relative slack when comparing a band centre with a quarter of the segment length: larger
/// than the 0.7 % by which R10 labels differ from exact centres, far below the 26 % between
/// neighbouring bands.
const QUARTER_LENGTH_SLACK: f64 = 0.01;

/// The bands a record (or Welch segment) of `segment_length_m` resolves, when its samples
/// allow wavelengths down to `shortest_resolvable_wavelength_m`, long to short wavelength.
///
/// - Longest band: EN 15610:2009 7.5 lets a record of length L report wavelengths up to L/4.
///   This returns the longest band whose exact centre wavelength does not exceed L/4 by more
///   than 1 % (the slack absorbs label rounding, so L = 2.52 m gives the 0.63 m band although
///   its exact centre is 0.631 m). L = 4 m gives the 1 m band, L = 8 m the 2 m band.
/// - Shortest band: the shortest whose short-wavelength edge is at least
///   `shortest_resolvable_wavelength_m` (callers pass 4 samples times v/fs: at 20 m/s and
///   25.6 kHz that is 3.125 mm and the 4 mm band is the last, the documented band range).
///
/// Returns an empty list when nothing is resolvable or an input is not finite and positive.
pub fn resolved_bands(segment_length_m: f64, shortest_resolvable_wavelength_m: f64) -> Vec<Band> {
    let (l, lmin) = (segment_length_m, shortest_resolvable_wavelength_m);
    if !(l.is_finite() && l > 0.0 && lmin.is_finite() && lmin > 0.0) {
        return Vec::new();
    }
    let quarter = 0.25 * l * (1.0 + QUARTER_LENGTH_SLACK);
    // Centre wavelength 10^(-k/10) <= quarter  <=>  k >= -10 lg(quarter).
    let mut k_long = (-10.0 * quarter.log10()).ceil() as i64;
    while Band::new((k_long - 1) as i32).centre_wavelength_m() <= quarter {
        k_long -= 1;
    }
    while Band::new(k_long as i32).centre_wavelength_m() > quarter {
        k_long += 1;
    }
    // Short edge 10^(-(k + 1/2)/10) >= lmin  <=>  k <= -10 lg(lmin) - 1/2.
    let mut k_short = (-10.0 * lmin.log10() - 0.5).floor() as i64;
    while Band::new((k_short + 1) as i32).short_edge_wavelength_m() >= lmin {
        k_short += 1;
    }
    while Band::new(k_short as i32).short_edge_wavelength_m() < lmin {
        k_short -= 1;
    }
    (k_long..=k_short).map(|k| Band::new(k as i32)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Nominal labels of domain.md 2.1 (k = -3 ... 31), re-typed.
    const NOMINAL: [f64; 35] = [
        2.0, 1.6, 1.25, 1.0, 0.8, 0.63, 0.5, 0.4, 0.315, 0.25, 0.2, 0.16, 0.125, 0.1, 0.08, 0.063,
        0.05, 0.04, 0.0315, 0.025, 0.02, 0.016, 0.0125, 0.01, 0.008, 0.0063, 0.005, 0.004, 0.00315,
        0.0025, 0.002, 0.0016, 0.00125, 0.001, 0.0008,
    ];

    #[test]
    fn nominal_labels_are_the_printed_decimals() {
        for (i, &label) in NOMINAL.iter().enumerate() {
            let band = Band::new(i as i32 - 3);
            // The label must be the double nearest the decimal, so that it prints as typed:
            // zero tolerance.
            assert_eq!(
                band.nominal_wavelength_m().to_bits(),
                label.to_bits(),
                "k = {}",
                band.index
            );
            assert_eq!(
                format!("{}", band.nominal_wavelength_m()),
                format!("{label}")
            );
        }
        // Beyond the table: the next decades repeat the R10 series.
        assert_eq!(
            Band::new(32).nominal_wavelength_m().to_bits(),
            0.00063f64.to_bits()
        );
        assert_eq!(
            Band::new(-10).nominal_wavelength_m().to_bits(),
            10.0f64.to_bits()
        );
        assert_eq!(
            Band::new(-13).nominal_wavelength_m().to_bits(),
            20.0f64.to_bits()
        );
    }

    #[test]
    fn exact_centres_and_edges_match_domain_table() {
        // (k, exact centre, long edge, short edge) in m, as printed to 5 significant digits.
        let rows = [
            (-3, 1.9953, 2.2387, 1.7783),
            (0, 1.0, 1.122, 0.89125),
            (4, 0.39811, 0.44668, 0.35481),
            (12, 0.063096, 0.070795, 0.056234),
            (25, 0.0031623, 0.0035481, 0.0028184),
            (31, 0.00079433, 0.00089125, 0.00070795),
        ];
        for (k, c, long, short) in rows {
            let b = Band::new(k);
            // Printed to 5 significant digits: relative rounding error below 1e-4.
            assert_relative_eq!(b.centre_wavelength_m(), c, max_relative = 1e-4);
            assert_relative_eq!(b.long_edge_wavelength_m(), long, max_relative = 1e-4);
            assert_relative_eq!(b.short_edge_wavelength_m(), short, max_relative = 1e-4);
            // Wavelengths and wavenumbers are reciprocal to rounding.
            assert_relative_eq!(
                b.centre_wavelength_m() * b.centre_wavenumber(),
                1.0,
                epsilon = 1e-15
            );
            assert_relative_eq!(
                b.long_edge_wavelength_m() * b.lower_wavenumber(),
                1.0,
                epsilon = 1e-15
            );
        }
        // f at 20 m/s for the 1 m band: 20 Hz exactly up to rounding.
        assert_relative_eq!(
            Band::new(0).centre_frequency_hz(20.0),
            20.0,
            epsilon = 1e-13
        );
    }

    #[test]
    fn base_ten_relative_bandwidth_is_0_230768() {
        let closed_form = 10f64.powf(0.05) - 10f64.powf(-0.05);
        for k in -40..=40 {
            let b = Band::new(k);
            // Rounding in three powf calls: 1e-13 relative.
            assert_relative_eq!(
                b.bandwidth() / b.centre_wavenumber(),
                closed_form,
                max_relative = 1e-13
            );
            // The printed six digits: 0.230768 +- 5e-7.
            assert!((b.bandwidth() / b.centre_wavenumber() - 0.230768).abs() < 5e-7);
        }
        // The base-2 value 0.231563 is a different grid; make sure we are not on it.
        assert!((closed_form - 0.231563).abs() > 7e-4);
    }

    #[test]
    fn band_edges_are_continuous() {
        for k in -40..=40 {
            let (a, b) = (Band::new(k), Band::new(k + 1));
            // Both edges come from the same exponent: bit-identical.
            assert_eq!(
                a.upper_wavenumber().to_bits(),
                b.lower_wavenumber().to_bits()
            );
            assert_eq!(
                a.short_edge_wavelength_m().to_bits(),
                b.long_edge_wavelength_m().to_bits()
            );
            assert!(a.lower_wavenumber() < a.centre_wavenumber());
            assert!(a.centre_wavenumber() < a.upper_wavenumber());
        }
    }

    #[test]
    fn labels_are_recognised_with_rounding() {
        let cases = [
            (0.0063, 22),
            (0.0063096, 22),
            (0.006, 22),
            (0.003, 25),
            (0.00315, 25),
            (0.032, 15),
            (0.013, 19),
            (0.120, 9),
            (0.012, 19),
            (0.0032, 25),
            (0.0012, 29),
            (1.0, 0),
            (2.0, -3),
            (0.63, 2),
        ];
        for (w, k) in cases {
            assert_eq!(Band::from_nominal_wavelength(w), Some(Band::new(k)), "{w}");
        }
        // Half-way between the 6.3 mm and 5 mm bands matches neither.
        assert_eq!(Band::from_nominal_wavelength(0.0056), None);
        assert_eq!(Band::from_nominal_wavelength(0.0), None);
        assert_eq!(Band::from_nominal_wavelength(-0.1), None);
        assert_eq!(Band::from_nominal_wavelength(f64::NAN), None);
        for k in -20..40 {
            let b = Band::new(k);
            assert_eq!(
                Band::from_nominal_wavelength(b.nominal_wavelength_m()),
                Some(b)
            );
            assert_eq!(
                Band::from_nominal_wavelength(b.centre_wavelength_m()),
                Some(b)
            );
        }
    }

    #[test]
    fn containing_band_respects_edges() {
        for k in -10..35 {
            let b = Band::new(k);
            assert_eq!(Band::containing_wavenumber(b.centre_wavenumber()), Some(b));
            assert_eq!(Band::containing_wavenumber(b.lower_wavenumber()), Some(b));
            assert_eq!(
                Band::containing_wavenumber(b.upper_wavenumber()),
                Some(Band::new(k + 1))
            );
            assert_eq!(
                Band::containing_wavelength_m(b.centre_wavelength_m()),
                Some(b)
            );
        }
        assert_eq!(Band::containing_wavenumber(0.0), None);
    }

    #[test]
    fn bands_from_to_runs_long_to_short() {
        let bands = bands_from_to(1.0, 0.00315);
        assert_eq!(bands.len(), 26);
        assert_eq!(bands[0], Band::new(0));
        assert_eq!(bands[25], Band::new(25));
        assert!(bands.windows(2).all(|w| w[1].index == w[0].index + 1));
        assert_eq!(bands_from_to(2.0, 0.001).len(), 34);
        assert!(bands_from_to(0.001, 1.0).is_empty());
        assert!(bands_from_to(f64::NAN, 1.0).is_empty());
        assert_eq!(bands_from_to(0.4, 0.4), vec![Band::new(4)]);
    }

    #[test]
    fn resolved_bands_follow_quarter_length_and_sample_rules() {
        // the documented range: 4 m segments at 20 m/s and 25.6 kHz give 1 m down to 4 mm.
        let b = resolved_bands(4.0, 4.0 * 20.0 / 25600.0);
        assert_eq!(b.first(), Some(&Band::new(0)));
        assert_eq!(b.last(), Some(&Band::new(24)));
        assert_eq!(b.last().map(|b| b.nominal_wavelength_m()), Some(0.004));
        // 8 m segments resolve the 2 m band (exact centre 1.995 m <= 2 m).
        assert_eq!(resolved_bands(8.0, 0.003)[0], Band::new(-3));
        // L/4 = 0.63 m is the 0.63 m band despite its exact centre of 0.631 m.
        assert_eq!(resolved_bands(2.52, 0.003)[0], Band::new(2));
        // L/4 = 0.9 m: the 1 m band is too long, 0.8 m is the longest.
        assert_eq!(resolved_bands(3.6, 0.003)[0], Band::new(1));
        // A short edge exactly at the limit is accepted.
        let edge = Band::new(20).short_edge_wavelength_m();
        assert_eq!(resolved_bands(4.0, edge).last(), Some(&Band::new(20)));
        assert_eq!(
            resolved_bands(4.0, edge * (1.0 + 1e-12)).last(),
            Some(&Band::new(19))
        );
        assert!(resolved_bands(0.01, 0.01).is_empty());
        assert!(resolved_bands(-4.0, 0.003).is_empty());
    }
}
