//! Writers for recordings, and the roughness profile CSV (`position_m,roughness_m`).

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use crate::error::{IoError, Origin};
use crate::recording::{find_column, line_error, missing, non_finite, number, read_header};
use crate::text::{is_skipped, Fields, LineReader};

/// Column names of a roughness profile.
pub mod profile_columns {
    /// Position along the track, m.
    pub const POSITION: &str = "position_m";
    /// Roughness (surface height), m.
    pub const ROUGHNESS: &str = "roughness_m";
}

fn create(path: &Path) -> Result<BufWriter<File>, IoError> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|source| IoError::Write {
            origin: Origin::file(path),
            source,
        })
}

fn check_lengths(what: &'static str, lengths: &[usize]) -> Result<(), IoError> {
    if lengths.windows(2).any(|w| w[0] != w[1]) {
        return Err(IoError::LengthMismatch {
            what,
            lengths: lengths.to_vec(),
        });
    }
    Ok(())
}

/// Writes a recording file with the header `time_s,position_m,accel_mps2`.
///
/// Times in s, positions in m, accelerations in m/s^2. Numbers are written with Rust's
/// shortest round-trip formatting, so [`crate::read_recording`] reads back the same bits.
pub fn write_recording_csv(
    path: &Path,
    time_s: &[f64],
    position_m: &[f64],
    accel_mps2: &[f64],
) -> Result<(), IoError> {
    check_lengths(
        "a recording",
        &[time_s.len(), position_m.len(), accel_mps2.len()],
    )?;
    let mut w = create(path)?;
    write_recording(&mut w, time_s, position_m, accel_mps2)
        .and_then(|()| w.flush())
        .map_err(|source| IoError::Write {
            origin: Origin::file(path),
            source,
        })
}

/// Writes recording CSV to any byte sink (see [`write_recording_csv`]).
///
/// # Errors
/// An I/O error of the sink, or `InvalidInput` when the columns differ in length.
pub fn write_recording<W: Write>(
    w: &mut W,
    time_s: &[f64],
    position_m: &[f64],
    accel_mps2: &[f64],
) -> std::io::Result<()> {
    if time_s.len() != position_m.len() || time_s.len() != accel_mps2.len() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "time, position and acceleration columns differ in length",
        ));
    }
    writeln!(w, "time_s,position_m,accel_mps2")?;
    for ((t, x), a) in time_s.iter().zip(position_m).zip(accel_mps2) {
        writeln!(w, "{t},{x},{a}")?;
    }
    Ok(())
}

/// Writes a roughness profile with the header `position_m,roughness_m` (both in m), in
/// shortest round-trip formatting.
pub fn write_profile_csv(
    path: &Path,
    position_m: &[f64],
    roughness_m: &[f64],
) -> Result<(), IoError> {
    check_lengths(
        "a roughness profile",
        &[position_m.len(), roughness_m.len()],
    )?;
    let mut w = create(path)?;
    write_profile_to(&mut w, position_m, roughness_m)
        .and_then(|()| w.flush())
        .map_err(|source| IoError::Write {
            origin: Origin::file(path),
            source,
        })
}

/// Writes roughness profile CSV to any byte sink (see [`write_profile_csv`]).
///
/// # Errors
/// An I/O error of the sink, or `InvalidInput` when the columns differ in length.
pub fn write_profile_to<W: Write>(
    w: &mut W,
    position_m: &[f64],
    roughness_m: &[f64],
) -> std::io::Result<()> {
    if position_m.len() != roughness_m.len() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "position and roughness columns differ in length",
        ));
    }
    writeln!(w, "position_m,roughness_m")?;
    for (x, r) in position_m.iter().zip(roughness_m) {
        writeln!(w, "{x},{r}")?;
    }
    Ok(())
}

/// Reads a roughness profile file: positions (m) and roughness (m).
///
/// Columns `position_m` and `roughness_m` are found by name, other columns ignored. Every
/// value must be finite, positions strictly increasing (a profile is a function of
/// position), and there must be at least 2 rows. Errors name the file and line.
pub fn read_profile_csv(path: &Path) -> Result<(Vec<f64>, Vec<f64>), IoError> {
    let file = File::open(path).map_err(|source| IoError::Read {
        origin: Origin::file(path),
        source,
    })?;
    read_profile(file, Origin::file(path))
}

/// Reads a roughness profile from any byte source (see [`read_profile_csv`]).
pub fn read_profile_from_reader<R: Read>(reader: R) -> Result<(Vec<f64>, Vec<f64>), IoError> {
    read_profile(reader, Origin::default())
}

fn read_profile<R: Read>(reader: R, origin: Origin) -> Result<(Vec<f64>, Vec<f64>), IoError> {
    use profile_columns::{POSITION, ROUGHNESS};
    let mut lines = LineReader::new(reader);
    let header = read_header(&mut lines, &origin)?;
    let xi = find_column(&header, POSITION, &origin)?
        .ok_or_else(|| missing(POSITION, &header, &origin))?;
    let ri = find_column(&header, ROUGHNESS, &origin)?
        .ok_or_else(|| missing(ROUGHNESS, &header, &origin))?;
    let needed = 1 + xi.max(ri);
    let mut xs = Vec::new();
    let mut rs = Vec::new();
    loop {
        let (line, text) = match lines.next_line() {
            Ok(Some(l)) => l,
            Ok(None) => break,
            Err(e) => return Err(line_error(e, &origin)),
        };
        if is_skipped(text) {
            continue;
        }
        let (mut x_field, mut r_field) = (None, None);
        for (k, field) in Fields::new(text).enumerate().take(needed) {
            if k == xi {
                x_field = Some(field);
            } else if k == ri {
                r_field = Some(field);
            }
        }
        let get = |field: Option<&[u8]>, column: &'static str| -> Result<f64, IoError> {
            let bytes = field.ok_or_else(|| IoError::ShortRow {
                origin: origin.clone(),
                line,
                column: column.to_string(),
                fields: Fields::new(text).count(),
            })?;
            let (value, _) = number(bytes, column, line, &origin)?;
            if value.is_finite() {
                Ok(value)
            } else {
                Err(non_finite(&origin, line, column, value))
            }
        };
        let x = get(x_field, POSITION)?;
        let r = get(r_field, ROUGHNESS)?;
        if let Some(&prev) = xs.last() {
            if x <= prev {
                return Err(IoError::PositionNotIncreasing {
                    origin,
                    line,
                    previous_m: prev,
                    position_m: x,
                });
            }
        }
        xs.push(x);
        rs.push(r);
    }
    if xs.len() < 2 {
        return Err(IoError::TooFewRows {
            origin,
            rows: xs.len(),
            needed: 2,
        });
    }
    Ok((xs, rs))
}
