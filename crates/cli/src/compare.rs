//! `smectite compare`: the uniaxial stage of one or more run folders against
//! the measured points of their pore fluids (thesis §4.3: the void-ratio
//! errors at the measured stresses, as simulated and rescaled through the
//! first point), written as `comparison.md`, `comparison.csv` and
//! `uniaxial_vs_data.svg`.

mod figure;
mod tables;

use anyhow::{Context, bail};
use clap::Args;
use smectite_dem::analysis::oedometer::{
    CompareError, Comparison, Estimate, MeasuredData, MeasuredPoint, compare, estimate,
};
use smectite_dem::protocol::ProtocolJob;
use smectite_dem::protocol::curve::Curve;
use std::path::{Path, PathBuf};

/// Arguments of `smectite compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// A run folder and the fluid of the data file it is compared with
    /// (repeatable): DIR holds `curve.csv` with a `uniaxial` stage, and
    /// `job.json` if the implied k1 is wanted (`smectite simulate` writes both).
    #[arg(long = "run", value_name = "FLUID=DIR", required = true)]
    runs: Vec<String>,
    /// The measured points: CSV with columns fluid,sigma_v_kpa,e (others ignored),
    /// e.g. ../shared/data/febex/oedometer_febex.csv.
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Output folder for comparison.md, comparison.csv and uniaxial_vs_data.svg.
    #[arg(long, value_name = "OUTDIR")]
    out: PathBuf,
    /// Half-width in e of the window around the first point's void ratio over
    /// which the uniaxial σ_zz is averaged into σ_res.
    #[arg(long, default_value_t = 0.02)]
    anchor_window: f64,
    /// Also rescale every run with the factor of this fluid's run (thesis
    /// §4.4: the saline sample keeps the stiffness calibrated on water); the
    /// figure then draws every run with that factor.
    #[arg(long, value_name = "FLUID")]
    factor_from: Option<String>,
}

/// Every run rescaled with one run's factor.
#[derive(Clone, Debug)]
pub(crate) struct CommonRescaling {
    /// The fluid whose run gave the factor.
    pub fluid: String,
    /// Its σ_ref/σ_res.
    pub factor: f64,
}

impl CommonRescaling {
    /// `point` of `run` with every simulated stress times the common factor.
    pub fn estimate(&self, run: &RunComparison, point: &MeasuredPoint) -> Option<Estimate> {
        estimate(&run.curve, point, self.factor)
    }
}

/// One run folder compared with its fluid's points.
pub(crate) struct RunComparison {
    /// The fluid name of the data file.
    pub fluid: String,
    /// The run folder.
    pub dir: PathBuf,
    /// Its curve.
    pub curve: Curve,
    /// k1 of its job [N/m], when the folder holds `job.json`.
    pub k1: Option<f64>,
    /// The comparison.
    pub comparison: Comparison,
}

/// Runs the command.
pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let data = read_data(&args.data)?;
    let runs = args
        .runs
        .iter()
        .map(|item| load_run(item, &data, args.anchor_window))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let common = match &args.factor_from {
        Some(fluid) => Some(common_factor(&runs, fluid)?),
        None => None,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating --out {}", args.out.display()))?;
    let markdown = tables::markdown(&runs, common.as_ref(), &args.data, args.anchor_window);
    let write = |name: &str, text: &str| -> anyhow::Result<PathBuf> {
        let path = args.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        Ok(path)
    };
    let files = [
        write("comparison.md", &markdown)?,
        write("comparison.csv", &tables::csv(&runs, common.as_ref()))?,
        figure::write(
            &runs,
            common.as_ref(),
            &args.out.join("uniaxial_vs_data.svg"),
        )?,
    ];
    print!("{markdown}");
    for f in &files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

fn read_data(path: &Path) -> anyhow::Result<MeasuredData> {
    let file =
        std::fs::File::open(path).with_context(|| format!("reading --data {}", path.display()))?;
    MeasuredData::read_csv(std::io::BufReader::new(file))
        .with_context(|| format!("--data {}", path.display()))
}

/// One `--run FLUID=DIR`: its curve, its job's k1 and the comparison.
fn load_run(item: &str, data: &MeasuredData, anchor_window: f64) -> anyhow::Result<RunComparison> {
    let Some((fluid, dir)) = item.split_once('=') else {
        bail!("--run {item}: expected FLUID=DIR");
    };
    let Some(points) = data.fluid(fluid) else {
        bail!(
            "--run {item}: fluid `{fluid}` is not in the data file; its fluids are {}",
            data.fluid_names().join(", ")
        );
    };
    let dir = PathBuf::from(dir);
    let path = dir.join("curve.csv");
    if !path.is_file() {
        bail!(
            "--run {item}: {} not found; expected a run folder holding curve.csv",
            path.display()
        );
    }
    let file = std::fs::File::open(&path).with_context(|| format!("reading {}", path.display()))?;
    let curve = Curve::read_csv(std::io::BufReader::new(file))
        .with_context(|| format!("--run {item}: {} is not a curve", path.display()))?;
    let comparison = compare(&curve, points, anchor_window).map_err(|e| match e {
        CompareError::BadWindow(_) => anyhow::anyhow!("--anchor-window: {e}"),
        _ => anyhow::anyhow!("--run {item}: {}: {e}", path.display()),
    })?;
    Ok(RunComparison {
        fluid: fluid.to_string(),
        k1: job_k1(&dir),
        dir,
        curve,
        comparison,
    })
}

/// The factor of `fluid`'s run, for every run (`--factor-from`).
fn common_factor(runs: &[RunComparison], fluid: &str) -> anyhow::Result<CommonRescaling> {
    let Some(source) = runs.iter().find(|r| r.fluid == fluid) else {
        bail!("--factor-from {fluid}: no --run of that fluid");
    };
    let Some(r) = source.comparison.rescaling else {
        bail!(
            "--factor-from {fluid}: its run {} has no uniaxial stress near its first point, so no factor",
            source.dir.display()
        );
    };
    Ok(CommonRescaling {
        fluid: fluid.to_string(),
        factor: r.factor,
    })
}

/// k1 of the job in `dir/job.json`; `None` (with a note on stderr if the
/// file exists but does not parse) otherwise.
fn job_k1(dir: &Path) -> Option<f64> {
    let path = dir.join("job.json");
    let text = std::fs::read_to_string(&path).ok()?;
    match serde_json::from_str::<ProtocolJob>(&text) {
        Ok(job) => Some(job.parameters.k1()),
        Err(e) => {
            eprintln!(
                "note: {} is not a job file ({e}); the implied k1 is left out",
                path.display()
            );
            None
        }
    }
}
