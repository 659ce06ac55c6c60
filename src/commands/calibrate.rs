//! `weldcheck calibrate`: solver sweeps → master line, critical-speed law → calibration file.

use std::path::PathBuf;
use std::process::ExitCode;

use weldcheck_assess::calibration::{CalibrateOptions, calibrate};

use crate::error::CliError;
use crate::progress::Progress;

mod spread;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Where to write the calibration (JSON).
    #[arg(long, value_name = "FILE", default_value = "calibration.json")]
    pub out: PathBuf,
    /// Vertical wheel–rail force limit, kN.
    #[arg(long, value_name = "KN", default_value_t = weldcheck_assess::study::FORCE_LIMIT_KN)]
    pub force_limit: f64,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", value_parser = crate::commands::values::whole_usize)]
    pub jobs: Option<usize>,
    /// Draw the calibration's report (master line with its band and limits, the downward-ABA
    /// comparison, the critical-speed curve beside the study's law) as a PNG.
    #[arg(long, value_name = "FILE.png")]
    pub png: Option<PathBuf>,
    /// The system to calibrate: a parameter file (TOML, or JSON by a .json extension, as for
    /// `simulate --config`; `simulate --print-config` writes a starting point) with your
    /// vehicle and track. The sweeps set the welds and speeds; everything else is the file's.
    /// Default: the shipped system.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Records of the spread sweep: drawn as `weldcheck generate` draws them (vehicle, track,
    /// load, roughness, sensor, sample rate, clips), each weld rail read with its true class's
    /// relation against the solver's force; per speed band the 95 % quantile of the error
    /// widens `assess`'s force interval. 0: none (the interval is the relations' own).
    #[arg(long, value_name = "N", default_value_t = spread::SPREAD_RECORDS)]
    pub spread_records: usize,
    /// The spread sweep's seed.
    #[arg(long, value_name = "SEED", default_value_t = spread::SPREAD_SEED)]
    pub spread_seed: u64,
    /// Draw the spread sweep's records on the calibrated system itself (only the load,
    /// fastener stiffness, welds, rails and sensor drawn): for a calibration of your own
    /// vehicle and track (`--config`), whose other parameters are then known.
    #[arg(long)]
    pub spread_fixed_system: bool,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if !(args.force_limit.is_finite() && args.force_limit > 0.0) {
        return Err(CliError::Usage(format!("--force-limit {}: expected a positive number of kN", args.force_limit)));
    }
    // Checked before the sweep, so a wrong path costs a second, not the sweep.
    crate::report::check_out_file(&args.out, "--out", "calibration")?;
    if let Some(png) = &args.png {
        crate::report::check_png_file(png, "--png")?;
    }
    let base = match &args.config {
        Some(path) => crate::commands::simulate::read_valid_config(path)?,
        None => weldcheck_solver::RunParams::default(),
    };
    let opts = CalibrateOptions { force_limit_kn: args.force_limit, base, ..CalibrateOptions::default() };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    // A bar on a terminal, a plain line every few seconds in a log.
    let progress = Progress::new("calibrate", "runs");
    let report = |name: &str, done: usize, total: usize| progress.set(name, done as u64, total as u64);
    let mut cal = pool.install(|| calibrate(&opts, &report))?;
    if args.spread_records > 0 {
        let done = std::sync::atomic::AtomicUsize::new(0);
        let tick = |total: usize| report("spread sweep", done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1, total);
        let (def, points) = pool.install(|| spread::spread_sweep(args.spread_seed, args.spread_records, !args.spread_fixed_system, &opts.base, &tick))?;
        cal.set_spread(def, points)?;
    }
    progress.finish();
    weldcheck_record::write_atomic(&args.out, cal.to_json().as_bytes())?;
    if let Some(png) = &args.png {
        let title = format!("weldcheck calibrate: {} solver runs, force limit {} kN", cal.sweep.len() + cal.class_runs.len(), cal.force_limit_kn);
        crate::report::write_calibration_png(png, &crate::report::calibration_report(&cal, title, None))?;
    }

    let m = &cal.master_line;
    let md = &cal.master_line_down;
    let law = &cal.critical_speed_law;
    println!("calibration written to {}", args.out.display());
    if let Some(png) = &args.png {
        println!("report drawn to {}", png.display());
    }
    println!(
        "master line (max force vs max upward ABA): F = {:.2} kN + {:.4} kN/(m/s²)·ABA, R² {:.3}, residual sd {:.1} kN",
        m.intercept_kn, m.slope_kn_per_ms2, m.r2, m.residual_sd_kn
    );
    println!("  ABA limit at {} kN: {:.0} m/s² (study: about 220–280)", cal.force_limit_kn, m.aba_limit_ms2);
    println!("  against max downward ABA: R² {:.3}, residual sd {:.1} kN", md.r2, md.residual_sd_kn);
    println!(
        "force estimate (ABA table + force surface): cross-validated rms {:.1} kN over {} points",
        cal.estimator.cv_rms_kn, cal.estimator.cv_n
    );
    for c in &cal.critical_speeds {
        match c.speed_kmh {
            Some(v) => println!("  critical speed at δ {:.2} mm: {v:.1} km/h", c.delta_mm),
            None => println!("  critical speed at δ {:.2} mm: {} km/h", c.delta_mm, c.bound),
        }
    }
    println!(
        "critical-speed law v/{} = A·(δ/{} mm)^-B: A = {:.3} [{:.3}, {:.3}], B = {:.3} [{:.3}, {:.3}] ({:.0}% CI; study: A {}, B {})",
        law.v0_kmh, law.delta0_mm, law.a, law.a_ci.0, law.a_ci.1, law.b, law.b_ci.0, law.b_ci.1,
        cal.level * 100.0, cal.reference_law.a, cal.reference_law.b
    );
    if let Some(def) = &cal.class_sweep_definition {
        let rates: Vec<String> = def.rates_hz().iter().map(|r| format!("{r}")).collect();
        println!(
            "class sweep: {} runs: {} × δ {:?} mm × λ {:?} m × {:?} km/h, ABA at {} Hz",
            cal.class_runs.len(), def.classes.join(", "), def.deltas_mm, def.wavelengths_m, def.speeds_kmh, rates.join(", ")
        );
        for l in &cal.class_master_lines {
            println!(
                "  {} {:.0}–{:.0} km/h: F = {:.1} kN + {:.4} kN/(m/s²)·ABA, R² {:.3}, residual sd {:.1} kN, ABA {:.0}–{:.0} m/s²",
                l.class, l.speed_band_kmh.0, l.speed_band_kmh.1, l.intercept_kn, l.slope_kn_per_ms2, l.r2, l.residual_sd_kn, l.aba_range_ms2.0, l.aba_range_ms2.1
            );
        }
    }
    if let Some(s) = &cal.spread {
        let systems = if s.definition.drawn_systems { "drawn vehicles and tracks" } else { "this system" };
        println!(
            "spread sweep: {} records ({systems}, seed {}), {} rails drawn; the solver's force within read ×[lo, hi] for {:.0} % of them, load stated (load unknown):",
            s.definition.records, s.definition.seed, s.points.len(), cal.level * 100.0
        );
        for b in &s.bands {
            let f = |e: &weldcheck_assess::spread::LogError| {
                let (lo, hi) = e.factors();
                format!("×[{lo:.3}, {hi:.3}] rms {:.1} %", 100.0 * e.rms)
            };
            println!("  {:.0}–{:.0} km/h: {} rails, {} ({})", b.speed_band_kmh.0, b.speed_band_kmh.1, b.n, f(&b.load_stated), f(&b.load_unknown));
        }
    }
    Ok(ExitCode::SUCCESS)
}
