//! User overrides of reflection coefficients: a constant, or a measured or computed table.
//!
//! Table file format: CSV with the header `frequency_hz,magnitude,phase_rad`, rows in
//! increasing frequency, `#` comments allowed. Between rows the magnitude and the phase are
//! interpolated linearly; outside the table the end rows hold.

use crate::error::ConfigError;
use rustfft::num_complex::Complex64;
use std::sync::Arc;

/// A user override of a reflection coefficient.
#[derive(Debug, Clone, PartialEq)]
pub enum Reflection {
    /// Frequency independent, in [−1, 1].
    Constant(f64),
    /// From a table file.
    Table(Arc<ReflectionTable>),
}

impl Reflection {
    /// R at `frequency_hz`.
    pub fn eval(&self, frequency_hz: f64) -> Complex64 {
        match self {
            Reflection::Constant(r) => Complex64::new(*r, 0.0),
            Reflection::Table(t) => t.eval(frequency_hz),
        }
    }
}

/// A reflection coefficient R(f) given at a list of frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct ReflectionTable {
    /// Where the table was read from (for messages).
    pub source: String,
    frequency_hz: Vec<f64>,
    magnitude: Vec<f64>,
    phase_rad: Vec<f64>,
}

impl ReflectionTable {
    /// Parses the CSV text; `source` names the file in errors, `table`/`field` the layout entry.
    pub fn parse(text: &str, source: &str, table: &str, field: &str) -> Result<Self, ConfigError> {
        let err = |m: String| ConfigError::new(source, table, field, m);
        let mut rows = Vec::new();
        let mut header_seen = false;
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if !header_seen {
                if line.replace(' ', "") != "frequency_hz,magnitude,phase_rad" {
                    return Err(err(format!("line {}: expected the header `frequency_hz,magnitude,phase_rad`, got `{line}`", n + 1)));
                }
                header_seen = true;
                continue;
            }
            let cols: Vec<&str> = line.split(',').map(str::trim).collect();
            let parsed: Option<Vec<f64>> = cols.iter().map(|c| c.parse::<f64>().ok()).collect();
            match parsed {
                Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => rows.push((v[0], v[1], v[2])),
                _ => {
                    return Err(err(format!("line {}: expected three finite numbers, got `{line}`", n + 1)));
                }
            }
        }
        if rows.is_empty() {
            return Err(err("the table has no rows".into()));
        }
        for w in rows.windows(2) {
            if w[1].0 <= w[0].0 {
                return Err(err(format!("frequencies must increase, but {} follows {}", w[1].0, w[0].0)));
            }
        }
        if let Some(r) = rows.iter().find(|r| !(0.0..=1.0).contains(&r.1)) {
            return Err(err(format!("magnitude must lie in [0, 1], got {} at {} Hz", r.1, r.0)));
        }
        Ok(Self {
            source: source.to_string(),
            frequency_hz: rows.iter().map(|r| r.0).collect(),
            magnitude: rows.iter().map(|r| r.1).collect(),
            phase_rad: rows.iter().map(|r| r.2).collect(),
        })
    }

    /// R at `frequency_hz`.
    pub fn eval(&self, frequency_hz: f64) -> Complex64 {
        let f = &self.frequency_hz;
        let idx = f.partition_point(|&x| x <= frequency_hz);
        let (m, p) = if idx == 0 {
            (self.magnitude[0], self.phase_rad[0])
        } else if idx == f.len() {
            (self.magnitude[f.len() - 1], self.phase_rad[f.len() - 1])
        } else {
            let t = (frequency_hz - f[idx - 1]) / (f[idx] - f[idx - 1]);
            (
                self.magnitude[idx - 1] + t * (self.magnitude[idx] - self.magnitude[idx - 1]),
                self.phase_rad[idx - 1] + t * (self.phase_rad[idx] - self.phase_rad[idx - 1]),
            )
        };
        Complex64::from_polar(m, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds_ends() {
        let t =
            ReflectionTable::parse("# demo\nfrequency_hz,magnitude,phase_rad\n100,1.0,0\n200,0.5,1.0\n", "t.csv", "nodes", "reflection")
                .unwrap();
        assert!((t.eval(150.0) - Complex64::from_polar(0.75, 0.5)).norm() < 1e-12);
        assert!((t.eval(10.0) - Complex64::new(1.0, 0.0)).norm() < 1e-12);
        assert!((t.eval(1e4) - Complex64::from_polar(0.5, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn rejects_bad_tables_with_the_line() {
        let e = ReflectionTable::parse("frequency_hz,magnitude,phase_rad\n100,1.5,0\n", "t.csv", "nodes", "reflection").unwrap_err();
        assert!(e.to_string().contains("[0, 1]"), "{e}");
        let e = ReflectionTable::parse("f,m\n", "t.csv", "nodes", "reflection").unwrap_err();
        assert!(e.to_string().contains("header"), "{e}");
        let e = ReflectionTable::parse("frequency_hz,magnitude,phase_rad\n200,1,0\n100,1,0\n", "t.csv", "nodes", "reflection").unwrap_err();
        assert!(e.to_string().contains("increase"), "{e}");
    }
}
