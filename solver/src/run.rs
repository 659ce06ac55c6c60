//! One pass: build the system, solve the static start, integrate, and report.

use std::time::Instant;

use weldcheck_record::Record;

use crate::error::SolverError;
use crate::integrate;
use crate::output::{SideSummary, Summary, decimate};
use crate::params::ValidParams;
use crate::system::System;
use crate::work::Work;

/// The result of one pass.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub params: ValidParams,
    pub summary: Summary,
    /// Output sample times, s, from the start of rolling.
    pub time_s: Vec<f64>,
    /// Axle-box acceleration at the output rate, m/s², upward positive, [left, right].
    pub aba: [Vec<f64>; 2],
    /// Contact force at the output rate, N, [left, right].
    pub force_n: [Vec<f64>; 2],
    /// Static wheel load, N, [left, right].
    pub static_force_n: [f64; 2],
    /// Time at which the wheels pass the weld centre, s.
    pub weld_time_s: f64,
}

/// Runs one pass.
pub fn simulate(p: &ValidParams) -> Result<Simulation, SolverError> {
    let started = Instant::now();
    let sys = System::new(p)?;
    // Refused before anything is solved when it would run too long or too large.
    let work = Work::of(&sys, p)?;
    work.check()?;
    let st = sys.static_state()?;
    let (h, factor) = (work.step_s, work.factor as usize);
    let period = 1.0 / p.numerics.sample_rate_hz;
    let hist = integrate::run(&sys, st.x, h, work.steps as usize)?;

    let aba = [decimate(&hist.aba[0], factor), decimate(&hist.aba[1], factor)];
    let force_n = [decimate(&hist.force_n[0], factor), decimate(&hist.force_n[1], factor)];
    let time_s = (0..aba[0].len()).map(|i| i as f64 * period).collect();
    let summary = Summary {
        left: SideSummary::of(&hist.aba[0], &hist.force_n[0]),
        right: SideSummary::of(&hist.aba[1], &hist.force_n[1]),
        dt_s: h,
        element_length_m: sys.track.fine_element_m,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    Ok(Simulation {
        params: p.clone(),
        summary,
        time_s,
        aba,
        force_n,
        static_force_n: st.force_n,
        weld_time_s: p.start_before_weld_m / p.speed_ms(),
    })
}

impl Simulation {
    /// The pass as a weldcheck record, with every parameter in its header.
    pub fn to_record(&self) -> Record {
        let mut r = Record::new(self.time_s.clone());
        r.set_meta("source", "weldcheck simulate");
        r.set_meta("speed_kmh", self.params.speed_kmh);
        r.set_meta("units", "m/s^2");
        r.set_meta("wheel_load_kn", self.params.vehicle.static_wheel_load_kn());
        r.set_meta("weld_time_s", format!("{:.8}", self.weld_time_s));
        r.set_meta("dt_s", format!("{:e}", self.summary.dt_s));
        r.set_meta("element_length_m", self.summary.element_length_m);
        let value = serde_json::to_value(self.params.get()).expect("parameters serialize");
        flatten("", &value, &mut |k, v| r.set_meta(format!("param.{k}"), v));
        r.aba_left = Some(self.aba[0].clone());
        r.aba_right = Some(self.aba[1].clone());
        r.force_left_kn = Some(self.force_n[0].iter().map(|f| f * 1e-3).collect());
        r.force_right_kn = Some(self.force_n[1].iter().map(|f| f * 1e-3).collect());
        r.speed_kmh = Some(self.params.speed_kmh);
        r
    }
}

/// Dotted keys for a JSON tree; arrays of numbers stay one compact JSON value.
pub(crate) fn flatten(prefix: &str, v: &serde_json::Value, put: &mut dyn FnMut(String, String)) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, v) in m {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&key, v, put);
            }
        }
        serde_json::Value::Null => put(prefix.to_string(), "none".into()),
        serde_json::Value::String(s) => put(prefix.to_string(), s.clone()),
        other => put(prefix.to_string(), other.to_string()),
    }
}
