//! Curves as CSV: `x,y` and then each extra series, with a header.

use smectite_api::Curve;

/// Renders `curve` as CSV text.
pub(crate) fn curve_csv(curve: &Curve) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let names: Vec<&str> = ["x", "y"]
        .into_iter()
        .chain(curve.series.keys().map(String::as_str))
        .collect();
    w.write_record(&names)?;
    for i in 0..curve.x.len() {
        let value = |s: &Vec<f64>| s.get(i).map_or(String::new(), |v| v.to_string());
        let row: Vec<String> = [&curve.x, &curve.y]
            .into_iter()
            .chain(curve.series.values())
            .map(value)
            .collect();
        w.write_record(&row)?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8(bytes).expect("CSV of numbers is UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn columns_follow_the_header() {
        let c = Curve {
            x: vec![1.0, 2.0],
            y: vec![0.5, 0.25],
            series: BTreeMap::from([("e_macro".to_string(), vec![0.1, 0.2])]),
        };
        assert_eq!(
            curve_csv(&c).unwrap(),
            "x,y,e_macro\n1,0.5,0.1\n2,0.25,0.2\n"
        );
    }
}
