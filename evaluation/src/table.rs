//! CSV tables of results and the statistics their summaries take.
//!
//! Tables are written and read with the `csv` crate (BurntSushi's: RFC 4180 quoting, serde
//! rows), because error messages and file paths in a row may hold commas and quotes. Floats are
//! written in their shortest round-trip form, so a table read back gives the very numbers that
//! were written: summaries are always computed from the parsed table, which makes a merged run's
//! summary identical to an unsharded one's.

use serde::Serialize;
use serde::de::DeserializeOwned;

/// The CSV text of `rows`, with a header row from the field names.
pub fn to_csv<T: Serialize>(rows: &[T]) -> Result<String, String> {
    let mut w = csv::WriterBuilder::new().has_headers(true).from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| format!("cannot write a CSV row: {e}"))?;
    }
    let bytes = w.into_inner().map_err(|e| format!("cannot write CSV: {e}"))?;
    String::from_utf8(bytes).map_err(|e| format!("CSV is not UTF-8: {e}"))
}

/// The header line `to_csv` writes for rows of type `T` (for a table with no rows).
pub fn header_of<T: Serialize>(sample: &T) -> Result<String, String> {
    let text = to_csv(std::slice::from_ref(sample))?;
    Ok(text.lines().next().unwrap_or_default().to_string() + "\n")
}

/// Rows parsed from CSV text; `name` (a file) is named in errors.
pub fn from_csv<T: DeserializeOwned>(text: &str, name: &str) -> Result<Vec<T>, String> {
    let mut r = csv::ReaderBuilder::new().has_headers(true).from_reader(text.as_bytes());
    r.deserialize().enumerate().map(|(i, row)| row.map_err(|e| format!("{name}: row {}: {e}", i + 1))).collect()
}

/// Median (mean of the middle two for an even count); `None` for an empty list.
pub fn median(values: &[f64]) -> Option<f64> {
    quantile(values, 0.5)
}

/// The q-quantile by linear interpolation between order statistics; `None` for an empty list.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(v[lo] + (v[hi] - v[lo]) * (pos - lo as f64))
}

/// Mean; `None` for an empty list.
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// A statistic for a Markdown cell: three decimals, or a dash when there is none.
pub fn cell(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "—".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct R {
        name: String,
        x: f64,
        y: Option<f64>,
    }

    #[test]
    fn rows_round_trip_exactly_with_awkward_text() {
        let rows =
            vec![R { name: "a, \"b\"".into(), x: 0.1 + 0.2, y: None }, R { name: "line\nbreak".into(), x: 1.0 / 3.0, y: Some(-2.5e-300) }];
        let text = to_csv(&rows).unwrap();
        let back: Vec<R> = from_csv(&text, "t.csv").unwrap();
        assert_eq!(back, rows);
        assert_eq!(to_csv(&back).unwrap(), text);
        assert_eq!(header_of(&rows[0]).unwrap(), "name,x,y\n");
        let e = from_csv::<R>("name,x,y\na,notanumber,\n", "t.csv").unwrap_err();
        assert!(e.contains("t.csv") && e.contains("row 1"), "{e}");
    }

    #[test]
    fn statistics_by_hand() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(quantile(&[0.0, 10.0], 0.25), Some(2.5));
        assert_eq!(mean(&[]), None);
        assert_eq!(cell(None), "—");
        assert_eq!(cell(Some(0.12345)), "0.123");
    }
}
