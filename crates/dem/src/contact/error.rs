//! Errors raised when a contact law or a law table is built from bad input.

/// Why a contact law, a helper or a law table rejected its input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LawError {
    /// A parameter is out of its admissible range.
    #[error("contact law parameter `{name}` must be {expected}, got {value}")]
    Parameter {
        /// The parameter's name, as in the serialised law.
        name: &'static str,
        /// What was expected, e.g. "a finite number > 0".
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// The damping is so strong that the contact does not oscillate
    /// (k/m_eff ≤ η0²), so collision time and restitution are undefined.
    #[error(
        "contact is overdamped (stiffness {stiffness} N/m, damping {damping} kg/s, effective \
         mass {effective_mass} kg): expected damping < 2·sqrt(stiffness·effective mass)"
    )]
    Overdamped {
        /// Normal stiffness k [N/m].
        stiffness: f64,
        /// Damping coefficient γ [kg/s].
        damping: f64,
        /// Effective mass m_eff [kg].
        effective_mass: f64,
    },
    /// A law table lacks the law of a species pair.
    #[error("contact law table has no law for species pair ({}, {})", species[0], species[1])]
    MissingPair {
        /// The two species.
        species: [u16; 2],
    },
    /// A law table received two laws for the same species pair.
    #[error("contact law table has two laws for species pair ({}, {})", species[0], species[1])]
    DuplicatePair {
        /// The two species.
        species: [u16; 2],
    },
    /// A collision time was asked of a law whose collision time depends on the impact velocity.
    #[error(
        "the Hertzian law's collision time depends on the impact velocity: give the time step explicitly"
    )]
    VelocityDependentCollisionTime,
    /// A setter of the hysteretic law was called on a law with another normal force.
    #[error("the penetration depth max can only be set on a law with the hysteretic normal force")]
    NotHysteretic,
}

/// Accepts `value` if `ok(value)`, else names the parameter and what was expected.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    expected: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), LawError> {
    if ok(value) {
        Ok(())
    } else {
        Err(LawError::Parameter {
            name,
            expected,
            value,
        })
    }
}

/// Accepts finite values > 0.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), LawError> {
    check(name, value, "a finite number > 0", |v| {
        v.is_finite() && v > 0.0
    })
}

/// Accepts finite values ≥ 0.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<(), LawError> {
    check(name, value, "a finite number >= 0", |v| {
        v.is_finite() && v >= 0.0
    })
}
