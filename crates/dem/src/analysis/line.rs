//! Compression lines in the e–log σ plane (thesis §4.4):
//! e = N − λ log10(σ/σ0) with σ0 = 1 kPa, so N is the void ratio at 1 kPa.
//! The thesis writes log for log10 (its N ≈ 3.2 and e ≈ 1 at 1000 kPa only
//! agree in base 10), and λ (loading) and κ (unloading) are positive slopes.

/// The reference stress σ0 of the thesis's compression lines [Pa].
pub const SIGMA_REF_PA: f64 = 1e3;

/// A straight line e = N − slope · log10(σ/σ0) fitted by least squares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompressionLine {
    /// Compressibility: λ on a virgin branch, κ on an unloading branch.
    pub slope: f64,
    /// Void ratio at σ0 = 1 kPa (the thesis's N on a virgin branch).
    pub n: f64,
    /// Points of the fit.
    pub points: usize,
    /// Root-mean-square residual of the fit in e.
    pub rms_residual: f64,
}

/// log10(σ/σ0), the abscissa of every compression line.
pub fn log_stress(sigma_pa: f64) -> f64 {
    (sigma_pa / SIGMA_REF_PA).log10()
}

impl CompressionLine {
    /// The least-squares line through (σ [Pa], e) points; `None` with fewer
    /// than two points of distinct positive stress.
    pub fn fit(points: &[(f64, f64)]) -> Option<Self> {
        let xy: Vec<(f64, f64)> = points
            .iter()
            .filter(|(s, e)| *s > 0.0 && e.is_finite())
            .map(|(s, e)| (log_stress(*s), *e))
            .collect();
        let n = xy.len() as f64;
        if xy.len() < 2 {
            return None;
        }
        let mean_x = xy.iter().map(|p| p.0).sum::<f64>() / n;
        let mean_y = xy.iter().map(|p| p.1).sum::<f64>() / n;
        let sxx: f64 = xy.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
        let sxy: f64 = xy.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
        if sxx <= f64::EPSILON * n {
            return None;
        }
        let gradient = sxy / sxx;
        let intercept = mean_y - gradient * mean_x;
        let sse: f64 = xy
            .iter()
            .map(|p| (p.1 - intercept - gradient * p.0).powi(2))
            .sum();
        Some(Self {
            slope: -gradient,
            n: intercept,
            points: xy.len(),
            rms_residual: (sse / n).sqrt(),
        })
    }

    /// The line's void ratio at `sigma_pa`.
    pub fn void_ratio_at(&self, sigma_pa: f64) -> f64 {
        self.n - self.slope * log_stress(sigma_pa)
    }

    /// The stress where this line meets `other`; `None` for parallel lines.
    pub fn intersection_pa(&self, other: &CompressionLine) -> Option<f64> {
        let dslope = self.slope - other.slope;
        if dslope.abs() < 1e-12 {
            return None;
        }
        Some(SIGMA_REF_PA * 10f64.powf((self.n - other.n) / dslope))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_an_exact_line_and_its_intersection() {
        // e = 3.2 − 0.68 log10(σ/1 kPa), sampled from 100 kPa to 10 MPa.
        let pts: Vec<(f64, f64)> = (0..9)
            .map(|i| {
                let s = 1e5 * 10f64.powf(i as f64 / 4.0);
                (s, 3.2 - 0.68 * log_stress(s))
            })
            .collect();
        let line = CompressionLine::fit(&pts).unwrap();
        // Exact data: only rounding (1e-12) separates the fit from the line.
        assert!((line.slope - 0.68).abs() < 1e-12);
        assert!((line.n - 3.2).abs() < 1e-12);
        assert!(line.rms_residual < 1e-12);
        assert!((line.void_ratio_at(1e3) - 3.2).abs() < 1e-12);
        let flat = CompressionLine {
            slope: 0.05,
            n: 3.2 - 0.63 * 3.0,
            points: 2,
            rms_residual: 0.0,
        };
        // 3.2 − 0.68 x = 3.2 − 1.89 − 0.05 x ⇔ x = 3 ⇔ σ = 1 MPa.
        assert!((line.intersection_pa(&flat).unwrap() / 1e6 - 1.0).abs() < 1e-12);
        assert!(CompressionLine::fit(&pts[..1]).is_none());
        assert!(CompressionLine::fit(&[(1e5, 1.0), (1e5, 0.9)]).is_none());
    }
}
