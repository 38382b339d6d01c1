//! Direct roughness measurements (trolley, laser, CAT): a CSV with `position_m` and one
//! or several roughness columns, one per measurement line across the railhead.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::error::{IoError, Origin};
use crate::recording::{line_error, non_finite, number, read_header};
use crate::text::{is_skipped, Fields, LineReader};

/// Relative tolerance on the position step: each step must lie within 1 % of the mean step
/// (positions written with a few decimals round by far less; a missing sample is a 100 %
/// step).
pub const MEASUREMENT_STEP_TOLERANCE: f64 = 0.01;

/// A direct roughness measurement on uniformly spaced positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Position of the first sample, m.
    pub first_position_m: f64,
    /// Sample spacing (mean position step), m.
    pub dx_m: f64,
    /// The measurement lines in column order: (column name, roughness in m).
    pub lines: Vec<(String, Vec<f64>)>,
}

impl Measurement {
    /// Samples per line.
    pub fn len(&self) -> usize {
        self.lines.first().map_or(0, |l| l.1.len())
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Why a measurement file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MeasurementError {
    /// Reading, a malformed number, a short row and the like.
    #[error(transparent)]
    Io(#[from] IoError),

    /// No `position_m` column.
    #[error("{origin}no `position_m` column (found: {}); a measurement needs position_m (m) and roughness_m (m) or roughness_um (um)", .found.join(", "))]
    NoPosition { origin: Origin, found: Vec<String> },

    /// No roughness column.
    #[error("{origin}no roughness column (found: {}); expected roughness_m (m) or roughness_um (um), or one column per measurement line named roughness_m_<line> or roughness_um_<line>", .found.join(", "))]
    NoRoughness { origin: Origin, found: Vec<String> },

    /// A column name given twice.
    #[error("{origin}column `{column}` appears more than once")]
    DuplicateColumn { origin: Origin, column: String },

    /// A position step off the uniform spacing.
    #[error("{origin}line {line}: position step {step_m} m differs from the median step {median_m} m by more than 1 %; a measurement must be uniformly sampled (no gaps: edit joints and defects out by splitting the file, or resample it)")]
    NonUniform {
        origin: Origin,
        line: u64,
        step_m: f64,
        median_m: f64,
    },
}

/// Roughness column naming: `roughness_m`, `roughness_um`, or with a line suffix
/// `roughness_m_<line>`, `roughness_um_<line>`. Returns the scale to metres.
fn roughness_scale(name: &str) -> Option<f64> {
    let unit = |rest: &str| rest.is_empty() || (rest.starts_with('_') && rest.len() > 1);
    if let Some(rest) = name.strip_prefix("roughness_um") {
        return unit(rest).then_some(1e-6);
    }
    if let Some(rest) = name.strip_prefix("roughness_m") {
        return unit(rest).then_some(1.0);
    }
    None
}

/// Reads a measurement file (see [`read_measurement_from_reader`]).
///
/// # Errors
/// [`MeasurementError`], naming the file and line.
pub fn read_measurement(path: &Path) -> Result<Measurement, MeasurementError> {
    let file = File::open(path).map_err(|source| IoError::Read {
        origin: Origin::file(path),
        source,
    })?;
    read_measurement_with(file, Origin::file(path))
}

/// Reads a measurement: a header line, then rows with `position_m` (m, strictly
/// increasing, uniformly spaced within 1 %) and one or more roughness columns
/// (`roughness_m` in m, `roughness_um` in um, or `roughness_m_<line>` / `roughness_um_<line>`
/// for several lines across the railhead). Other columns are ignored; blank lines and lines
/// starting with `#` are skipped. Every value must be finite; at least 3 rows.
///
/// # Errors
/// [`MeasurementError`], naming the line.
pub fn read_measurement_from_reader<R: Read>(reader: R) -> Result<Measurement, MeasurementError> {
    read_measurement_with(reader, Origin::default())
}

fn read_measurement_with<R: Read>(
    reader: R,
    origin: Origin,
) -> Result<Measurement, MeasurementError> {
    let mut lines = LineReader::new(reader);
    let header = read_header(&mut lines, &origin)?;
    for (i, name) in header.iter().enumerate() {
        if header[..i].contains(name) {
            return Err(MeasurementError::DuplicateColumn {
                origin,
                column: name.clone(),
            });
        }
    }
    let Some(xi) = header.iter().position(|n| n == "position_m") else {
        return Err(MeasurementError::NoPosition {
            origin,
            found: header,
        });
    };
    let columns: Vec<(usize, f64)> = header
        .iter()
        .enumerate()
        .filter_map(|(i, n)| roughness_scale(n).map(|s| (i, s)))
        .collect();
    if columns.is_empty() {
        return Err(MeasurementError::NoRoughness {
            origin,
            found: header,
        });
    }
    let needed = 1 + columns.iter().map(|c| c.0).max().unwrap_or(0).max(xi);
    let mut xs: Vec<f64> = Vec::new();
    let mut row_lines: Vec<u64> = Vec::new();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
    loop {
        let (line, text) = match lines.next_line() {
            Ok(Some(l)) => l,
            Ok(None) => break,
            Err(e) => return Err(line_error(e, &origin).into()),
        };
        if is_skipped(text) {
            continue;
        }
        let fields: Vec<&[u8]> = Fields::new(text).take(needed).collect();
        let get = |i: usize| -> Result<f64, IoError> {
            // The column names are only known at run time; errors name them by their role.
            let column: &'static str = if i == xi { "position_m" } else { "roughness" };
            let bytes = fields.get(i).ok_or_else(|| IoError::ShortRow {
                origin: origin.clone(),
                line,
                column: column.to_string(),
                fields: Fields::new(text).count(),
            })?;
            let (v, _) = number(bytes, column, line, &origin)?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(non_finite(&origin, line, column, v))
            }
        };
        let x = get(xi)?;
        if let Some(&prev) = xs.last() {
            if x <= prev {
                return Err(IoError::PositionNotIncreasing {
                    origin,
                    line,
                    previous_m: prev,
                    position_m: x,
                }
                .into());
            }
        }
        xs.push(x);
        row_lines.push(line);
        for (k, &(i, scale)) in columns.iter().enumerate() {
            values[k].push(get(i)? * scale);
        }
    }
    if xs.len() < 3 {
        return Err(IoError::TooFewRows {
            origin,
            rows: xs.len(),
            needed: 3,
        }
        .into());
    }
    let n = xs.len();
    // Steps are checked against the median step, so that one gap is reported where it is
    // rather than shifting the mean of all steps; the spacing used is the mean step.
    let mut steps: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median_m = steps[steps.len() / 2];
    for (k, w) in xs.windows(2).enumerate() {
        let step_m = w[1] - w[0];
        if (step_m - median_m).abs() > MEASUREMENT_STEP_TOLERANCE * median_m {
            return Err(MeasurementError::NonUniform {
                origin,
                line: row_lines[k + 1],
                step_m,
                median_m,
            });
        }
    }
    let mean_m = (xs[n - 1] - xs[0]) / (n - 1) as f64;
    Ok(Measurement {
        first_position_m: xs[0],
        dx_m: mean_m,
        lines: columns
            .iter()
            .zip(values)
            .map(|(&(i, _), v)| (header[i].clone(), v))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Measurement, MeasurementError> {
        read_measurement_from_reader(text.as_bytes())
    }

    #[test]
    fn reads_lines_in_either_unit() {
        let m = read("position_m,roughness_um_a,x,roughness_m_b\n0,1,9,2e-6\n0.001,2,9,3e-6\n0.002,3,9,4e-6\n")
            .unwrap();
        assert_eq!(m.len(), 3);
        assert!((m.dx_m - 0.001).abs() < 1e-15);
        assert_eq!(m.lines[0].0, "roughness_um_a");
        assert!((m.lines[0].1[2] - 3e-6).abs() < 1e-18);
        assert!((m.lines[1].1[0] - 2e-6).abs() < 1e-18);
    }

    #[test]
    fn bad_files_give_errors_naming_the_problem() {
        let e = read("x,roughness_m\n0,1\n1,1\n2,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("position_m"), "{e}");
        let e = read("position_m,roughness\n0,1\n1,1\n2,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no roughness column"), "{e}");
        let e = read("position_m,roughness_m\n0,1\n0.001,1\n0.003,1\n0.004,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4") && e.contains("uniformly"), "{e}");
        let e = read("position_m,roughness_m\n0,1\n0.001,abc\n0.002,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3"), "{e}");
        let e = read("position_m,roughness_m\n0,1\n0.001,nan\n0.002,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("finite"), "{e}");
        let e = read("position_m,roughness_m\n0,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 3"), "{e}");
        let e = read("position_m,roughness_m,roughness_m\n0,1,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than once"), "{e}");
        assert!(read("").is_err());
        assert!(read("position_m,roughness_mm\n0,1\n1,1\n2,1\n").is_err());
    }
}
