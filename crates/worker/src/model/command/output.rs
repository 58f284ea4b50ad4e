//! Reading back the curve a `command` model wrote: a CSV file with a header.
//! The configured x and y columns become the curve; every other column that is
//! numeric on every row becomes an extra series.

use std::collections::BTreeMap;
use std::path::Path;

use thiserror::Error;

use smectite_api::Curve;

/// Why the output file could not be turned into a curve.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The program exited successfully but wrote no file at the `{out}` path.
    #[error("the command wrote no output file at {0}")]
    Missing(String),
    /// The file could not be read or is not well-formed CSV.
    #[error("output {path}: not readable as CSV: {source}")]
    Csv {
        /// The output path.
        path: String,
        /// The CSV reader's error (it names the line).
        source: csv::Error,
    },
    /// A configured column is not in the header.
    #[error("output {path}: no column {column:?} (from {setting}); the header has {header:?}")]
    NoColumn {
        /// The output path.
        path: String,
        /// The missing column.
        column: String,
        /// Which setting named it: `x_column` or `y_column`.
        setting: &'static str,
        /// The header found.
        header: Vec<String>,
    },
    /// A cell of the x or y column is not a finite number.
    #[error(
        "output {path}: line {line}, column {column:?}: expected a finite number, found {value:?}"
    )]
    NotANumber {
        /// The output path.
        path: String,
        /// One-based line of the file (the header is line 1).
        line: usize,
        /// The column name.
        column: String,
        /// The cell as written.
        value: String,
    },
    /// A header and no data.
    #[error("output {0}: the header has no data rows below it")]
    Empty(String),
}

/// A curve read back, and the columns that were left out of it.
#[derive(Debug)]
pub struct ReadCurve {
    /// x, y and the numeric extra series.
    pub curve: Curve,
    /// One warning per extra column skipped because it is not numeric throughout.
    pub warnings: Vec<String>,
}

fn parse_cell(cell: &str) -> Option<f64> {
    cell.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Read `path`, taking the curve from `x_column` and `y_column`.
pub fn read_curve(path: &Path, x_column: &str, y_column: &str) -> Result<ReadCurve, OutputError> {
    let shown = path.display().to_string();
    if !path.is_file() {
        return Err(OutputError::Missing(shown));
    }
    let csv_err = |source| OutputError::Csv {
        path: shown.clone(),
        source,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(csv_err)?;
    let header: Vec<String> = reader
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(str::to_string)
        .collect();
    let find = |column: &str, setting| {
        header
            .iter()
            .position(|h| h == column)
            .ok_or_else(|| OutputError::NoColumn {
                path: shown.clone(),
                column: column.to_string(),
                setting,
                header: header.clone(),
            })
    };
    let (xi, yi) = (find(x_column, "x_column")?, find(y_column, "y_column")?);

    let mut columns: Vec<Vec<Option<f64>>> = vec![Vec::new(); header.len()];
    for record in reader.records() {
        let record = record.map_err(csv_err)?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        for (i, cell) in record.iter().enumerate() {
            let value = parse_cell(cell);
            if value.is_none() && (i == xi || i == yi) {
                return Err(OutputError::NotANumber {
                    path: shown.clone(),
                    line,
                    column: header[i].clone(),
                    value: cell.to_string(),
                });
            }
            columns[i].push(value);
        }
    }
    if columns[xi].is_empty() {
        return Err(OutputError::Empty(shown));
    }

    let all_numbers = |col: &[Option<f64>]| col.iter().copied().collect::<Option<Vec<f64>>>();
    let mut series = BTreeMap::new();
    let mut warnings = Vec::new();
    for (i, name) in header.iter().enumerate() {
        if i == xi || i == yi {
            continue;
        }
        match all_numbers(&columns[i]) {
            Some(values) => {
                series.insert(name.clone(), values);
            }
            None => warnings.push(format!(
                "output column {name:?} is not numeric on every row; left out of the curve"
            )),
        }
    }
    let curve = Curve {
        x: all_numbers(&columns[xi]).unwrap_or_default(),
        y: all_numbers(&columns[yi]).unwrap_or_default(),
        series,
    };
    Ok(ReadCurve { curve, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("curve.csv");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    #[test]
    fn columns_by_name_with_extra_series() {
        let (_d, p) = write(
            "step, e ,sigma_zz_pa,e_macro,stage\n0,0.7,1e5,0.3,load\n1,0.69,2.5e5,0.29,load\n",
        );
        let read = read_curve(&p, "sigma_zz_pa", "e").unwrap();
        assert_eq!(read.curve.x, vec![1e5, 2.5e5]);
        assert_eq!(read.curve.y, vec![0.7, 0.69]);
        assert_eq!(read.curve.series["step"], vec![0.0, 1.0]);
        assert_eq!(read.curve.series["e_macro"], vec![0.3, 0.29]);
        assert!(!read.curve.series.contains_key("stage"));
        assert_eq!(read.warnings.len(), 1);
        assert!(read.warnings[0].contains("stage"));
    }

    #[test]
    fn missing_file_is_reported_with_its_path() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("nothing.csv");
        let err = read_curve(&p, "x", "y").unwrap_err();
        assert!(matches!(err, OutputError::Missing(_)));
        assert!(err.to_string().contains("nothing.csv"));
    }

    #[test]
    fn missing_column_names_the_setting_and_header() {
        let (_d, p) = write("s,e\n1,2\n");
        let msg = read_curve(&p, "sigma", "e").unwrap_err().to_string();
        assert!(
            msg.contains("\"sigma\"") && msg.contains("x_column") && msg.contains("\"s\""),
            "{msg}"
        );
    }

    #[test]
    fn garbled_cell_names_line_and_column() {
        let (_d, p) = write("s,e\n1,0.5\n2,nan\n");
        let err = read_curve(&p, "s", "e").unwrap_err();
        match err {
            OutputError::NotANumber {
                line,
                column,
                value,
                ..
            } => {
                assert_eq!((line, column.as_str(), value.as_str()), (3, "e", "nan"));
            }
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn ragged_rows_and_empty_files_are_errors() {
        let (_d, p) = write("s,e\n1,0.5\n2\n");
        assert!(matches!(
            read_curve(&p, "s", "e"),
            Err(OutputError::Csv { .. })
        ));
        let (_d2, p2) = write("s,e\n");
        assert!(matches!(
            read_curve(&p2, "s", "e"),
            Err(OutputError::Empty(_))
        ));
    }
}
