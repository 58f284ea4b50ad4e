//! One run of a worker model as the criterion's curve, shared by the DEM and the
//! plain-sphere simulators (and compiled into the plain-sphere suite example beside them).

use smectite_calib::SimCurve;
use smectite_discover::Variant;
use smectite_worker::model::{Model, RunContext, RunInput};
use tokio_util::sync::CancellationToken;

/// One run of a worker model as the criterion's curve; a failed run is reported and `None`.
pub fn run_curve(
    model: &dyn Model,
    input: &RunInput,
    threads: usize,
    variant: Variant<'_>,
) -> Option<SimCurve> {
    let ctx = RunContext {
        cancel: CancellationToken::new(),
        threads,
    };
    match model.run(input, &ctx) {
        Ok(out) => Some(SimCurve {
            x: out.curve.x,
            y: out.curve.y,
        }),
        Err(e) => {
            eprintln!(
                "run of `{}` (seed {}) failed: {e}",
                variant.label(),
                input.seed
            );
            None
        }
    }
}
