//! What the DEM kinds share: a protocol run under the job's wall-clock limit
//! and cancellation, and the observable path of its records.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use smectite_api::{Curve, Observable, ObservableX, ObservableY};
use smectite_dem::protocol::curve::{Curve as Records, CurveRecord};
use smectite_dem::protocol::{Flow, Progress, ProtocolError, RunOutput};

use super::{ModelError, RunContext};

/// A column of the records posted beside the curve.
pub(super) type Series = (&'static str, fn(&CurveRecord) -> f64);

/// Runs `run` with a progress callback that stops it when `ctx` is
/// cancelled or `timeout` has passed; errors name the model kind `kind`.
pub(super) fn run_watched(
    kind: &str,
    timeout: Duration,
    ctx: &RunContext,
    run: impl FnOnce(&mut dyn FnMut(&Progress) -> Flow) -> Result<RunOutput, ProtocolError>,
) -> Result<RunOutput, ModelError> {
    let started = Instant::now();
    let mut timed_out = false;
    let ran = run(&mut |_| {
        timed_out = started.elapsed() > timeout;
        if ctx.cancel.is_cancelled() || timed_out {
            Flow::Cancel
        } else {
            Flow::Continue
        }
    });
    ran.map_err(|e| match e {
        ProtocolError::Cancelled(_) if timed_out => ModelError::Failed(format!(
            "{kind}: still running after model.timeout_s = {} s",
            timeout.as_secs()
        )),
        ProtocolError::Cancelled(_) => ModelError::Cancelled,
        e => ModelError::Failed(format!("{kind}: {e}")),
    })
}

/// The records of the observable's stages, in run order: at least two.
pub(super) fn observed_records<'a>(
    kind: &str,
    records: &'a Records,
    observable: &Observable,
) -> Result<Vec<&'a CurveRecord>, ModelError> {
    let stages = &observable.stages;
    let observed: Vec<&CurveRecord> = records
        .records
        .iter()
        .filter(|r| stages.contains(&r.stage))
        .collect();
    if observed.len() < 2 {
        return Err(ModelError::Failed(format!(
            "{kind}: the stages {stages:?} (model.observable.stages) recorded {} points; expected at least 2",
            observed.len()
        )));
    }
    Ok(observed)
}

/// The observed path of `records` (the observable's stages, in run order),
/// stresses multiplied by the stiffness factor `factor` (times divided by its
/// square root); times, steps and strains count from the first record.
pub(super) fn observed_curve(
    records: &[&CurveRecord],
    observable: &Observable,
    factor: f64,
    series: &[Series],
) -> Curve {
    let column =
        |f: &dyn Fn(&CurveRecord) -> f64| records.iter().map(|r| f(r)).collect::<Vec<f64>>();
    let first = records[0];
    // With the solid volume constant, (e0 − e)/(1 + e0) = (V0 − V)/V0.
    let strain = |r: &CurveRecord| (first.e - r.e) / (1.0 + first.e);
    let x = match observable.x {
        ObservableX::SigmaZzPa => column(&|r| r.sigma_zz_pa * factor),
        // The time step scales as sqrt(m/k) while the trajectory per step
        // stays the same, so time at c·k is time at k over sqrt(c).
        ObservableX::TimeS => column(&|r| (r.time_s - first.time_s) / factor.sqrt()),
        ObservableX::Step => column(&|r| (r.step - first.step) as f64),
        ObservableX::Delta0 => column(&|r| r.delta0),
        ObservableX::AxialStrain => column(&strain),
    };
    let y = match observable.y {
        ObservableY::E => column(&|r| r.e),
        ObservableY::VolumetricStrain => column(&strain),
        ObservableY::SigmaZzPa => column(&|r| r.sigma_zz_pa * factor),
    };
    Curve {
        x,
        y,
        series: series
            .iter()
            .map(|(name, f)| (name.to_string(), column(f)))
            .collect::<BTreeMap<_, _>>(),
    }
}
