//! The classifier's gradient boosting measured against linfa's own learners on one
//! train/validation split of generated sets:
//!
//! `cargo run --release -p weldcheck-detect --example baselines -- TRAIN_DIR VALID_DIR`
//!
//! Every learner gets the same rows: the training records' features (the matched filters
//! fitted on the training set, missing values put in as the training medians) and their
//! left–right mirror images, and judges each validation record as it is. The shipped model
//! (the same boosting, its default size, asked about a record and its mirror image) is
//! scored beside them.

use std::error::Error;
use std::path::Path;
use std::time::Instant;

use linfa::prelude::*;
use linfa_logistic::MultiLogisticRegression;
use linfa_trees::{DecisionTree, SplitQuality};
use ndarray::{Array1, Array2, Axis};
use weldcheck_detect::gbdt::{GrowHist, SoftmaxParams};
use weldcheck_detect::label::Label;
use weldcheck_detect::model::{Prediction, Sample, mirror, score};
use weldcheck_detect::training::{apply_filters, fit_filters, load_set_full};
use weldcheck_detect::{ImpactOptions, Model, TrainOptions};

fn load(dir: &str) -> Result<Vec<weldcheck_detect::training::Loaded>, Box<dyn Error>> {
    Ok(load_set_full(Path::new(dir), &ImpactOptions::default(), false, None, None)?)
}

/// Rows of imputed features (and, with `mirrored`, each row's mirror image after it) with
/// their label indices.
fn rows(samples: &[Sample], fill: &[f64], mirrored: bool) -> (Array2<f64>, Array1<usize>) {
    let d = fill.len();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for s in samples {
        let v: Vec<f64> = s.values.iter().zip(fill).map(|(v, f)| if v.is_finite() { *v } else { *f }).collect();
        if mirrored {
            x.extend(mirror(&v));
            y.push(s.label.mirrored().index().expect("a known label"));
        }
        x.extend(v);
        y.push(s.label.index().expect("a known label"));
    }
    (Array2::from_shape_vec((y.len(), d), x).expect("rows of d values"), Array1::from(y))
}

/// Class-only predictions as [`score`] takes them (no δ or λ).
fn as_predictions(classes: &Array1<usize>) -> Vec<Prediction> {
    let all = Label::all();
    classes.iter().map(|&k| Prediction { label: all[k], probabilities: Vec::new(), delta_mm: [0.0; 2], lambda_m: [f64::NAN; 2] }).collect()
}

fn print(name: &str, truth: &[Sample], preds: &[Prediction], seconds: f64) {
    let r = score(truth, preds);
    println!(
        "{name:<52} accuracy {:>6.2} %  balanced {:>6.2} %  smooth called defective {:>5.2} %  fit {seconds:>6.1} s",
        100.0 * r.accuracy,
        100.0 * r.balanced_accuracy,
        100.0 * r.smooth_false_alarm
    );
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [train_dir, valid_dir] = args.as_slice() else {
        return Err("usage: baselines TRAIN_DIR VALID_DIR (sets made by weldcheck generate)".into());
    };
    let (mut train, mut valid) = (load(train_dir)?, load(valid_dir)?);
    let bank = fit_filters(&train)?;
    apply_filters(&mut train, &bank);
    apply_filters(&mut valid, &bank);
    let train: Vec<Sample> = train.into_iter().map(|l| l.sample).collect();
    let valid: Vec<Sample> = valid.into_iter().map(|l| l.sample).collect();
    println!("{} training records, {} validation records", train.len(), valid.len());

    let opts = TrainOptions::default();
    let started = Instant::now();
    let model = Model::train(&train, &opts, "baseline")?;
    let seconds = started.elapsed().as_secs_f64();
    let preds: Vec<Prediction> = valid.iter().map(|s| model.predict(&s.values)).collect();
    print("weldcheck model (boosting, record + mirror image)", &valid, &preds, seconds);

    let fill = &model.impute;
    let (x, y) = rows(&train, fill, true);
    let (xv, _) = rows(&valid, fill, false);
    let set = Dataset::new(x, y);

    let started = Instant::now();
    let grow = GrowHist { max_leaves: opts.class_leaves, min_leaf: 20, l2: 1.0, shrink: opts.class_rate };
    let boost = SoftmaxParams { classes: Label::all().len(), rounds: opts.class_rounds, grow, on_round: None }.fit(&set)?;
    let seconds = started.elapsed().as_secs_f64();
    let classes: Array1<usize> = boost.predict(&xv);
    print(&format!("gradient boosting, {} rounds × {} leaves", opts.class_rounds, opts.class_leaves), &valid, &as_predictions(&classes), seconds);

    for depth in [None, Some(12), Some(8), Some(5)] {
        let started = Instant::now();
        let tree = DecisionTree::params().split_quality(SplitQuality::Gini).max_depth(depth).fit(&set)?;
        let seconds = started.elapsed().as_secs_f64();
        let classes: Array1<usize> = tree.predict(&xv);
        let name = format!("linfa-trees DecisionTree (Gini, depth {})", depth.map_or("unlimited".into(), |d| d.to_string()));
        print(&name, &valid, &as_predictions(&classes), seconds);
    }

    // Logistic regression wants features on one scale: standardised by the training rows.
    let mean = set.records().mean_axis(Axis(0)).expect("rows");
    let sd = set.records().std_axis(Axis(0), 0.0).mapv(|s| if s > 0.0 { s } else { 1.0 });
    let scaled = Dataset::new((set.records() - &mean) / &sd, set.targets().clone());
    let started = Instant::now();
    let logistic = MultiLogisticRegression::default().max_iterations(300).fit(&scaled)?;
    let seconds = started.elapsed().as_secs_f64();
    let classes: Array1<usize> = logistic.predict(&((&xv - &mean) / &sd));
    print("linfa-logistic multinomial (L2 α = 1, standardised)", &valid, &as_predictions(&classes), seconds);
    Ok(())
}
