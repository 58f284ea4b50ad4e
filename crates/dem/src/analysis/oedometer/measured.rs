//! Measured oedometer points and the file that holds them: CSV with the
//! columns `fluid,sigma_v_kpa,e` (others, such as `e_macro`, ignored), one
//! row per point, as `shared/data/febex/oedometer_febex.csv`.

use serde::Deserialize;

/// One measured point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredPoint {
    /// Vertical stress σ_v [kPa].
    pub sigma_v_kpa: f64,
    /// Void ratio e.
    pub e: f64,
}

impl MeasuredPoint {
    /// A positive finite stress and a finite void ratio.
    pub fn is_valid(&self) -> bool {
        self.sigma_v_kpa.is_finite() && self.sigma_v_kpa > 0.0 && self.e.is_finite()
    }
}

/// The points of a file, grouped by pore fluid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeasuredData {
    /// Fluid name and its points, both in file order.
    pub fluids: Vec<(String, Vec<MeasuredPoint>)>,
}

/// Why a measured-points file cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum MeasuredDataError {
    /// Not CSV with the expected columns (the message names line and field).
    #[error("expected CSV with columns fluid,sigma_v_kpa,e: {0}")]
    Csv(#[from] csv::Error),
    /// A row whose stress is not positive or whose void ratio is not finite.
    #[error(
        "line {line}: sigma_v_kpa = {sigma_v_kpa}, e = {e}: expected a positive finite stress and a finite void ratio"
    )]
    BadPoint {
        /// Line of the file (the header is line 1).
        line: u64,
        /// Its stress [kPa].
        sigma_v_kpa: f64,
        /// Its void ratio.
        e: f64,
    },
    /// A number column holding text.
    #[error("row {row} (line {line}), column `{column}`: expected a number, got `{value}`")]
    NotANumber {
        /// Data row, 1-based (the first row after the header is 1).
        row: u64,
        /// Line of the file (the header is line 1).
        line: u64,
        /// The column's name.
        column: &'static str,
        /// What the field holds.
        value: String,
    },
    /// A header and no rows.
    #[error("no measured points: expected at least one row after the header")]
    Empty,
}

/// The fluid, read by name; the number columns are parsed by hand so that
/// text in one is named with its column and row.
#[derive(Deserialize)]
struct Row {
    fluid: String,
    #[serde(rename = "sigma_v_kpa")]
    _sigma_v_kpa: String,
    #[serde(rename = "e")]
    _e: String,
}

fn number(
    record: &csv::StringRecord,
    headers: &csv::StringRecord,
    row: u64,
    column: &'static str,
) -> Result<f64, MeasuredDataError> {
    // `Row` deserialized, so the column exists.
    let value = headers
        .iter()
        .position(|h| h == column)
        .and_then(|i| record.get(i))
        .unwrap_or_default()
        .trim();
    value.parse().map_err(|_| MeasuredDataError::NotANumber {
        row,
        line: record.position().map_or(0, |p| p.line()),
        column,
        value: value.to_string(),
    })
}

impl MeasuredData {
    /// Reads a measured-points file (see the module docs).
    pub fn read_csv(input: impl std::io::Read) -> Result<Self, MeasuredDataError> {
        let mut data = Self::default();
        let mut reader = csv::Reader::from_reader(input);
        let headers = reader.headers()?.clone();
        for (index, record) in (1..).zip(reader.records()) {
            let record = record?;
            let row: Row = record.deserialize(Some(&headers))?;
            let point = MeasuredPoint {
                sigma_v_kpa: number(&record, &headers, index, "sigma_v_kpa")?,
                e: number(&record, &headers, index, "e")?,
            };
            if !point.is_valid() {
                return Err(MeasuredDataError::BadPoint {
                    line: record.position().map_or(0, |p| p.line()),
                    sigma_v_kpa: point.sigma_v_kpa,
                    e: point.e,
                });
            }
            match data.fluids.iter_mut().find(|(f, _)| *f == row.fluid) {
                Some((_, points)) => points.push(point),
                None => data.fluids.push((row.fluid, vec![point])),
            }
        }
        if data.fluids.is_empty() {
            return Err(MeasuredDataError::Empty);
        }
        Ok(data)
    }

    /// The points of one fluid.
    pub fn fluid(&self, name: &str) -> Option<&[MeasuredPoint]> {
        self.fluids
            .iter()
            .find(|(f, _)| f == name)
            .map(|(_, p)| p.as_slice())
    }

    /// The fluid names, in file order.
    pub fn fluid_names(&self) -> Vec<&str> {
        self.fluids.iter().map(|(f, _)| f.as_str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_grouped_by_fluid_and_extra_columns_ignored() {
        let text =
            "fluid,sigma_v_kpa,e,e_macro\nw,500,0.96,0.35\ns,500,0.72,0.43\nw,1000,0.93,0.33\n";
        let data = MeasuredData::read_csv(text.as_bytes()).unwrap();
        assert_eq!(data.fluid_names(), ["w", "s"]);
        assert_eq!(
            data.fluid("w").unwrap(),
            [
                MeasuredPoint {
                    sigma_v_kpa: 500.0,
                    e: 0.96
                },
                MeasuredPoint {
                    sigma_v_kpa: 1000.0,
                    e: 0.93
                }
            ]
        );
        assert_eq!(data.fluid("x"), None);
    }

    #[test]
    fn text_in_a_number_column_names_the_column_the_value_and_the_row() {
        let text = "fluid,sigma_v_kpa,e\nw,500,0.9\nw,1000,abc\n";
        let message = MeasuredData::read_csv(text.as_bytes())
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "row 2 (line 3), column `e`: expected a number, got `abc`"
        );
        let stress = MeasuredData::read_csv("fluid,sigma_v_kpa,e\nw,5OO,0.9\n".as_bytes());
        assert!(
            stress
                .unwrap_err()
                .to_string()
                .starts_with("row 1 (line 2), column `sigma_v_kpa`: expected a number, got `5OO`")
        );
    }

    #[test]
    fn bad_rows_are_refused_with_their_line() {
        let zero = MeasuredData::read_csv("fluid,sigma_v_kpa,e\nw,500,0.9\nw,0,0.8\n".as_bytes());
        let message = zero.unwrap_err().to_string();
        assert!(message.starts_with("line 3: sigma_v_kpa = 0"), "{message}");
        let missing = MeasuredData::read_csv("fluid,e\nw,0.9\n".as_bytes()).unwrap_err();
        assert!(missing.to_string().contains("sigma_v_kpa"), "{missing}");
        let empty = MeasuredData::read_csv("fluid,sigma_v_kpa,e\n".as_bytes()).unwrap_err();
        assert!(matches!(empty, MeasuredDataError::Empty));
    }
}
