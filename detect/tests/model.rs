//! Model file: round trip, and a model of another schema is refused.

use weldcheck_detect::label::{Class, DefectSide, Label};
use weldcheck_detect::{Model, Sample, TrainOptions, feature_names};

fn samples() -> Vec<Sample> {
    let d = feature_names().len();
    let up = feature_names().iter().position(|n| n == "left.first_sign").unwrap();
    (0..40)
        .map(|i| {
            let convex = i % 2 == 0;
            let mut values = vec![1.0 + (i % 7) as f64; d];
            values[up] = if convex { 1.0 } else { -1.0 };
            let (class, sign) = if convex { (Class::Convex, 1.0) } else { (Class::Concave, -1.0) };
            Sample { values, label: Label { class, side: DefectSide::Both }, delta_mm: [0.2 * sign; 2], lambda_m: [0.1; 2] }
        })
        .collect()
}

#[test]
fn round_trip_predicts_and_other_schema_is_refused() {
    let m = Model::train(&samples(), &TrainOptions { class_rounds: 20, regression_rounds: 20, ..Default::default() }, "test").unwrap();
    let text = m.to_json();
    let back = Model::from_json(&text, std::path::Path::new("m.json")).unwrap();
    let s = samples();
    assert_eq!(back.predict(&s[0].values).label.class, Class::Convex);
    assert_eq!(back.predict(&s[1].values).label.class, Class::Concave);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["schema"]["version"] = serde_json::json!(99);
    let e = Model::from_json(&v.to_string(), std::path::Path::new("old.json")).unwrap_err().to_string();
    assert!(e.starts_with("old.json:") && e.contains("schema v99"), "{e}");
    let e = Model::from_json("{}", std::path::Path::new("x.json")).unwrap_err().to_string();
    assert!(e.contains("x.json") && e.contains("not a weldcheck-classifier"), "{e}");
}

#[test]
fn the_shipped_model_carries_its_matched_filters_and_a_damaged_filter_is_refused() {
    use weldcheck_detect::features::matched::{LAMBDA_EDGES_M, SPEED_EDGES_KMH, window_len};
    let text = include_str!("../../data/synthetic/classifier.json");
    let m = Model::from_json(text, std::path::Path::new("c.json")).unwrap();
    let bank = m.matched_filters.as_ref().expect("shipped model has matched filters");
    // One filter per speed band, sign and length band, each from hundreds of welds (the
    // fewest in the slowest speed band's shortest welds, the narrowest bands of the draws).
    assert_eq!(bank.filters.len(), (SPEED_EDGES_KMH.len() - 1) * 2 * (LAMBDA_EDGES_M.len() - 1));
    assert!(bank.filters.iter().all(|f| f.welds >= 300 && f.weights.len() == 2 * window_len()), "{:?}", bank.filters.iter().map(|f| f.welds).collect::<Vec<_>>());
    assert!(bank.shrinkage.iter().all(|s| *s > 0.0 && *s < 0.1), "{:?}", bank.shrinkage);
    // The joint fit's Gram matrix: 1 on its diagonal, symmetric, each band's own.
    let per_band = bank.filters.len() / (SPEED_EDGES_KMH.len() - 1);
    for (i, f) in bank.filters.iter().enumerate() {
        let (band, k) = (i / per_band, i % per_band);
        assert!((f.same_rail[k] - 1.0).abs() < 1e-9, "{i}");
        for (j, r) in f.same_rail.iter().enumerate() {
            assert!((r - bank.filters[band * per_band + j].same_rail[k]).abs() < 1e-9, "{i} {j}");
        }
        assert!(f.response_per_mm > 0.0);
    }
    let refused = |field: &str, value: serde_json::Value, says: &str| {
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        v["matched_filters"]["filters"][3][field] = value;
        let e = Model::from_json(&v.to_string(), std::path::Path::new("bad.json")).unwrap_err().to_string();
        assert!(e.starts_with("bad.json:") && e.contains(says), "{e}");
    };
    refused("weights", serde_json::json!([1.0, 2.0]), "matched filter 3 has 2 weights");
    refused("same_rail", serde_json::json!([1.0]), "matched filter 3 has 1 same-rail correlations");
    refused("response_per_mm", serde_json::json!(-1.0), "matched filter 3 has response -1 per mm");
}

#[test]
fn smooth_threshold_is_kept_and_chosen_from_out_of_fold_probabilities() {
    use weldcheck_detect::model::{choose_smooth_threshold, out_of_fold};
    let d = feature_names().len();
    let up = feature_names().iter().position(|n| n == "left.first_sign").unwrap();
    let mut s = samples();
    // Smooth records: first_sign 0.
    for i in 0..20 {
        let mut values = vec![1.0 + (i % 7) as f64; d];
        values[up] = 0.0;
        s.push(Sample { values, label: Label { class: Class::Smooth, side: DefectSide::None }, delta_mm: [0.0; 2], lambda_m: [0.1; 2] });
    }
    let opts = TrainOptions { class_rounds: 20, regression_rounds: 5, ..Default::default() };
    let oof = out_of_fold(&s, 3, &opts).unwrap();
    assert_eq!(oof.len(), s.len());
    let t = choose_smooth_threshold(&s, &oof, 0.0).unwrap();
    assert!(t.threshold > 0.0 && t.threshold <= 1.0 && t.false_alarm.1 <= t.false_alarm.0, "{t:?}");
    let mut m = Model::train(&s, &opts, "test").unwrap();
    // A threshold of (almost) 0 calls every record smooth; it survives the model file.
    m.smooth_threshold = Some(1e-9);
    let back = Model::from_json(&m.to_json(), std::path::Path::new("m.json")).unwrap();
    assert_eq!(back.smooth_threshold, Some(1e-9));
    for x in &s {
        let p = back.predict(&x.values);
        assert_eq!(p.label.class == Class::Smooth, p.probabilities[0] >= 1e-9 || p.label.class == Class::Smooth);
        if p.probabilities[0] > 0.0 {
            assert_eq!(p.label.class, Class::Smooth);
        }
    }
    m.smooth_threshold = None;
    let back = Model::from_json(&m.to_json(), std::path::Path::new("m.json")).unwrap();
    assert_eq!(back.smooth_threshold, None);
    for x in &s {
        assert_eq!(back.predict(&x.values).label, m.predict(&x.values).label);
    }
}

#[test]
fn prediction_of_the_mirror_image_is_the_mirrored_prediction() {
    use weldcheck_detect::model::mirror;
    let d = feature_names().len();
    let up = feature_names().iter().position(|n| n == "left.first_sign").unwrap();
    // One-sided welds on the left only, so the model itself has a side to get wrong.
    let s: Vec<Sample> = (0..60)
        .map(|i| {
            let mut values: Vec<f64> = (0..d).map(|j| ((i * 31 + j * 17) % 23) as f64).collect();
            let convex = i % 2 == 0;
            values[up] = if convex { 1.0 } else { -1.0 };
            let class = if convex { Class::OneSidedConvex } else { Class::OneSidedConcave };
            Sample { values, label: Label { class, side: DefectSide::Left }, delta_mm: [if convex { 0.2 } else { -0.3 }, 0.0], lambda_m: [0.1, 0.0] }
        })
        .collect();
    let m = Model::train(&s, &TrainOptions { class_rounds: 20, regression_rounds: 10, ..Default::default() }, "test").unwrap();
    let all = Label::all();
    for x in s.iter().map(|x| &x.values).chain([&vec![3.0; d]]) {
        let (p, q) = (m.predict(x), m.predict(&mirror(x)));
        assert_eq!(q.label, p.label.mirrored());
        for (k, l) in all.iter().enumerate() {
            let km = l.mirrored().index().unwrap();
            assert!((p.probabilities[k] - q.probabilities[km]).abs() < 1e-12);
        }
        assert!((p.delta_mm[0] - q.delta_mm[1]).abs() < 1e-12 && (p.delta_mm[1] - q.delta_mm[0]).abs() < 1e-12);
    }
}
