//! Histogram gradient boosting: trees grown leaf-wise on binned features from gradients and
//! hessians (Newton leaves), the method of LightGBM and scikit-learn's
//! HistGradientBoosting, and the softmax classifier built on it.
//!
//! Each feature is cut at most [`MAX_BINS`] − 1 times at quantiles of its training values; a
//! row is then one byte per feature, and a node's best split comes from a per-feature
//! histogram of gradient sums (the larger child's histogram is the parent's minus the
//! smaller's). Thresholds are f32 values, so the grown [`Tree`] sends a row left exactly when
//! its bin did during training.

use rayon::prelude::*;

use crate::trees::Tree;

/// Base score of a class with no training rows: far below the others instead of ln 0
/// (e^−30 ≈ 1e−13, below any share of a training set that fits in memory).
pub const ABSENT_CLASS_SCORE: f64 = -30.0;

/// Bins per feature (codes fit one byte).
pub const MAX_BINS: usize = 256;

/// Training rows cut into bins, row-major (`codes[i * d + j]`).
pub struct Binned {
    d: usize,
    codes: Vec<u8>,
    /// Per feature, the f32 cut points: bin b holds x with edges[b − 1] < x ≤ edges[b].
    edges: Vec<Vec<f32>>,
}

impl Binned {
    /// Bins `rows` (all of one length, finite: impute first).
    pub fn new(rows: &[Vec<f64>]) -> Binned {
        let d = rows.first().map_or(0, Vec::len);
        let edges: Vec<Vec<f32>> = (0..d)
            .into_par_iter()
            .map(|j| {
                let mut col: Vec<f64> = rows.iter().map(|r| r[j]).collect();
                col.sort_unstable_by(f64::total_cmp);
                cut_points(&col)
            })
            .collect();
        let mut codes = vec![0u8; rows.len() * d];
        codes.par_chunks_mut(d.max(1)).zip(rows).for_each(|(c, r)| {
            for j in 0..d {
                c[j] = code(&edges[j], r[j]);
            }
        });
        Binned { d, codes, edges }
    }

    pub fn rows(&self) -> usize {
        self.codes.len().checked_div(self.d).unwrap_or(0)
    }
}

/// Bin of `x`: the number of cut points below it.
fn code(edges: &[f32], x: f64) -> u8 {
    edges.partition_point(|&e| (e as f64) < x) as u8
}

/// At most MAX_BINS − 1 cut points between distinct sorted values, at quantiles when there
/// are more distinct values than bins; each is an f32 that still separates its neighbours.
fn cut_points(sorted: &[f64]) -> Vec<f32> {
    let mut distinct: Vec<f64> = sorted.to_vec();
    distinct.dedup();
    let between = |a: f64, b: f64| -> Option<f32> {
        let mut t = (0.5 * (a + b)) as f32;
        if (t as f64) < a || (t as f64) >= b {
            t = a as f32;
        }
        ((t as f64) >= a && (t as f64) < b).then_some(t)
    };
    let mut out: Vec<f32> = Vec::new();
    if distinct.len() <= MAX_BINS {
        out.extend(distinct.windows(2).filter_map(|w| between(w[0], w[1])));
    } else {
        let n = sorted.len();
        for q in 1..MAX_BINS {
            let k = (q * n / MAX_BINS).min(n - 1);
            let a = sorted[k - 1];
            // The next value above a, so that ties stay in one bin.
            let i = sorted.partition_point(|&v| v <= a);
            if i < n
                && let Some(t) = between(a, sorted[i])
            {
                out.push(t);
            }
        }
        out.dedup();
    }
    out
}

/// How one boosted tree is grown.
#[derive(Clone, Copy, Debug)]
pub struct GrowHist {
    /// Leaves per tree (leaf-wise growth: the best-gaining leaf is split next).
    pub max_leaves: usize,
    /// Fewest training rows in a leaf.
    pub min_leaf: usize,
    /// L2 penalty on leaf values (in hessian units).
    pub l2: f64,
    /// Factor on every leaf value (the learning rate).
    pub shrink: f64,
}

/// Per-feature histogram of [gradient, hessian, count] sums, MAX_BINS per feature; the three
/// sums of a bin sit together so that adding a row touches one cache line per feature.
struct Hist(Vec<[f64; 3]>);

impl Hist {
    fn build(b: &Binned, rows: &[u32], grad: &[f64], hess: &[f64]) -> Hist {
        let mut hs = vec![[0.0; 3]; b.d * MAX_BINS];
        for &r in rows {
            let r = r as usize;
            let (gv, hv) = (grad[r], hess[r]);
            let codes = &b.codes[r * b.d..(r + 1) * b.d];
            for (j, &c) in codes.iter().enumerate() {
                let bin = &mut hs[j * MAX_BINS + c as usize];
                bin[0] += gv;
                bin[1] += hv;
                bin[2] += 1.0;
            }
        }
        Hist(hs)
    }

    /// Turns the parent's histogram into the other child's: parent − `child`.
    fn subtract(mut self, child: &Hist) -> Hist {
        for (a, b) in self.0.iter_mut().zip(&child.0) {
            for k in 0..3 {
                a[k] -= b[k];
            }
        }
        self
    }
}

/// A leaf being grown: its rows are `order[start..end]`.
struct Open {
    start: usize,
    end: usize,
    g: f64,
    h: f64,
    hist: Hist,
    /// Best split (gain, feature, bin: left when code ≤ bin).
    split: Option<(f64, usize, u8)>,
    node: usize,
}

/// Arena node while growing; written out in pre-order at the end.
enum Node {
    Leaf(f32),
    Split { feature: usize, threshold: f32, left: usize, right: usize },
}

fn score(g: f64, h: f64, l2: f64) -> f64 {
    g * g / (h + l2)
}

fn best_split(b: &Binned, hist: &Hist, g: f64, h: f64, n: usize, p: &GrowHist) -> Option<(f64, usize, u8)> {
    let parent = score(g, h, p.l2);
    let mut best: Option<(f64, usize, u8)> = None;
    for j in 0..b.d {
        let bins = b.edges[j].len() + 1;
        let (mut gl, mut hl, mut nl) = (0.0, 0.0, 0usize);
        for bin in 0..bins - 1 {
            let [bg, bh, bn] = hist.0[j * MAX_BINS + bin];
            gl += bg;
            hl += bh;
            nl += bn as usize;
            if nl < p.min_leaf {
                continue;
            }
            if n - nl < p.min_leaf {
                break;
            }
            let gain = score(gl, hl, p.l2) + score(g - gl, h - hl, p.l2) - parent;
            if gain > 1e-12 && best.is_none_or(|(bg, _, _)| gain > bg) {
                best = Some((gain, j, bin as u8));
            }
        }
    }
    best
}

/// Grows one tree on gradients `grad` and hessians `hess` of every row of `b`; also returns
/// the tree's output for every training row (read off the partition instead of evaluating
/// the tree again).
pub fn grow(b: &Binned, grad: &[f64], hess: &[f64], p: &GrowHist) -> (Tree, Vec<f64>) {
    let n = b.rows();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut nodes: Vec<Node> = vec![Node::Leaf(0.0)];
    let (g, h) = (grad.iter().sum::<f64>(), hess.iter().sum::<f64>());
    let hist = Hist::build(b, &order, grad, hess);
    let split = best_split(b, &hist, g, h, n, p);
    let mut open = vec![Open { start: 0, end: n, g, h, hist, split, node: 0 }];
    let mut leaves = 1;
    while leaves < p.max_leaves.max(1) {
        let Some(k) = (0..open.len()).filter(|&k| open[k].split.is_some()).max_by(|&a, &c| {
            let (ga, gc) = (open[a].split.map_or(0.0, |s| s.0), open[c].split.map_or(0.0, |s| s.0));
            ga.total_cmp(&gc).then(c.cmp(&a))
        }) else {
            break;
        };
        let leaf = open.swap_remove(k);
        let (_, f, bin) = leaf.split.expect("chosen leaf has a split");
        // Partition the leaf's rows: code ≤ bin first.
        let rows = &mut order[leaf.start..leaf.end];
        let mut mid = 0;
        for i in 0..rows.len() {
            if b.codes[rows[i] as usize * b.d + f] <= bin {
                rows.swap(i, mid);
                mid += 1;
            }
        }
        let mid = leaf.start + mid;
        let (lo, hi) = ((leaf.start, mid), (mid, leaf.end));
        let small_left = lo.1 - lo.0 <= hi.1 - hi.0;
        let small = if small_left { lo } else { hi };
        let small_hist = Hist::build(b, &order[small.0..small.1], grad, hess);
        let large_hist = leaf.hist.subtract(&small_hist);
        let (lh, rh) = if small_left { (small_hist, large_hist) } else { (large_hist, small_hist) };
        let sum = |r: (usize, usize)| -> (f64, f64) {
            order[r.0..r.1].iter().fold((0.0, 0.0), |(a, c), &i| (a + grad[i as usize], c + hess[i as usize]))
        };
        let (lg, lhs) = sum(lo);
        let (rg, rhs) = (leaf.g - lg, leaf.h - lhs);
        let (li, ri) = (nodes.len(), nodes.len() + 1);
        nodes.push(Node::Leaf(0.0));
        nodes.push(Node::Leaf(0.0));
        nodes[leaf.node] = Node::Split { feature: f, threshold: b.edges[f][bin as usize], left: li, right: ri };
        for (r, hist, g, h, node) in [(lo, lh, lg, lhs, li), (hi, rh, rg, rhs, ri)] {
            let split = best_split(b, &hist, g, h, r.1 - r.0, p);
            open.push(Open { start: r.0, end: r.1, g, h, hist, split, node });
        }
        leaves += 1;
    }
    let mut out = vec![0.0; n];
    for leaf in &open {
        // Stored as f32 in the tree: the training scores use the same rounded value.
        let v = (-p.shrink * leaf.g / (leaf.h + p.l2)) as f32;
        nodes[leaf.node] = Node::Leaf(v);
        for &r in &order[leaf.start..leaf.end] {
            out[r as usize] = v as f64;
        }
    }
    let mut tree = Tree::default();
    emit(&nodes, 0, &mut tree);
    (tree, out)
}

fn emit(nodes: &[Node], i: usize, tree: &mut Tree) {
    match nodes[i] {
        Node::Leaf(v) => tree.push_leaf(v),
        Node::Split { feature, threshold, left, right } => {
            let me = tree.push_split(feature, threshold);
            emit(nodes, left, tree);
            tree.set_right(me);
            emit(nodes, right, tree);
        }
    }
}

/// Softmax classification: per round one tree per class on the gradient of the
/// cross-entropy; a class's score is its base plus the sum of its trees.
#[derive(Clone, Debug, PartialEq)]
pub struct Softmax {
    /// Initial score per class: the log of its training share.
    pub base: Vec<f64>,
    /// `rounds[r][k]`: round r's tree for class k.
    pub rounds: Vec<Vec<Tree>>,
}

impl Softmax {
    /// Fits `rounds` rounds on rows `x` (finite) with labels `y` in 0..classes.
    pub fn fit(x: &[Vec<f64>], y: &[usize], classes: usize, rounds: usize, p: &GrowHist) -> Softmax {
        let n = x.len();
        let b = Binned::new(x);
        let counts = (0..classes).map(|k| y.iter().filter(|&&v| v == k).count()).collect::<Vec<_>>();
        let base: Vec<f64> = counts.iter().map(|&c| if c == 0 { ABSENT_CLASS_SCORE } else { (c as f64 / n as f64).ln() }).collect();
        let mut f: Vec<f64> = (0..n).flat_map(|_| base.iter().copied()).collect();
        let mut all = Vec::with_capacity(rounds);
        let mut prob = vec![0.0; n * classes];
        for _ in 0..rounds {
            for i in 0..n {
                softmax_into(&f[i * classes..(i + 1) * classes], &mut prob[i * classes..(i + 1) * classes]);
            }
            let grown: Vec<(Tree, Vec<f64>)> = (0..classes)
                .into_par_iter()
                .map(|k| {
                    let grad: Vec<f64> = (0..n).map(|i| prob[i * classes + k] - f64::from(u8::from(y[i] == k))).collect();
                    let hess: Vec<f64> = (0..n).map(|i| (prob[i * classes + k] * (1.0 - prob[i * classes + k])).max(1e-12)).collect();
                    grow(&b, &grad, &hess, p)
                })
                .collect();
            for (k, (_, out)) in grown.iter().enumerate() {
                for (i, v) in out.iter().enumerate() {
                    f[i * classes + k] += v;
                }
            }
            all.push(grown.into_iter().map(|(t, _)| t).collect());
        }
        Softmax { base, rounds: all }
    }

    /// Class scores (logits) of `x`.
    pub fn scores(&self, x: &[f64]) -> Vec<f64> {
        let mut s = self.base.clone();
        for round in &self.rounds {
            for (v, t) in s.iter_mut().zip(round) {
                *v += t.eval(x) as f64;
            }
        }
        s
    }

    /// Class probabilities of `x`.
    pub fn probabilities(&self, x: &[f64]) -> Vec<f64> {
        let s = self.scores(x);
        let mut p = vec![0.0; s.len()];
        softmax_into(&s, &mut p);
        p
    }
}

/// Squared-error regression: a base (the mean target) plus the sum of its trees.
#[derive(Clone, Debug, PartialEq)]
pub struct Regression {
    pub base: f64,
    pub trees: Vec<Tree>,
}

impl Regression {
    /// Fits `rounds` rounds on binned rows `b` with targets `y` (gradient: prediction −
    /// target, hessian 1, so a leaf holds the shrunk mean residual, damped by `l2` rows).
    pub fn fit(b: &Binned, y: &[f64], rounds: usize, p: &GrowHist) -> Regression {
        let base = y.iter().sum::<f64>() / y.len().max(1) as f64;
        let mut pred = vec![base; y.len()];
        let hess = vec![1.0; y.len()];
        let mut trees = Vec::with_capacity(rounds);
        for _ in 0..rounds {
            let grad: Vec<f64> = pred.iter().zip(y).map(|(p, t)| p - t).collect();
            let (t, out) = grow(b, &grad, &hess, p);
            pred.iter_mut().zip(&out).for_each(|(p, o)| *p += o);
            trees.push(t);
        }
        Regression { base, trees }
    }

    pub fn predict(&self, x: &[f64]) -> f64 {
        self.base + self.trees.iter().map(|t| t.eval(x) as f64).sum::<f64>()
    }
}

fn softmax_into(scores: &[f64], out: &mut [f64]) {
    let m = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut sum = 0.0;
    for (o, s) in out.iter_mut().zip(scores) {
        *o = (s - m).exp();
        sum += *o;
    }
    out.iter_mut().for_each(|o| *o /= sum);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cut_points_separate_and_codes_agree_with_thresholds() {
        let col: Vec<f64> = (0..1000).map(|i| ((i * 37) % 1000) as f64 * 0.001).collect();
        let mut s = col.clone();
        s.sort_by(f64::total_cmp);
        let e = cut_points(&s);
        assert!(e.len() < MAX_BINS && e.len() > 200, "{}", e.len());
        assert!(e.windows(2).all(|w| w[0] < w[1]));
        // A row goes left of cut b in the tree (x ≤ e[b]) exactly when its code is ≤ b.
        for &x in &col {
            let c = code(&e, x) as usize;
            for (bb, &t) in e.iter().enumerate() {
                assert_eq!(x <= t as f64, c <= bb, "x {x} cut {bb}");
            }
        }
        // Few distinct values: one bin each.
        let few = [1.0, 1.0, 2.0, 2.0, 5.0];
        assert_eq!(cut_points(&few).len(), 2);
        assert!(cut_points(&[3.0, 3.0]).is_empty());
    }

    #[test]
    fn a_newton_tree_fits_a_step_and_obeys_min_leaf() {
        // Squared error: gradient = prediction − target, hessian 1.
        let x: Vec<Vec<f64>> = (0..200).map(|i| vec![i as f64, ((i * 7) % 13) as f64]).collect();
        let target: Vec<f64> = x.iter().map(|r| if r[0] < 80.0 { -1.0 } else { 2.0 }).collect();
        let b = Binned::new(&x);
        let grad: Vec<f64> = target.iter().map(|t| -t).collect();
        let hess = vec![1.0; 200];
        let (t, _) = grow(&b, &grad, &hess, &GrowHist { max_leaves: 2, min_leaf: 5, l2: 0.0, shrink: 1.0 });
        assert_eq!(t.len(), 3);
        assert!((t.eval(&[10.0, 0.0]) + 1.0).abs() < 1e-6);
        assert!((t.eval(&[150.0, 0.0]) - 2.0).abs() < 1e-6);
        // min_leaf of half the rows: the only split allowed is 100 | 100, past the step.
        let (t, _) = grow(&b, &grad, &hess, &GrowHist { max_leaves: 2, min_leaf: 100, l2: 0.0, shrink: 1.0 });
        assert_eq!(t.len(), 3);
        assert!(t.eval(&[99.0, 0.0]) < 0.0 && t.eval(&[100.0, 0.0]) > 0.0);
        // The outputs read off the partition are what the stored tree gives, row by row.
        let wobbly: Vec<f64> = x.iter().map(|r| (r[0] * 0.37).sin() + 0.1 * r[1]).collect();
        let (t, out) = grow(&b, &wobbly, &hess, &GrowHist { max_leaves: 12, min_leaf: 3, l2: 1.0, shrink: 0.5 });
        assert!(t.len() > 15);
        for (r, o) in x.iter().zip(&out) {
            assert_eq!(t.eval(r) as f64, *o);
        }
    }

    #[test]
    fn regression_fits_a_smooth_function() {
        let x: Vec<Vec<f64>> = (0..400).map(|i| vec![i as f64 / 400.0, ((i * 11) % 17) as f64]).collect();
        let y: Vec<f64> = x.iter().map(|r| (6.0 * r[0]).sin()).collect();
        let m = Regression::fit(&Binned::new(&x), &y, 200, &GrowHist { max_leaves: 8, min_leaf: 5, l2: 1.0, shrink: 0.1 });
        let rms = (x.iter().zip(&y).map(|(r, t)| (m.predict(r) - t).powi(2)).sum::<f64>() / 400.0).sqrt();
        assert!(rms < 0.03, "rms {rms}");
        // Between training rows too.
        assert!((m.predict(&[0.2525, 3.0]) - (6.0f64 * 0.2525).sin()).abs() < 0.05);
    }

    #[test]
    fn softmax_separates_three_classes_and_probabilities_sum_to_one() {
        let x: Vec<Vec<f64>> = (0..300).map(|i| vec![(i % 3) as f64 + 0.1 * ((i * 13) % 7) as f64, (i % 5) as f64]).collect();
        let y: Vec<usize> = (0..300).map(|i| i % 3).collect();
        let m = Softmax::fit(&x, &y, 3, 30, &GrowHist { max_leaves: 4, min_leaf: 5, l2: 1.0, shrink: 0.3 });
        for (r, &k) in x.iter().zip(&y) {
            let p = m.probabilities(r);
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(p[k] > 0.9, "{p:?} for class {k}");
        }
        // Same data, same model, bit for bit.
        assert_eq!(m, Softmax::fit(&x, &y, 3, 30, &GrowHist { max_leaves: 4, min_leaf: 5, l2: 1.0, shrink: 0.3 }));
    }
}
