//! `weldcheck simulate`: one solver run, written as a record and summarised; with `--welds` (or
//! a config's `[[welds]]`) a whole run with many welds ([`run`]).

pub mod run;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use weldcheck_solver::params::Profile;
use weldcheck_solver::{ParamError, RunParams, SolverError, WheelsetError, simulate};

use weldcheck_report::Caption;

use crate::error::CliError;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Whole parameter file (TOML, or JSON by a .json extension); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Train speed, km/h.
    #[arg(long, value_name = "KMH")]
    pub speed: Option<f64>,
    /// Weld height on both rails, mm: + convex (proud), − concave (sunk), 0 smooth.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub weld: Option<f64>,
    /// Weld height on the left rail, mm (signed).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub left_weld: Option<f64>,
    /// Weld height on the right rail, mm (signed).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub right_weld: Option<f64>,
    /// Weld length λ on both rails, m (default 0.1).
    #[arg(long, value_name = "M")]
    pub wavelength: Option<f64>,
    /// Weld length λ on the left rail, m (overrides --wavelength there).
    #[arg(long, value_name = "M")]
    pub left_wavelength: Option<f64>,
    /// Weld length λ on the right rail, m (overrides --wavelength there).
    #[arg(long, value_name = "M")]
    pub right_wavelength: Option<f64>,
    /// Distance of the weld centre from the nearest sleeper centre, m (0 = over a sleeper).
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub weld_position: Option<f64>,
    /// Fastener stiffness per rail seat, MN/m.
    #[arg(long, value_name = "MN_PER_M")]
    pub fastener_stiffness: Option<f64>,
    /// Measured weld profile for both rails: CSV of position (m, from the weld centre) and
    /// height (mm, + proud); replaces the cosine weld.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,
    /// Measured weld profile for the left rail (as --profile; overrides it there).
    #[arg(long, value_name = "FILE")]
    pub left_profile: Option<PathBuf>,
    /// Measured weld profile for the right rail (as --profile; overrides it there).
    #[arg(long, value_name = "FILE")]
    pub right_profile: Option<PathBuf>,
    /// Upper bound on the integration step, s (the step used divides the output period).
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Rail element length near the wheel's path, m.
    #[arg(long, value_name = "M")]
    pub element_length: Option<f64>,
    /// Rigid wheelset (the limit case that checks the elastic one).
    #[arg(long)]
    pub rigid_wheelset: bool,
    /// Sample rate of the written record, Hz: 1900 to 52 500 with --out (what the record reader
    /// accepts; the solver alone runs at 1 to 200 kHz).
    #[arg(long, value_name = "HZ")]
    pub sample_rate: Option<f64>,
    /// Write the record (CSV with every parameter in its header).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Print the resolved parameters (defaults, config file and flags) as TOML and exit: a
    /// starting point for `--config`.
    #[arg(long)]
    pub print_config: bool,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Draw the run's report (ABA, contact force, spectra, spectrograms) as a PNG.
    #[arg(long, value_name = "FILE.png")]
    pub png: Option<std::path::PathBuf>,
    /// A whole run instead of one weld: a CSV of welds `position_m,rail,height_mm,wavelength_m`
    /// (rail left, right or both; positions in m from the start of the run, where the record's
    /// first sample is). Needs --run-length (or `run_length_m` in --config).
    #[arg(long, value_name = "WELDS.csv")]
    pub welds: Option<PathBuf>,
    /// Length of a whole run, m (from the wheel at 0 m, the record's first sample; the wheel
    /// rolls `numerics.run_up_s`, 0.15 s, before it, so the record starts in steady rolling).
    #[arg(long, value_name = "M")]
    pub run_length: Option<f64>,
    /// Add background rail roughness to a run: the ISO 3095 limit spectrum `generate` draws,
    /// one draw per rail from --seed.
    #[arg(long, requires = "seed")]
    pub roughness: bool,
    /// Seed of the run's roughness (with --roughness).
    #[arg(long, value_parser = crate::commands::values::whole_u64, requires = "roughness")]
    pub seed: Option<u64>,
}

/// The run's parameters: the config file (or defaults), then each flag given.
pub fn resolve(args: &Args) -> Result<RunParams, CliError> {
    let p = match &args.config {
        Some(path) => read_config(path)?,
        None => RunParams::default(),
    };
    apply_flags(args, p)
}

/// The flags given, over the parameters `p`.
fn apply_flags(args: &Args, mut p: RunParams) -> Result<RunParams, CliError> {
    let set = |dst: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *dst = v;
        }
    };
    set(&mut p.speed_kmh, args.speed);
    set(&mut p.left.weld_mm, args.weld);
    set(&mut p.right.weld_mm, args.weld);
    set(&mut p.left.weld_mm, args.left_weld);
    set(&mut p.right.weld_mm, args.right_weld);
    set(&mut p.left.wavelength_m, args.wavelength);
    set(&mut p.right.wavelength_m, args.wavelength);
    set(&mut p.left.wavelength_m, args.left_wavelength);
    set(&mut p.right.wavelength_m, args.right_wavelength);
    set(&mut p.weld_position_m, args.weld_position);
    if let Some(k) = args.fastener_stiffness {
        p.track.fastener_stiffness_n_per_m = k * 1e6;
    }
    if let Some(path) = &args.profile {
        let prof = read_profile(path)?;
        p.left.measured = Some(prof.clone());
        p.right.measured = Some(prof);
    }
    if let Some(path) = &args.left_profile {
        p.left.measured = Some(read_profile(path)?);
    }
    if let Some(path) = &args.right_profile {
        p.right.measured = Some(read_profile(path)?);
    }
    if args.dt.is_some() {
        p.numerics.dt_s = args.dt;
    }
    set(&mut p.numerics.element_length_m, args.element_length);
    set(&mut p.numerics.sample_rate_hz, args.sample_rate);
    if args.rigid_wheelset {
        p.vehicle.elastic = false;
    }
    Ok(p)
}

/// Where the value of parameter `name` came from, as a message prefix: the flag that set it
/// (with its value, or the profile file), else the config file; `None` for the defaults.
fn origin(args: &Args, name: &str) -> Option<String> {
    let flag = |flag: &str, v: Option<f64>| v.map(|v| format!("--{flag} {v}"));
    let file = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
    let from_flag = match name.split(' ').next().unwrap_or(name) {
        "speed_kmh" => flag("speed", args.speed),
        "left.weld_mm" => flag("left-weld", args.left_weld).or(flag("weld", args.weld)),
        "right.weld_mm" => flag("right-weld", args.right_weld).or(flag("weld", args.weld)),
        "left.wavelength_m" => flag("left-wavelength", args.left_wavelength).or(flag("wavelength", args.wavelength)),
        "right.wavelength_m" => flag("right-wavelength", args.right_wavelength).or(flag("wavelength", args.wavelength)),
        "weld_position_m" => flag("weld-position", args.weld_position),
        "track.fastener_stiffness_n_per_m" => flag("fastener-stiffness", args.fastener_stiffness),
        "left.measured" => file(&args.left_profile).or(file(&args.profile)),
        "right.measured" => file(&args.right_profile).or(file(&args.profile)),
        "numerics.dt_s" => flag("dt", args.dt),
        "numerics.element_length_m" => flag("element-length", args.element_length),
        "numerics.sample_rate_hz" => flag("sample-rate", args.sample_rate),
        _ => None,
    };
    from_flag.or_else(|| file(&args.config))
}

/// With `--out`, a sample rate the record reader accepts (1900 Hz – 52.5 kHz): the solver
/// runs at others, but a record written at them would not read back, so it is refused before
/// the solve, naming where the rate came from.
fn check_record_rate(args: &Args, rate_hz: f64) -> Result<(), CliError> {
    use weldcheck_record::{MAX_ACCEPTED_SAMPLE_RATE_HZ as HI, MIN_ACCEPTED_SAMPLE_RATE_HZ as LO};
    if args.out.is_none() || (LO..=HI).contains(&rate_hz) {
        return Ok(());
    }
    // A flag names itself; a config file names its key, as its other errors do.
    let from = match origin(args, "numerics.sample_rate_hz") {
        Some(flag) if args.sample_rate.is_some() => flag,
        Some(file) => format!("{file}: numerics.sample_rate_hz = {rate_hz} Hz"),
        None => format!("numerics.sample_rate_hz = {rate_hz} Hz"),
    };
    Err(CliError::Usage(format!("{from}: a record is written at {LO:.0} to {HI:.0} Hz (what the reader accepts), not {rate_hz} Hz")))
}

/// A parameter error as one line that names where the value came from.
fn param_error(args: &Args, e: ParamError) -> CliError {
    match e.name().and_then(|name| origin(args, name)) {
        Some(from) => CliError::Usage(format!("{from}: {}", e.detail())),
        None => CliError::Usage(e.to_string()),
    }
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    // A config with a run's keys is read as a run's; any other as before.
    let run_config = match &args.config {
        Some(path) if run::config_has_run(path) => Some(run::read_run_config(path)?),
        _ => None,
    };
    let is_run = args.welds.is_some()
        || args.run_length.is_some()
        || run_config.as_ref().is_some_and(|(_, r)| !r.welds.is_empty() || r.run_length_m.is_some());
    if is_run {
        // A config without a run's keys still sets the run's system and numerics.
        let (base, config) = match (run_config, &args.config) {
            (Some(read), _) => read,
            (None, Some(path)) => run::read_run_config(path)?,
            (None, None) => Default::default(),
        };
        return whole_run(&args, base, config);
    }
    if args.roughness {
        return Err(CliError::Usage("--roughness is for a whole run: give --welds and --run-length".into()));
    }
    let params = resolve(&args)?.validate().map_err(|e| param_error(&args, e))?;
    check_record_rate(&args, params.numerics.sample_rate_hz)?;
    if args.print_config {
        print!("{}", toml::to_string(params.get())?);
        return Ok(ExitCode::SUCCESS);
    }
    // Checked before the solver runs: a wrong --png no longer fails after the record (written
    // first) has replaced the file at --out.
    if let Some(out) = &args.out {
        crate::report::check_out_file(out, "--out", "record")?;
    }
    if let Some(png) = &args.png {
        crate::report::check_png_file(png, "--png")?;
    }
    let sim = simulate(&params).map_err(|e| match e {
        SolverError::Param(e) => param_error(&args, e),
        SolverError::Wheelset(w) => match origin(&args, WheelsetError::PARAMETER) {
            Some(from) => CliError::Usage(format!("{from}: {w}")),
            None => SolverError::Wheelset(w).into(),
        },
        e => CliError::from(e),
    })?;
    let record = sim.to_record();
    if args.out.is_some() && record.len() < weldcheck_record::MIN_SAMPLES {
        return Err(CliError::Usage(format!(
            "--sample-rate {} Hz gives {} samples over the {:.1} ms pass; a record needs at least {}: raise --sample-rate or lengthen the pass (end_after_weld_m in --config)",
            params.numerics.sample_rate_hz,
            record.len(),
            1e3 * record.time_s.last().copied().unwrap_or(0.0),
            weldcheck_record::MIN_SAMPLES
        )));
    }
    if let Some(out) = &args.out {
        weldcheck_record::write_record(out, &record)?;
    }
    let s = &sim.summary;
    if let Some(png) = &args.png {
        let mut caption = Caption::new(format!(
            "weldcheck simulate: {} km/h, left weld {:+.3} mm / {:.3} m, right weld {:+.3} mm / {:.3} m",
            params.speed_kmh, params.left.weld_mm, params.left.wavelength_m, params.right.weld_mm, params.right.wavelength_m
        ));
        // The solver's own force and peaks, over the whole pass (the impact and the ringing
        // after it), not an estimate.
        caption.lines.push(format!(
            "Solver's max contact force left {:.1} kN, right {:.1} kN (limit {} kN); over the whole pass, max up ABA left {:.1}, right {:.1} m/s², max down ABA left {:.1}, right {:.1} m/s²",
            s.left.max_force_kn, s.right.max_force_kn, weldcheck_assess::study::FORCE_LIMIT_KN, s.left.max_up_aba, s.right.max_up_aba, s.left.max_down_aba, s.right.max_down_aba
        ));
        caption.lines.push(format!("integration step {:.3e} s, rail elements {:.4} m; weld passed at {:.4} s (shaded: from 5 cm before its centre to 30 cm after)", s.dt_s, s.element_length_m, sim.weld_time_s));
        let half_window = 0.3 / params.speed_ms();
        let windows = vec![(sim.weld_time_s - 0.05 / params.speed_ms(), sim.weld_time_s + half_window)];
        crate::report::write_record_png(png, &crate::report::record_report(&record, windows, caption))?;
    }
    if args.json {
        println!("{}", serde_json::to_string(s).expect("summary serializes"));
    } else {
        println!("weldcheck simulate: {} km/h, dt {:.3e} s, rail elements {:.4} m, {:.3} s", params.speed_kmh, s.dt_s, s.element_length_m, s.wall_time_s);
        for (name, side) in [("left", &s.left), ("right", &s.right)] {
            println!(
                "  {name:5}  max force {:8.2} kN   min force {:7.2} kN   max up ABA {:8.2} m/s²   max down ABA {:8.2} m/s²",
                side.max_force_kn, side.min_force_kn, side.max_up_aba, side.max_down_aba
            );
        }
        if let Some(out) = &args.out {
            println!("  record written to {}", out.display());
            print_record_peaks(&record, s);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The written record's own peaks, where they fall short of the solver's (above: its peaks at
/// every integration step) by more than 1 %: the record holds the solver's output low-passed
/// and sampled at its rate, and at 2 kHz an impact spans a few samples, so its columns read
/// less than the solver did.
fn print_record_peaks(record: &weldcheck_record::Record, s: &weldcheck_solver::Summary) {
    use weldcheck_record::Side;
    let max = |x: Option<&[f64]>| x.map_or(f64::NAN, |x| x.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let rows: Vec<(Side, f64, f64, &weldcheck_solver::SideSummary)> = Side::BOTH.into_iter().zip([&s.left, &s.right]).map(|(side, sum)| (side, max(record.force_kn(side)), max(record.aba(side)), sum)).collect();
    if rows.iter().all(|(_, f, a, sum)| !(f < &(0.99 * sum.max_force_kn)) && !(a < &(0.99 * sum.max_up_aba))) {
        return;
    }
    println!("  the record's columns, at {:.0} Hz (low-passed and sampled), peak lower than the solver did at every step:", record.sample_rate_hz());
    for (side, f, a, _) in rows {
        println!("  {:5}  max force {f:8.2} kN   max up ABA {a:8.2} m/s²", side.as_str());
    }
}

/// The single-weld flags, refused in a whole run (its welds come from --welds or the config).
fn single_weld_flags(args: &Args) -> Vec<&'static str> {
    let mut given = Vec::new();
    let num = [
        ("--weld", args.weld),
        ("--left-weld", args.left_weld),
        ("--right-weld", args.right_weld),
        ("--wavelength", args.wavelength),
        ("--left-wavelength", args.left_wavelength),
        ("--right-wavelength", args.right_wavelength),
        ("--weld-position", args.weld_position),
    ];
    given.extend(num.iter().filter(|(_, v)| v.is_some()).map(|(n, _)| *n));
    let files = [("--profile", &args.profile), ("--left-profile", &args.left_profile), ("--right-profile", &args.right_profile)];
    given.extend(files.iter().filter(|(_, v)| v.is_some()).map(|(n, _)| *n));
    given
}

/// `simulate` of a whole run: the welds from --welds or the config, the record streamed.
fn whole_run(args: &Args, base: RunParams, config: run::RunConfig) -> Result<ExitCode, CliError> {
    if let Some(flag) = single_weld_flags(args).first() {
        return Err(CliError::Usage(format!("{flag} sets the single weld of a pass; a run's welds come from --welds (or `[[welds]]` in --config)")));
    }
    if args.png.is_some() {
        return Err(CliError::Usage("--png draws a single pass; a run's record (--out) can be drawn with `weldcheck assess --png`".into()));
    }
    let params = apply_flags(args, base)?.validate().map_err(|e| param_error(args, e))?;
    check_record_rate(args, params.numerics.sample_rate_hz)?;
    let (welds, origin) = match (&args.welds, &args.config) {
        (Some(path), _) => {
            if !config.welds.is_empty() {
                return Err(CliError::Usage(format!("--welds {} and `[[welds]]` in --config: give the welds once", path.display())));
            }
            let (welds, lines) = run::read_welds(path)?;
            (welds, run::WeldOrigin::File { path: path.clone(), lines })
        }
        (None, Some(config_path)) if !config.welds.is_empty() => (config.welds, run::WeldOrigin::Config(config_path.clone())),
        _ => (Vec::new(), run::WeldOrigin::None),
    };
    let source = run::WeldSource { welds: origin, length: if args.run_length.is_some() { None } else { args.config.clone() } };
    let length_m = args.run_length.or(config.run_length_m).ok_or_else(|| {
        CliError::Usage("a run needs its length: --run-length M (or `run_length_m` in --config)".into())
    })?;
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(CliError::Usage(format!("--run-length {length_m}: expected a length in metres above 0")));
    }
    let roughness = match (args.roughness, args.seed) {
        (true, Some(seed)) => run::run_roughness(&params, seed, 0, length_m),
        _ => [None, None],
    };
    let spec = weldcheck_solver::RunSpec { length_m, welds, roughness };
    let plan = run::checked_plan(&params, &spec, &source)?;
    if args.print_config {
        print!("{}", toml::to_string(params.get())?);
        return Ok(ExitCode::SUCCESS);
    }
    if args.out.is_some() && (plan.outputs as usize + 1) < weldcheck_record::MIN_SAMPLES {
        return Err(CliError::Usage(format!(
            "--run-length {length_m} m gives {} samples; a record needs at least {}: lengthen the run or raise --sample-rate",
            plan.outputs + 1,
            weldcheck_record::MIN_SAMPLES
        )));
    }
    let mut header = weldcheck_solver::window::run_header(&params, &plan, &spec);
    if let Some(path) = &args.welds {
        header.set_meta("run.welds_file", path.display());
    }
    if let (true, Some(seed)) = (args.roughness, args.seed) {
        header.set_meta("run.roughness_seed", seed);
    }
    let summary = run::stream_run(&params, &spec, &source, &header, args.out.as_deref(), &mut |_| {})?;
    if args.json {
        println!("{}", serde_json::to_string(&summary).expect("summary serializes"));
        return Ok(ExitCode::SUCCESS);
    }
    let s = &summary.whole;
    println!(
        "weldcheck simulate: run of {} m at {} km/h, {} welds, dt {:.3e} s, rail elements {:.4} m, window {} dofs, {:.3} s",
        summary.length_m,
        params.speed_kmh,
        summary.welds.len(),
        s.dt_s,
        s.element_length_m,
        summary.window_dofs,
        s.wall_time_s
    );
    println!("  {:>10} {:>5} {:>9} {:>6}   {:>14} {:>14}   {:>14} {:>14}", "position_m", "rail", "height_mm", "λ_m", "force L/R kN", "", "up ABA L/R", "");
    for w in &summary.welds {
        println!(
            "  {:>10.3} {:>5} {:>+9.3} {:>6.3}   {:>14.2} {:>14.2}   {:>14.2} {:>14.2}",
            w.weld.position_m, w.weld.rail.as_str(), w.weld.height_mm, w.weld.wavelength_m, w.left.max_force_kn, w.right.max_force_kn, w.left.max_up_aba, w.right.max_up_aba
        );
    }
    for (name, side) in [("left", &s.left), ("right", &s.right)] {
        println!(
            "  {name:5} whole run: max force {:8.2} kN   min force {:7.2} kN   max up ABA {:8.2} m/s²   max down ABA {:8.2} m/s²",
            side.max_force_kn, side.min_force_kn, side.max_up_aba, side.max_down_aba
        );
    }
    if let Some(out) = &args.out {
        println!("  record written to {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// A parameter file read and checked once, before anything is made from it: a bad file fails
/// here, naming its parameter.
pub fn read_valid_config(path: &Path) -> Result<RunParams, CliError> {
    let base = read_config(path)?;
    base.clone().validate().map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?;
    Ok(base)
}

/// A whole parameter file: JSON by its extension, else TOML.
pub fn read_config(path: &Path) -> Result<RunParams, CliError> {
    let text = std::fs::read_to_string(path).map_err(CliError::io(path, "cannot read"))?;
    let is_json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if is_json {
        serde_json::from_str(&text).map_err(|source| CliError::ConfigJson { path: path.to_path_buf(), source })
    } else {
        toml::from_str(&text).map_err(|source| CliError::ConfigToml { path: path.to_path_buf(), source })
    }
}

/// A measured weld profile: two numeric columns (position m, height mm), comma separated; an
/// optional header row and `#` comment lines.
pub fn read_profile(path: &Path) -> Result<Profile, CliError> {
    let text = std::fs::read_to_string(path).map_err(CliError::io(path, "cannot read"))?;
    let mut position_m = Vec::new();
    let mut height_mm = Vec::new();
    for (i, line) in text.trim_start_matches('\u{feff}').lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(|f| f.trim().trim_matches('"')).collect();
        let nums: Vec<Option<f64>> = fields.iter().map(|f| f.parse::<f64>().ok().filter(|v| v.is_finite())).collect();
        if position_m.is_empty() && nums.iter().all(Option::is_none) {
            // A header names the columns in their units, or it could be read in others.
            let names: Vec<String> = fields.iter().map(|f| f.to_ascii_lowercase()).collect();
            if names != ["position_m", "height_mm"] {
                return Err(CliError::file(path, format!("line {}: header `{line}`: expected `position_m,height_mm` (position in m from the weld centre, height in mm; or no header)", i + 1)));
            }
            continue;
        }
        match nums.as_slice() {
            [Some(x), Some(h)] => {
                position_m.push(*x);
                height_mm.push(*h);
            }
            _ => {
                return Err(CliError::file(
                    path,
                    format!("line {}: expected two numbers `position_m,height_mm`, found `{line}`", i + 1),
                ));
            }
        }
    }
    if position_m.len() < 2 {
        return Err(CliError::file(path, "expected at least two rows of `position_m,height_mm`"));
    }
    Ok(Profile { position_m, height_mm })
}
