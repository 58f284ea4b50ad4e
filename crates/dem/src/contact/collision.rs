//! Collision time, restitution and time step of the linear spring-dashpot
//! (thesis eqs. 2.4, 2.5), and their inverses.
//!
//! The mass is the effective mass m_eff = m_i m_j/(m_i + m_j). MercuryDPM's
//! helpers take the harmonic-mean mass m̄ = 2 m_eff instead; the formulas are
//! written with m̄ in the same order of operations as MercuryDPM so that its
//! reference cases are reproduced to the last bit.

use super::damping::Damping;
use super::error::{LawError, check, non_negative, positive};
use std::f64::consts::PI;

/// Time steps per collision time in the recommended time step.
pub const STEPS_PER_COLLISION: f64 = 50.0;

/// Contact duration t_c = π/ω with ω = sqrt(k/m_eff − η0²), η0 = c/(2 m_eff) (eq. 2.4).
pub fn collision_time(stiffness: f64, damping: Damping, m_eff: f64) -> Result<f64, LawError> {
    Ok(PI / angular_frequency(stiffness, damping, m_eff)?)
}

/// Coefficient of restitution e = exp(−η0 t_c) (eq. 2.5).
pub fn restitution(stiffness: f64, damping: Damping, m_eff: f64) -> Result<f64, LawError> {
    let eta = damping.coefficient(m_eff) / (2.0 * m_eff);
    Ok((-eta * collision_time(stiffness, damping, m_eff)?).exp())
}

/// Stiffness k [N/m] and absolute damping γ [kg/s] that give the collision
/// time `collision_time` and restitution `restitution` for effective mass `m_eff`.
pub fn stiffness_and_damping(
    collision_time: f64,
    restitution: f64,
    m_eff: f64,
) -> Result<(f64, f64), LawError> {
    positive("collision_time", collision_time)?;
    check_restitution(restitution)?;
    positive("effective_mass", m_eff)?;
    let mbar = 2.0 * m_eff;
    let gamma = -(mbar / collision_time) * restitution.ln();
    let k = 0.5 * mbar * ((PI / collision_time).powi(2) + (gamma / mbar).powi(2));
    Ok((k, gamma))
}

/// Absolute damping γ [kg/s] that gives restitution `restitution` with stiffness `stiffness`.
pub fn damping_for_restitution(
    stiffness: f64,
    restitution: f64,
    m_eff: f64,
) -> Result<f64, LawError> {
    positive("stiffness", stiffness)?;
    check_restitution(restitution)?;
    positive("effective_mass", m_eff)?;
    let ln_e = restitution.ln();
    Ok(-ln_e * (2.0 * (2.0 * m_eff) * stiffness / (PI * PI + ln_e * ln_e)).sqrt())
}

/// The recommended time step t_c/50: the contact is then resolved by 50 steps.
pub fn recommended_time_step(collision_time: f64) -> f64 {
    collision_time / STEPS_PER_COLLISION
}

/// ω of eq. 2.4, or an error if the parameters are invalid or overdamped.
fn angular_frequency(stiffness: f64, damping: Damping, m_eff: f64) -> Result<f64, LawError> {
    positive("stiffness", stiffness)?;
    positive("effective_mass", m_eff)?;
    let c = damping.coefficient(m_eff);
    non_negative("damping", c)?;
    let eta = c / (2.0 * m_eff);
    let omega_sq = stiffness / m_eff - eta * eta;
    if omega_sq > 0.0 {
        Ok(omega_sq.sqrt())
    } else {
        Err(LawError::Overdamped {
            stiffness,
            damping: c,
            effective_mass: m_eff,
        })
    }
}

/// Restitution must lie in (0, 1]: e = 0 has no finite collision time.
fn check_restitution(restitution: f64) -> Result<(), LawError> {
    check("restitution", restitution, "a number in (0, 1]", |e| {
        e > 0.0 && e <= 1.0
    })
}
