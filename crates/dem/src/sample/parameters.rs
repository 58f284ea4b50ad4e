//! Model parameters of the two samples of thesis chapter 4 and the contact
//! stiffnesses they imply (`calibrated_dual_porosity.json`, relations).

use serde::{Deserialize, Serialize};

/// Calibration parameters of the dual-porosity model (thesis §4.3, table 4.5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DualPorosityParameters {
    /// Intra-cluster loading stiffness k1 [N/m].
    pub k1_n_per_m: f64,
    /// Relative cohesive stiffness kc/k2 inside clusters.
    pub rk_c: f64,
    /// Relative tangential stiffness kt/k1 inside clusters.
    pub rk_t: f64,
    /// Sliding friction coefficient inside clusters.
    pub mu: f64,
    /// Size dispersity D_s = r_max/r_min of the particles (≥ 1).
    pub size_dispersity: f64,
    /// Penetration depth max δ0 of the intra-cluster law (relative to 2 R_eff).
    pub penetration_depth_max: f64,
    /// Mean particle radius r [m].
    pub particle_radius_m: f64,
    /// Particle density [kg/m³].
    pub density_kg_per_m3: f64,
    /// Normal restitution coefficient used to set the contact damping.
    pub restitution: f64,
    /// Rolling friction coefficient μ_r between particles of different clusters
    /// (calibration name `mu_r`; 0, the thesis's model, is none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub mu_r_inter: f64,
    /// Cohesion energy density between particles of different clusters [J/m³]
    /// (calibration name `cohesion_energy_density`; 0, the thesis's model, is none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cohesion_inter: f64,
}

/// Whether an effect's parameter is off: files of the thesis's model keep their form.
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Calibration parameters of the single-porosity model (thesis §4.2): plain spheres, one per aggregate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SinglePorosityParameters {
    /// Loading stiffness k1 = k2 [N/m]; no cohesion and no plasticity.
    pub k1_n_per_m: f64,
    /// Relative tangential stiffness kt/k1.
    pub rk_t: f64,
    /// Sliding friction coefficient.
    pub mu: f64,
    /// Size dispersity D_s = r_max/r_min (≥ 1).
    pub size_dispersity: f64,
    /// Mean particle (aggregate) radius [m].
    pub particle_radius_m: f64,
    /// Particle density [kg/m³].
    pub density_kg_per_m3: f64,
    /// Normal restitution coefficient used to set the contact damping.
    pub restitution: f64,
}

/// The model a protocol job simulates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum ModelParameters {
    /// Clusters of glued spheres (thesis §4.3).
    DualPorosity(DualPorosityParameters),
    /// One sphere per aggregate (thesis §4.2).
    SinglePorosity(SinglePorosityParameters),
}

/// A parameter name [`ModelParameters::set`] does not know for the model.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("parameter `{name}` is not one of the {model} model's: expected one of {expected}")]
pub struct UnknownParameter {
    /// The name given.
    pub name: String,
    /// The model.
    pub model: &'static str,
    /// The accepted names.
    pub expected: String,
}

/// Why a `NAME=VALUE` override cannot be applied.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum OverrideError {
    /// No `=` in the text.
    #[error("`{0}`: expected NAME=VALUE")]
    Malformed(String),
    /// The value is not a number.
    #[error("`{0}`: the value must be a number")]
    NotANumber(String),
    /// The name is not one of the model's.
    #[error(transparent)]
    Unknown(#[from] UnknownParameter),
    /// The value is outside the parameter's physical domain.
    #[error(transparent)]
    OutOfDomain(#[from] OutOfDomain),
}

/// The physical domain of a calibration parameter: an interval whose ends
/// may be open or closed (an open end at infinity means no bound).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower end.
    pub lo: f64,
    /// Whether `lo` itself belongs to the domain.
    pub lo_closed: bool,
    /// Upper end (`f64::INFINITY` for none).
    pub hi: f64,
    /// Whether `hi` itself belongs to the domain.
    pub hi_closed: bool,
}

impl Domain {
    const fn positive() -> Self {
        Self::from(0.0, false)
    }

    const fn from(lo: f64, lo_closed: bool) -> Self {
        Self {
            lo,
            lo_closed,
            hi: f64::INFINITY,
            hi_closed: false,
        }
    }

    const fn unit(lo_closed: bool) -> Self {
        Self {
            lo: 0.0,
            lo_closed,
            hi: 1.0,
            hi_closed: true,
        }
    }

    /// Whether `value` lies in the domain (never for NaN).
    pub fn contains(&self, value: f64) -> bool {
        let above = if self.lo_closed {
            value >= self.lo
        } else {
            value > self.lo
        };
        let below = if self.hi_closed {
            value <= self.hi
        } else {
            value < self.hi
        };
        above && below
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.lo_closed, self.hi.is_finite()) {
            (false, false) => write!(f, "> {}", self.lo),
            (true, false) => write!(f, ">= {}", self.lo),
            (lo_closed, true) => write!(
                f,
                "in {}{}, {}{}",
                if lo_closed { '[' } else { '(' },
                self.lo,
                self.hi,
                if self.hi_closed { ']' } else { ')' }
            ),
        }
    }
}

/// A parameter value outside its physical [`Domain`].
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("parameter `{name}` = {value} is outside its physical domain: expected {domain}")]
pub struct OutOfDomain {
    /// The calibration name.
    pub name: String,
    /// The value given.
    pub value: f64,
    /// Where it must lie.
    pub domain: Domain,
}

/// The physical domain of each calibration name (`None` for a name no model
/// knows): stiffnesses, radii and densities are positive; μ ≥ 0 (0 turns
/// sliding friction off); kt/k1 > 0 (a frictional contact needs a tangential
/// spring); kc/k2 ≥ 0 (0 is no adhesion); D_s = r_max/r_min ≥ 1; δ0, a
/// fraction of 2 R_eff, in [0, 1] (the hysteretic law's range); restitution in (0, 1].
/// The plain-sphere law's names (`crate::spheres::SphereModel::set`): kn, kt
/// and the time step dt are positive; the damping γ_n, μ_r and the cohesion
/// energy density are ≥ 0 (0 switches each off).
pub fn domain(name: &str) -> Option<Domain> {
    Some(match name {
        "k1" | "rk_t" | "r" | "density" | "kn" | "kt" | "dt" => Domain::positive(),
        "mu" | "rk_c" | "gamma_n" | "mu_r" | "cohesion_energy_density" => Domain::from(0.0, true),
        "D_s" => Domain::from(1.0, true),
        "delta0" => Domain::unit(true),
        "restitution" => Domain::unit(false),
        _ => return None,
    })
}

/// Checks `value` against the domain of `name`; a name without a domain passes.
pub fn check_domain(name: &str, value: f64) -> Result<(), OutOfDomain> {
    match domain(name) {
        Some(domain) if !domain.contains(value) => Err(OutOfDomain {
            name: name.into(),
            value,
            domain,
        }),
        _ => Ok(()),
    }
}

/// The parameters both models share, by calibration name, each with its field
/// of `$p` (either parameter struct: the field names are the same).
macro_rules! shared_slots {
    ($p:ident) => {
        [
            ("k1", &mut $p.k1_n_per_m),
            ("rk_t", &mut $p.rk_t),
            ("mu", &mut $p.mu),
            ("D_s", &mut $p.size_dispersity),
            ("r", &mut $p.particle_radius_m),
            ("density", &mut $p.density_kg_per_m3),
            ("restitution", &mut $p.restitution),
        ]
    };
}

/// The name and value of a `NAME=VALUE` override (any model's).
pub fn split_override(item: &str) -> Result<(&str, f64), OverrideError> {
    let (name, value) = item
        .split_once('=')
        .ok_or_else(|| OverrideError::Malformed(item.into()))?;
    let value = value
        .parse()
        .map_err(|_| OverrideError::NotANumber(item.into()))?;
    Ok((name, value))
}

impl ModelParameters {
    /// The loading stiffness k1 [N/m] (intra-cluster for dual porosity).
    pub fn k1(&self) -> f64 {
        match self {
            ModelParameters::DualPorosity(p) => p.k1_n_per_m,
            ModelParameters::SinglePorosity(p) => p.k1_n_per_m,
        }
    }

    /// Sets one parameter by its calibration name: `k1`, `rk_t`, `mu`, `D_s`,
    /// `r` [m], `density`, `restitution`, and for dual porosity `rk_c`, `delta0`
    /// and the inter-cluster effects `mu_r`, `cohesion_energy_density`.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), UnknownParameter> {
        let (model, slots) = self.slots();
        let expected = slots.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
        let (_, slot) =
            slots
                .into_iter()
                .find(|(n, _)| *n == name)
                .ok_or_else(|| UnknownParameter {
                    name: name.into(),
                    model,
                    expected,
                })?;
        *slot = value;
        Ok(())
    }

    /// Applies one `NAME=VALUE` override (the command lines' `--set`), e.g.
    /// `rk_c=1`; a value outside the name's [`domain`] is refused.
    pub fn apply_override(&mut self, item: &str) -> Result<(), OverrideError> {
        let (name, value) = split_override(item)?;
        check_domain(name, value)?;
        Ok(self.set(name, value)?)
    }

    /// The model's name and its parameters by calibration name.
    fn slots(&mut self) -> (&'static str, Vec<(&'static str, &mut f64)>) {
        match self {
            ModelParameters::DualPorosity(p) => {
                let mut slots = Vec::from(shared_slots!(p));
                slots.extend([
                    ("rk_c", &mut p.rk_c),
                    ("delta0", &mut p.penetration_depth_max),
                    ("mu_r", &mut p.mu_r_inter),
                    ("cohesion_energy_density", &mut p.cohesion_inter),
                ]);
                ("dual_porosity", slots)
            }
            ModelParameters::SinglePorosity(p) => ("single_porosity", Vec::from(shared_slots!(p))),
        }
    }
}

/// Stiffnesses of the dual-porosity model derived from its parameters [N/m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualPorosityStiffness {
    /// Intra-cluster loading stiffness k1.
    pub k1_intra: f64,
    /// Intra-cluster maximum unloading stiffness k2 = 5 k1.
    pub k2_intra: f64,
    /// Intra-cluster cohesive stiffness kc = rk_c k2.
    pub kc_intra: f64,
    /// Intra-cluster tangential stiffness kt = rk_t k1.
    pub kt_intra: f64,
    /// Inter-cluster stiffness k1 = k2 = 5 k2_intra (no cohesion, friction or plasticity).
    pub k_inter: f64,
}

/// Ratio k2/k1 inside clusters (thesis §4.3).
pub const K2_OVER_K1: f64 = 5.0;
/// Ratio of the inter-cluster stiffness to the intra-cluster k2 (thesis §4.3).
pub const K_INTER_OVER_K2_INTRA: f64 = 5.0;

impl DualPorosityParameters {
    /// The stiffness relations of thesis §4.3.
    pub fn stiffness(&self) -> DualPorosityStiffness {
        let k1 = self.k1_n_per_m;
        let k2 = K2_OVER_K1 * k1;
        DualPorosityStiffness {
            k1_intra: k1,
            k2_intra: k2,
            kc_intra: self.rk_c * k2,
            kt_intra: self.rk_t * k1,
            k_inter: K_INTER_OVER_K2_INTRA * k2,
        }
    }

    /// Table 4.5 (distilled water): k1 = 327 N/m, rk_c = 0.019, rk_t = 0.48, μ = 0.12,
    /// D_s = 1.2, δ0 = 0.123 as the thesis states it, r = 13.4 µm.
    pub fn thesis_water() -> Self {
        Self {
            k1_n_per_m: 327.0,
            rk_c: 0.019,
            rk_t: 0.480,
            mu: 0.120,
            size_dispersity: 1.2,
            penetration_depth_max: 0.123,
            particle_radius_m: 13.4e-6,
            density_kg_per_m3: CLAY_DENSITY,
            restitution: DEFAULT_RESTITUTION,
            mu_r_inter: 0.0,
            cohesion_inter: 0.0,
        }
    }

    /// §4.4 (5.5 M NaCl): table 4.5 with δ0 = 0.251 and nothing else changed.
    pub fn thesis_nacl() -> Self {
        Self {
            penetration_depth_max: 0.251,
            ..Self::thesis_water()
        }
    }
}

impl SinglePorosityParameters {
    /// §4.2: k1 in the thesis's final range (1–2 kN/m), rk_t = 0.5, μ = 0.1, D_s = 1.2, r = 55 µm.
    pub fn thesis() -> Self {
        Self {
            k1_n_per_m: 1500.0,
            rk_t: 0.5,
            mu: 0.1,
            size_dispersity: 1.2,
            particle_radius_m: 55e-6,
            density_kg_per_m3: CLAY_DENSITY,
            restitution: DEFAULT_RESTITUTION,
        }
    }
}

/// Density of the clay solids [kg/m³]; the thesis gives none, this is the usual smectite grain density.
pub const CLAY_DENSITY: f64 = 2700.0;
/// Restitution used when none is given; the thesis gives none, quasi-static results must not depend on it.
pub const DEFAULT_RESTITUTION: f64 = 0.5;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stiffness_relations_reproduce_table_4_5() {
        // Table 4.5 lists k1 = 327, k2 = 1637, kc = 30, kt = 157, k1_inter = 8185 N/m.
        // Its entries were rounded independently (5 × 327 = 1635), so k2 and
        // k_inter are compared to 0.2 %, and kc (0.019 × 1637 = 31.1 printed as 30) to 4 %.
        let s = DualPorosityParameters::thesis_water().stiffness();
        assert!((s.k2_intra / 1637.0 - 1.0).abs() < 0.002);
        assert!((s.kc_intra / 30.0 - 1.0).abs() < 0.04);
        assert!((s.kt_intra / 157.0 - 1.0).abs() < 0.002);
        assert!((s.k_inter / 8185.0 - 1.0).abs() < 0.002);
    }

    #[test]
    fn parameters_are_set_by_calibration_name() {
        let mut m = ModelParameters::DualPorosity(DualPorosityParameters::thesis_water());
        m.set("delta0", 0.251).unwrap();
        m.set("k1", 400.0).unwrap();
        assert_eq!(m.k1(), 400.0);
        let ModelParameters::DualPorosity(p) = m else {
            unreachable!()
        };
        assert_eq!((p.penetration_depth_max, p.k1_n_per_m), (0.251, 400.0));
        let mut single = ModelParameters::SinglePorosity(SinglePorosityParameters::thesis());
        let err = single.set("rk_c", 0.1).unwrap_err();
        assert!(err.to_string().contains("rk_c"), "{err}");
    }

    /// Sets the i-th of `names` to i + 0.5.
    fn set_in_order(m: &mut ModelParameters, names: &[&str]) {
        for (i, name) in names.iter().enumerate() {
            m.set(name, i as f64 + 0.5).unwrap();
        }
    }

    #[test]
    fn every_calibration_name_sets_its_own_field_and_only_the_models_names_are_accepted() {
        // Distinct values, so a name wired to the wrong field shows in the comparison.
        let dual_names = [
            "k1",
            "rk_c",
            "rk_t",
            "mu",
            "D_s",
            "delta0",
            "r",
            "density",
            "restitution",
            "mu_r",
            "cohesion_energy_density",
        ];
        let mut dual = ModelParameters::DualPorosity(DualPorosityParameters::thesis_water());
        set_in_order(&mut dual, &dual_names);
        let expected = DualPorosityParameters {
            k1_n_per_m: 0.5,
            rk_c: 1.5,
            rk_t: 2.5,
            mu: 3.5,
            size_dispersity: 4.5,
            penetration_depth_max: 5.5,
            particle_radius_m: 6.5,
            density_kg_per_m3: 7.5,
            restitution: 8.5,
            mu_r_inter: 9.5,
            cohesion_inter: 10.5,
        };
        assert_eq!(dual, ModelParameters::DualPorosity(expected));

        let single_names = ["k1", "rk_t", "mu", "D_s", "r", "density", "restitution"];
        let mut single = ModelParameters::SinglePorosity(SinglePorosityParameters::thesis());
        set_in_order(&mut single, &single_names);
        let ModelParameters::SinglePorosity(p) = single else {
            unreachable!()
        };
        let fields = [
            p.k1_n_per_m,
            p.rk_t,
            p.mu,
            p.size_dispersity,
            p.particle_radius_m,
            p.density_kg_per_m3,
            p.restitution,
        ];
        assert_eq!(fields, [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5]);
        let err = single.set("delta0", 0.1).unwrap_err();
        assert_eq!(
            (err.model, err.expected),
            ("single_porosity", single_names.join(", "))
        );
    }

    #[test]
    fn overrides_are_parsed_and_bad_ones_named() {
        let mut m = ModelParameters::DualPorosity(DualPorosityParameters::thesis_water());
        m.apply_override("rk_c=1").unwrap();
        let ModelParameters::DualPorosity(p) = &m else {
            unreachable!()
        };
        assert_eq!(p.rk_c, 1.0);
        assert_eq!(
            m.apply_override("rk_c"),
            Err(OverrideError::Malformed("rk_c".into()))
        );
        assert_eq!(
            m.apply_override("rk_c=one"),
            Err(OverrideError::NotANumber("rk_c=one".into()))
        );
        assert!(matches!(
            m.apply_override("kappa=1"),
            Err(OverrideError::Unknown(_))
        ));
    }

    #[test]
    fn every_calibration_name_has_a_domain_holding_the_thesis_values() {
        // Every name either model accepts has a domain, and the thesis's own
        // values (table 4.5, §4.2) lie inside it.
        let mut dual = ModelParameters::DualPorosity(DualPorosityParameters::thesis_water());
        let mut single = ModelParameters::SinglePorosity(SinglePorosityParameters::thesis());
        for m in [&mut dual, &mut single] {
            for (name, value) in m.slots().1 {
                let d = domain(name).unwrap_or_else(|| panic!("{name} has no domain"));
                assert!(d.contains(*value), "{name} = {value} outside {d}");
            }
        }
        assert_eq!(domain("kappa"), None);
    }

    #[test]
    fn domains_refuse_unphysical_values_at_their_ends() {
        // Open ends refuse the end itself, closed ends take it; NaN is never inside.
        for (name, inside, outside) in [
            ("k1", 1e-9, 0.0),
            ("r", 1e-9, -1e-6),
            ("mu", 0.0, -1e-12),
            ("rk_c", 0.0, -0.1),
            ("rk_t", 1e-6, 0.0),
            ("D_s", 1.0, 0.999),
            ("delta0", 1.0, 1.0 + 1e-12),
            ("restitution", 1.0, 0.0),
            ("kn", 1e-9, 0.0),
            ("kt", 1e-9, 0.0),
            ("dt", 1e-12, 0.0),
            ("gamma_n", 0.0, -1e-12),
            ("mu_r", 0.0, -1e-12),
            ("cohesion_energy_density", 0.0, -1e-12),
        ] {
            assert_eq!(check_domain(name, inside), Ok(()), "{name} = {inside}");
            let err = check_domain(name, outside).unwrap_err();
            assert_eq!((err.name.as_str(), err.value), (name, outside));
            assert!(check_domain(name, f64::NAN).is_err(), "{name} = NaN");
        }
        assert_eq!(domain("k1").unwrap().to_string(), "> 0");
        assert_eq!(domain("delta0").unwrap().to_string(), "in [0, 1]");
        assert_eq!(domain("restitution").unwrap().to_string(), "in (0, 1]");
    }

    #[test]
    fn an_override_outside_the_domain_is_refused_naming_the_parameter() {
        let mut m = ModelParameters::DualPorosity(DualPorosityParameters::thesis_water());
        let before = m;
        let err = m.apply_override("mu=-0.3").unwrap_err();
        assert!(matches!(&err, OverrideError::OutOfDomain(e) if e.name == "mu"));
        assert!(err.to_string().contains("`mu` = -0.3"), "{err}");
        assert_eq!(m, before, "a refused override changes nothing");
    }

    #[test]
    fn nacl_differs_from_water_only_in_penetration_depth() {
        let water = DualPorosityParameters::thesis_water();
        let nacl = DualPorosityParameters::thesis_nacl();
        assert_eq!(nacl.penetration_depth_max, 0.251);
        assert_eq!(
            DualPorosityParameters {
                penetration_depth_max: water.penetration_depth_max,
                ..nacl
            },
            water
        );
    }
}
