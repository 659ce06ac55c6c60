//! Prints a record's scan trace around given positions: `cargo run --release --example
//! scan_trace -- RECORD.csv 17.7 116.0 …` (each block's envelope peak and threshold per
//! side, within 2 m of each position), to see why a weld passes or misses the threshold.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((path, positions)) = args.split_first() else {
        eprintln!("usage: scan_trace RECORD.csv POSITION_M …");
        std::process::exit(2);
    };
    let rec = weldcheck_record::read_record(std::path::Path::new(path), &Default::default()).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let (events, trace, _) = weldcheck_detect::scan::scan_record(&rec, &Default::default(), weldcheck_detect::verdict::shipped_model().unwrap().matched_filters.as_ref()).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    for e in &events {
        println!("event at {:.2} m side {} over threshold {:.2}", e.position_m.unwrap_or(f64::NAN), e.side, e.over_threshold);
    }
    for p in positions {
        let p: f64 = p.parse().expect("a position in m");
        println!("-- {p} m");
        for t in trace.iter().filter(|t| (t.position_m - p).abs() <= 2.0) {
            println!(
                "{:8.2} m  L {:8.2} / thr {:8.2}   R {:8.2} / thr {:8.2}   z {:6.2} / thr {:6.2}",
                t.position_m, t.envelope[0], t.threshold[0], t.envelope[1], t.threshold[1], t.matched, t.matched_threshold
            );
        }
    }
}
