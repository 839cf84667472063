//! Per-support base friction coefficients for the face scene.
//!
//! The reference scene ships one file per face length, `friction_N{N}.txt`: line `i` is the
//! Coulomb coefficient µ_i of base `i` against the floor, a seeded uniform draw in
//! [[`FRICTION_MIN`], [`FRICTION_MAX`]]. When no file exists for a length the same kind of draw
//! is made here from a fixed seed, so every run of one configuration sees the same face.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};

use super::BenchError;

/// Lower bound of the seeded friction draw.
pub const FRICTION_MIN: f64 = 0.2;
/// Upper bound of the seeded friction draw.
pub const FRICTION_MAX: f64 = 0.4;

/// Where the base friction coefficients of a run came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionSource {
    /// Read from this file, one coefficient a line.
    File(PathBuf),
    /// Drawn uniformly in [`FRICTION_MIN`, `FRICTION_MAX`] from this seed (no file for N).
    Seeded(u64),
}

/// The base friction coefficients for a face of `supports` units.
///
/// Reads `dir/friction_N{supports}.txt` when it exists; otherwise draws `supports` values
/// uniformly in [`FRICTION_MIN`, `FRICTION_MAX`] from `seed` (StdRng). A missing `dir`, an
/// unreadable file, a line that is not a finite coefficient in [0, 2], or a wrong count are
/// errors naming the file (and line).
pub fn load_or_draw_friction(
    dir: &Path,
    supports: usize,
    seed: u64,
) -> Result<(Vec<f64>, FrictionSource), BenchError> {
    if !dir.is_dir() {
        return Err(BenchError::FrictionDirMissing {
            dir: dir.to_path_buf(),
        });
    }
    let path = dir.join(format!("friction_N{supports}.txt"));
    if !path.exists() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let values = (0..supports)
            .map(|_| rng.random_range(FRICTION_MIN..=FRICTION_MAX))
            .collect();
        return Ok((values, FrictionSource::Seeded(seed)));
    }
    let text = std::fs::read_to_string(&path).map_err(|source| BenchError::FrictionRead {
        path: path.clone(),
        source,
    })?;
    let values = parse_friction(&path, &text)?;
    if values.len() != supports {
        return Err(BenchError::FrictionCount {
            path,
            found: values.len(),
            expected: supports,
        });
    }
    Ok((values, FrictionSource::File(path)))
}

/// Parses one coefficient per line; blank lines are allowed only at the end of the file.
fn parse_friction(path: &Path, text: &str) -> Result<Vec<f64>, BenchError> {
    let malformed = |line: usize, reason: String| BenchError::FrictionMalformed {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let lines: Vec<&str> = text.lines().collect();
    let used = lines
        .iter()
        .rposition(|l| !l.trim().is_empty())
        .map_or(0, |last| last + 1);
    lines[..used]
        .iter()
        .enumerate()
        .map(|(index, raw)| {
            let line = index + 1;
            let field = raw.trim();
            if field.is_empty() {
                return Err(malformed(line, "empty line".to_owned()));
            }
            let mu: f64 = field
                .parse()
                .map_err(|e| malformed(line, format!("`{field}` is not a number ({e})")))?;
            if !mu.is_finite() || !(0.0..=2.0).contains(&mu) {
                return Err(malformed(
                    line,
                    format!("friction coefficient {mu} outside [0, 2]"),
                ));
            }
            Ok(mu)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_line_is_named() {
        let err = parse_friction(Path::new("f.txt"), "0.3\nabc\n").unwrap_err();
        assert!(err.to_string().starts_with("f.txt:2:"), "{err}");
    }

    #[test]
    fn trailing_blank_lines_are_fine() {
        let v = parse_friction(Path::new("f.txt"), "0.3\n0.25\n\n").unwrap();
        assert_eq!(v, vec![0.3, 0.25]);
    }
}
