//! A campaign's target read from a CSV file (`[target] file = "…"`): one
//! row per observed point, the x, y and optional y_err columns picked by
//! name. The file is read when the campaign file is, so the submission
//! carries the numbers and no worker or coordinator reads a user's path.

use anyhow::{Context, bail};
use serde::Deserialize;
use smectite_api::TargetSpec;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The `[target]` keys that describe a CSV file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TargetFile {
    /// The CSV, relative to the campaign file's folder.
    pub file: PathBuf,
    /// Column read as x.
    #[serde(default = "x")]
    pub x_column: String,
    /// Column read as y.
    #[serde(default = "y")]
    pub y_column: String,
    /// Column read as y_err: named, it must exist; left out, a column
    /// `y_err` is read when there is one.
    #[serde(default)]
    pub y_err_column: Option<String>,
    /// Factor on every x (e.g. 1000 for stresses in kPa on a Pa axis).
    #[serde(default = "unit")]
    pub x_factor: f64,
    /// Only the rows whose columns hold these values (e.g. `{ fluid =
    /// "nacl_5.5M" }`: one experiment of a file that holds several).
    #[serde(default)]
    pub rows: BTreeMap<String, String>,
}

fn x() -> String {
    "x".into()
}
fn y() -> String {
    "y".into()
}
fn unit() -> f64 {
    1.0
}

/// The column of the uncertainties when none is named.
const DEFAULT_Y_ERR: &str = "y_err";

impl TargetFile {
    /// Reads the file, its path resolved against `folder` (the campaign
    /// file's; `None` for the working directory). Errors name the file, the
    /// 1-based data row and the column.
    pub fn read(&self, folder: Option<&Path>) -> anyhow::Result<TargetSpec> {
        if !(self.x_factor.is_finite() && self.x_factor > 0.0) {
            bail!(
                "target.x_factor = {}: expected a positive factor",
                self.x_factor
            );
        }
        let path = match folder {
            Some(dir) if self.file.is_relative() => dir.join(&self.file),
            _ => self.file.clone(),
        };
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("target.file: reading {}", path.display()))?;
        self.parse(&text)
            .with_context(|| format!("target.file {}", path.display()))
    }

    /// Parses the CSV text.
    fn parse(&self, text: &str) -> anyhow::Result<TargetSpec> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader.headers()?.clone();
        let find = |name: &str| headers.iter().position(|h| h == name);
        let column = |name: &str, key: &str| {
            find(name).with_context(|| {
                format!(
                    "no column `{name}` ({key}); the header has {:?}",
                    headers.iter().collect::<Vec<_>>()
                )
            })
        };
        let xi = column(&self.x_column, "target.x_column")?;
        let yi = column(&self.y_column, "target.y_column")?;
        let ei = match &self.y_err_column {
            Some(name) => Some((column(name, "target.y_err_column")?, name.as_str())),
            None => find(DEFAULT_Y_ERR).map(|i| (i, DEFAULT_Y_ERR)),
        };
        let selected = self
            .rows
            .iter()
            .map(|(name, value)| Ok((column(name, &format!("target.rows.{name}"))?, value)))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let mut points = TargetSpec {
            x: Vec::new(),
            y: Vec::new(),
            y_err: ei.map(|_| Vec::new()),
        };
        for (row, record) in (1..).zip(reader.records()) {
            let record = record.with_context(|| format!("row {row}"))?;
            if !selected
                .iter()
                .all(|(i, v)| record.get(*i) == Some(v.as_str()))
            {
                continue;
            }
            let number = |i: usize, name: &str| -> anyhow::Result<f64> {
                let value = record.get(i).unwrap_or_default();
                match value.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => bail!("row {row}, column `{name}`: expected a number, got `{value}`"),
                }
            };
            let x = number(xi, &self.x_column)?;
            if x <= 0.0 {
                bail!(
                    "row {row}, column `{}`: {x}; expected a positive x (the filter interpolates in ln x)",
                    self.x_column
                );
            }
            if let Some(&last) = points.x.last()
                && x * self.x_factor <= last
            {
                bail!(
                    "row {row}, column `{}`: {x} does not increase; expected rows in increasing x",
                    self.x_column
                );
            }
            let y = number(yi, &self.y_column)?;
            if y == 0.0 {
                bail!(
                    "row {row}, column `{}`: 0; expected a non-zero y (residuals are relative to it)",
                    self.y_column
                );
            }
            if let (Some((i, name)), Some(errs)) = (ei, points.y_err.as_mut()) {
                let e = number(i, name)?;
                if e <= 0.0 {
                    bail!(
                        "row {row}, column `{name}`: {e}; expected a positive standard deviation"
                    );
                }
                errs.push(e);
            }
            points.x.push(x * self.x_factor);
            points.y.push(y);
        }
        if points.x.is_empty() && !self.rows.is_empty() {
            bail!("no points: no row has {:?} (target.rows)", self.rows);
        }
        if points.x.is_empty() {
            bail!("no points: expected at least one row after the header");
        }
        Ok(points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(toml_text: &str) -> TargetFile {
        toml::from_str(toml_text).unwrap()
    }

    fn error(t: &TargetFile, text: &str) -> String {
        format!("{:#}", t.parse(text).unwrap_err())
    }

    #[test]
    fn the_default_columns_are_read_and_y_err_only_when_present() {
        let t = spec(r#"file = "t.csv""#);
        let p = t.parse("x,y,y_err\n1,0.9,0.01\n2,0.8,0.02\n").unwrap();
        assert_eq!(p.x, vec![1.0, 2.0]);
        assert_eq!(p.y, vec![0.9, 0.8]);
        assert_eq!(p.y_err, Some(vec![0.01, 0.02]));
        let p = t.parse("y,x,note\n0.9,1,a\n0.8,2,b\n").unwrap();
        assert_eq!((p.x, p.y_err), (vec![1.0, 2.0], None));
    }

    #[test]
    fn named_columns_and_a_factor_on_x() {
        let t = spec(
            r#"file = "t.csv"
            x_column = "sigma_v_kpa"
            y_column = "e"
            y_err_column = "e_sd"
            x_factor = 1000.0"#,
        );
        let p = t
            .parse("sigma_v_kpa,e,e_sd\n500,0.96,0.01\n1000,0.93,0.01\n")
            .unwrap();
        assert_eq!(p.x, vec![5e5, 1e6]);
        let err = error(&t, "sigma_v_kpa,e\n500,0.96\n");
        assert!(
            err.contains("e_sd") && err.contains("target.y_err_column"),
            "{err}"
        );
    }

    #[test]
    fn rows_select_one_experiment_of_a_file_that_holds_several() {
        let t = spec(
            r#"file = "febex.csv"
            x_column = "sigma_v_kpa"
            y_column = "e"
            x_factor = 1000.0
            rows = { fluid = "nacl_5.5M" }"#,
        );
        let text = include_str!("../../../../config/data/oedometer_febex.csv");
        let p = t.parse(text).unwrap();
        assert_eq!((p.x, p.y), (vec![5e5, 1e6, 2e6], vec![0.72, 0.68, 0.60]));
        let err = error(&t, "fluid,sigma_v_kpa,e\nwater,500,0.96\n");
        assert!(
            err.contains("no row has") && err.contains("nacl_5.5M"),
            "{err}"
        );
        let err = error(&t, "sigma_v_kpa,e\n500,0.96\n");
        assert!(err.contains("target.rows.fluid"), "{err}");
    }

    #[test]
    fn bad_rows_are_named_by_row_and_column() {
        let t = spec(r#"file = "t.csv""#);
        for (text, says) in [
            (
                "x,y\n1,0.9\n2,abc\n",
                "row 2, column `y`: expected a number, got `abc`",
            ),
            ("x,y\n1,0.9\n0,0.8\n", "row 2, column `x`: 0"),
            (
                "x,y\n2,0.9\n1,0.8\n",
                "row 2, column `x`: 1 does not increase",
            ),
            ("x,y\n1,0\n", "row 1, column `y`: 0"),
            ("x,y,y_err\n1,0.9,-0.1\n", "row 1, column `y_err`: -0.1"),
            (
                "x,y,y_err\n1,0.9,\n",
                "row 1, column `y_err`: expected a number, got ``",
            ),
            ("x,y\n", "no points"),
            ("a,y\n1,2\n", "no column `x` (target.x_column)"),
        ] {
            let err = error(&t, text);
            assert!(err.contains(says), "{text:?}: {err}");
        }
    }

    #[test]
    fn a_relative_path_is_read_from_the_given_folder_and_named_when_missing() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("t.csv"), "x,y\n1,0.5\n").unwrap();
        let t = spec(r#"file = "t.csv""#);
        assert_eq!(t.read(Some(dir.path())).unwrap().y, vec![0.5]);
        let missing = spec(r#"file = "absent.csv""#);
        let err = format!("{:#}", missing.read(Some(dir.path())).unwrap_err());
        assert!(
            err.contains("target.file") && err.contains("absent.csv"),
            "{err}"
        );
    }
}
