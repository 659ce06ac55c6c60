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
    let bank = &m.matched_filters.as_ref().expect("shipped model has matched filters").two_box;
    // One filter per speed band, sign and length band, each from tens of welds (24000
    // training records over twelve speed bands; the README says what more records would buy).
    assert_eq!(bank.filters.len(), (SPEED_EDGES_KMH.len() - 1) * 2 * (LAMBDA_EDGES_M.len() - 1));
    assert!(bank.filters.iter().all(|f| f.welds >= 25 && f.weights.len() == 2 * window_len()), "{:?}", bank.filters.iter().map(|f| f.welds).collect::<Vec<_>>());
    assert!(bank.shrinkage.iter().all(|s| s.is_some_and(|s| s > 0.0 && s < 0.1)), "{:?}", bank.shrinkage);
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
    refused("weights", serde_json::json!([1.0, 2.0]), "matched_filters.filters[3].weights has 2 values: expected 200");
    refused("same_rail", serde_json::json!([1.0]), "matched_filters.filters[3].same_rail has 1 values: expected 6");
    refused("response_per_mm", serde_json::json!(-1.0), "matched_filters.filters[3].response_per_mm = -1: expected a positive finite number");
    refused("speed_band", serde_json::json!(12), "matched_filters.filters[3].speed_band = 12: expected a band that exists");
    let mut weights = vec![1.0; 200];
    weights[7] = 1e200;
    refused("weights", serde_json::json!(weights), "matched_filters.filters[3].weights: expected finite numbers");
    let mut own = bank.filters[3].same_rail.clone();
    own[3] = 0.5;
    refused("same_rail", serde_json::json!(own), "matched_filters.filters[3].same_rail[3] = 0.5: expected 1");
}

/// The shipped model's one-box filters (for one-channel records): one per speed band, sign and
/// length band, over one box's window, with no other rail to be correlated with; a damaged one
/// is refused by its path; a model made before them (no `one_box`) still loads and reads a
/// one-channel record without them, saying so.
#[test]
fn the_shipped_model_reads_one_channel_records_with_one_box_filters() {
    use weldcheck_detect::features::matched::{LAMBDA_EDGES_M, SPEED_EDGES_KMH, window_len};
    use weldcheck_detect::{ImpactOptions, NoteCode, extract_with};
    let text = include_str!("../../data/synthetic/classifier.json");
    let m = Model::from_json(text, std::path::Path::new("c.json")).unwrap();
    let one = m.matched_filters.as_ref().unwrap().one_box.as_ref().expect("one-box filters");
    assert_eq!(one.filters.len(), (SPEED_EDGES_KMH.len() - 1) * 2 * (LAMBDA_EDGES_M.len() - 1));
    assert!(one.filters.iter().all(|f| f.welds >= 25 && f.weights.len() == window_len() && f.cross_rail.is_empty()));
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    v["matched_filters"]["one_box"]["filters"][3]["weights"] = serde_json::json!([1.0, 2.0]);
    let e = Model::from_json(&v.to_string(), std::path::Path::new("bad.json")).unwrap_err().to_string();
    assert!(e.contains("matched_filters.one_box.filters[3].weights has 2 values: expected 100"), "{e}");
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    v["matched_filters"].as_object_mut().unwrap().remove("one_box");
    let old = Model::from_json(&v.to_string(), std::path::Path::new("old.json")).expect("a model without one-box filters loads");
    // A proud left weld at 250 km/h, its right channel dropped.
    let mut p = weldcheck_solver::RunParams::default();
    p.speed_kmh = 250.0;
    p.left.weld_mm = 0.2;
    let mut rec = weldcheck_solver::simulate(&p.validate().unwrap()).unwrap().to_record();
    rec.aba_right = None;
    let names = weldcheck_detect::feature_names();
    let z = names.iter().position(|n| n == "left.mf_convex_z").unwrap();
    let missing = |f: &weldcheck_detect::Features| f.notes.iter().any(|n| n.code == NoteCode::MatchedFiltersMissing);
    let new = extract_with(&rec, &ImpactOptions::default(), m.matched_filters.as_ref()).unwrap();
    assert!(new.values[z] > 6.0 && !missing(&new), "{}", new.values[z]);
    let before = extract_with(&rec, &ImpactOptions::default(), old.matched_filters.as_ref()).unwrap();
    assert!(before.values[z].is_nan() && missing(&before));
}

/// The shipped model's text with `edit` applied, loaded as `bad.json`: its error.
fn shipped_edited(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(include_str!("../../data/synthetic/classifier.json")).unwrap();
    edit(&mut v);
    let e = Model::from_json(&v.to_string(), std::path::Path::new("bad.json")).unwrap_err().to_string();
    assert!(e.starts_with("bad.json: ") && !e.contains('\n') && e.len() < 300, "{e}");
    e
}

#[test]
fn every_value_of_a_model_file_is_checked_and_named() {
    use serde_json::json;
    let says = |edit: &dyn Fn(&mut serde_json::Value), want: &str| {
        let e = shipped_edited(edit);
        assert!(e.contains(want), "{e}\nwanted: {want}");
    };
    says(&|v| v["format_version"] = json!(99), "bad.json: model format version 99: expected 3");
    says(&|v| { v.as_object_mut().unwrap().remove("format_version"); }, "no format_version: expected 3");
    says(&|v| v["smooth_threshold"] = json!(null), "smooth_threshold = null: expected a probability in [0, 1]");
    says(&|v| v["smooth_threshold"] = json!(-1.0), "smooth_threshold = -1: expected a probability in [0, 1]");
    says(&|v| v["smooth_threshold"] = json!(1e308), "smooth_threshold = 1e308: expected a probability in [0, 1]");
    says(&|v| v["impute"][5] = json!(1e308), "impute[5] = 1e308: expected a finite feature value");
    says(&|v| v["classifier"]["base"][2] = json!(1e308), "classifier.base[2] = 1e308: expected the log of a class share");
    says(&|v| v["classifier"]["base"][0] = json!(0.5), "classifier.base[0] = 0.5");
    says(&|v| v["delta"]["base"] = json!(1e308), "delta.base = 1e308: expected the log of a value in 0.01–2 mm");
    says(&|v| v["lambda"]["base"] = json!(-20.0), "lambda.base = -20");
    says(&|v| v["labels"][1] = json!("concave"), "labels[1] = \"concave\": expected \"convex\"");
    says(&|v| { v["classifier"]["rounds"][4].as_array_mut().unwrap().pop(); }, "classifier.rounds[4] has 8 values: expected 9");
    let shipped: serde_json::Value = serde_json::from_str(include_str!("../../data/synthetic/classifier.json")).unwrap();
    let stretches = &shipped["matched_filters"]["background_windows"][2];
    says(&|v| v["matched_filters"]["shrinkage"][2] = json!(null), &format!("matched_filters.shrinkage[2] = null, from {stretches} background stretches"));
    says(&|v| v["matched_filters"]["shrinkage"][2] = json!(1.5), "matched_filters.shrinkage[2] = 1.5");
    // A tree's leaf of 1e30 (a finite f32 far beyond any log-odds or log-height step).
    let leaf = |tree: &str| -> String {
        let i = (0..tree.len() / 20).find(|i| &tree[i * 20..i * 20 + 4] == "ffff").unwrap();
        let v: String = 1e30f32.to_le_bytes().iter().map(|b| format!("{b:02x}")).collect();
        let mut t = tree.to_string();
        t.replace_range(i * 20 + 4..i * 20 + 12, &v);
        t
    };
    says(&|v| { let t = leaf(v["classifier"]["rounds"][7][3].as_str().unwrap()); v["classifier"]["rounds"][7][3] = json!(t); },
        "classifier.rounds[7][3] has a leaf of 1.0000000150474662e30: expected leaves within ±709.8");
    says(&|v| { let t = leaf(v["lambda"]["trees"][9].as_str().unwrap()); v["lambda"]["trees"][9] = json!(t); }, "lambda.trees[9] has a leaf of");
    says(&|v| v["delta"]["trees"][2] = json!("ffff"), "delta.trees[2]: 4 hex digits: expected a positive multiple of 20");
}

#[test]
fn a_model_with_every_number_1e308_is_refused() {
    fn all_huge(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(n) if n.is_f64() => *v = serde_json::json!(1e308),
            serde_json::Value::Array(a) => a.iter_mut().for_each(all_huge),
            serde_json::Value::Object(o) => o.iter_mut().filter(|(k, _)| *k != "schema" && *k != "format_version").for_each(|(_, v)| all_huge(v)),
            _ => {}
        }
    }
    let e = shipped_edited(all_huge);
    assert!(e.contains("= 1e308: expected"), "{e}");
}

#[test]
fn validate_passes_a_trained_model_and_names_what_a_bad_one_has() {
    let mut m = Model::train(&samples(), &TrainOptions { class_rounds: 5, regression_rounds: 5, ..Default::default() }, "test").unwrap();
    assert_eq!(m.validate(), Ok(()));
    m.smooth_threshold = Some(f64::NAN);
    assert_eq!(m.validate().unwrap_err().to_string(), "smooth_threshold = NaN: expected a probability in [0, 1]");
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
    let oof = out_of_fold(&s, 3, &opts, None).unwrap();
    // linfa's folds: ⌊60/3⌋ records each, none left over.
    assert_eq!((oof.samples.len(), oof.predictions.len(), oof.left_over), (s.len(), s.len(), 0));
    let t = choose_smooth_threshold(&oof.samples, &oof.predictions, 0.0).unwrap();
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

/// Cross-validation folds come from a seeded shuffle: the same seed gives the same
/// out-of-fold predictions bit for bit, every record is judged once (the n mod k left over
/// are not), and another seed cuts other folds.
#[test]
fn cross_validation_is_deterministic_and_judges_each_record_once() {
    use weldcheck_detect::model::out_of_fold;
    let mut s = samples();
    // Tell records apart by a feature of their own.
    for (i, x) in s.iter_mut().enumerate() {
        x.values[0] = i as f64;
    }
    s.truncate(38);
    let opts = TrainOptions { class_rounds: 5, regression_rounds: 3, ..Default::default() };
    let a = out_of_fold(&s, 4, &opts, None).unwrap();
    let b = out_of_fold(&s, 4, &opts, None).unwrap();
    let bits = |o: &weldcheck_detect::model::OutOfFold| -> Vec<u64> {
        o.predictions.iter().flat_map(|p| p.probabilities.iter().chain(&p.delta_mm).chain(&p.lambda_m).map(|v| v.to_bits())).collect()
    };
    assert_eq!(bits(&a), bits(&b));
    let ids = |o: &weldcheck_detect::model::OutOfFold| o.samples.iter().map(|x| x.values[0] as usize).collect::<Vec<_>>();
    assert_eq!(ids(&a), ids(&b));
    // 38 = 4 × 9 + 2: 36 judged, each once, 2 always in training.
    let mut seen = ids(&a);
    assert_eq!((seen.len(), a.left_over), (36, 2));
    seen.sort_unstable();
    seen.dedup();
    assert_eq!(seen.len(), 36);
    for (x, id) in a.samples.iter().zip(ids(&a)) {
        assert_eq!(x.label, s[id].label);
    }
    let other = out_of_fold(&s, 4, &TrainOptions { seed: 2, ..opts }, None).unwrap();
    assert_ne!(ids(&other), ids(&a));
}

/// A scanned event the smooth threshold calls smooth but the model holds more likely a weld
/// than not is reported as its likeliest weld, `weak-evidence` and not assessable; a record
/// judged whole keeps the threshold's answer, and an event the model holds likelier smooth
/// stays smooth.
#[test]
fn a_scanned_event_likelier_a_weld_than_not_is_a_weak_weld() {
    use weldcheck_detect::{Judgement, NoteCode, judge, judge_window};
    let text = include_str!("../../data/synthetic/classifier.json");
    let model = Model::from_json(text, std::path::Path::new("c.json")).unwrap();
    let mut p = weldcheck_solver::RunParams::default();
    p.speed_kmh = 250.0;
    p.left.weld_mm = 0.2;
    let weld = weldcheck_solver::simulate(&p.clone().validate().unwrap()).unwrap().to_record();
    let onset_s = judge(&weld, &model).unwrap().impact_time_s;
    let plain = judge_window(&weld, &model, onset_s, None).unwrap();
    assert_eq!((plain.class.as_str(), plain.side.as_str()), ("one-sided-convex", "left"));
    assert!(!plain.reasons.contains(&NoteCode::WeakEvidence));
    // A threshold of 0 calls every record smooth.
    let mut strict = model.clone();
    strict.smooth_threshold = Some(0.0);
    assert_eq!(judge(&weld, &strict).unwrap().class, "smooth");
    let weak = judge_window(&weld, &strict, onset_s, None).unwrap();
    assert_eq!((weak.class.as_str(), weak.side.as_str()), ("one-sided-convex", "left"));
    assert_eq!(weak.status, Judgement::NotAssessable);
    assert!(weak.reasons.contains(&NoteCode::WeakEvidence), "{:?}", weak.reasons);
    assert_eq!(weak.left_delta_mm, plain.left_delta_mm);
    assert_eq!(weak.confidence, plain.confidence);
    // A weld-free pass: the model holds it likelier smooth, so it stays smooth.
    p.left.weld_mm = 0.0;
    let smooth = weldcheck_solver::simulate(&p.validate().unwrap()).unwrap().to_record();
    let v = judge_window(&smooth, &strict, onset_s, None).unwrap();
    assert_eq!(v.class, "smooth", "{:?}", v.notes);
}

/// A weld's δ does not step with where the record's samples fall on it. The single pass of a
/// +0.3 mm convex weld at 200 km/h (both rails), delayed by eighths of a sample (the record of
/// the same passage sampled up to 1.9 mm further along), reads a δ that swings by more than 4 %
/// when the model reads each copy once; `judge`, which averages the model's δ over four
/// phases of the copy it is given, keeps them within 1 %, and its class is the copy's own.
#[test]
fn a_welds_delta_does_not_step_with_the_sampling_phase() {
    use weldcheck_detect::phase::delayed;
    use weldcheck_detect::{ImpactOptions, extract_with, judge};
    let model = weldcheck_detect::verdict::shipped_model().unwrap();
    let mut p = weldcheck_solver::RunParams::default();
    p.speed_kmh = 200.0;
    p.left.weld_mm = 0.3;
    p.right.weld_mm = 0.3;
    let rec = weldcheck_solver::simulate(&p.validate().unwrap()).unwrap().to_record();
    let (mut once, mut averaged) = (vec![], vec![]);
    for k in 0..8 {
        let copy = delayed(&rec, k as f64 / 8.0).unwrap();
        let f = extract_with(&copy, &ImpactOptions::default(), model.matched_filters.as_ref()).unwrap();
        let read = model.predict(&f.values);
        let v = judge(&copy, &model).unwrap();
        assert_eq!(v.label, read.label, "delay {k}/8");
        once.push(read.delta_mm[0]);
        averaged.push(v.left_delta_mm.unwrap());
    }
    let swing = |d: &[f64]| {
        let (lo, hi) = d.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        (hi - lo) / d.iter().sum::<f64>().abs() * d.len() as f64
    };
    assert!(swing(&once) > 0.04, "read once: {once:?}");
    assert!(swing(&averaged) < 0.01, "averaged over phases: {averaged:?}");
}
