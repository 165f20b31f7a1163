//! Training of one perceptron with early stopping on a validation set (docs/design.md §6): Adam
//! (Kingma & Ba 2015, minibatches, a constant or cosine step size), L-BFGS (Nocedal 1980, full
//! batch, Armijo backtracking; its loss and gradient in one pass over the distinct rows of a
//! bootstrap sample, each weighted by its count, [`CountedRows`]), or Adam followed by L-BFGS
//! from its result ([`Optimizer::AdamLbfgs`]).
//!
//! Which one the ensemble uses is chosen by measurement (BENCHMARKS.md, "Training 5 × [30 × 25
//! × 2] on 17k frames"): Adam with a cosine step size (`lr 2e-2`, 100–120 epochs) reaches
//! scikit-learn's 400-iteration L-BFGS error 11–13× faster on one thread; below Adam's minibatch
//! noise floor the L-BFGS polish (250 iterations at memory 80) reaches its 800-iteration error
//! 11× faster; the default ([`OptimConfig::default`]) is that combination. Second-order methods
//! (Levenberg–Marquardt, L-BFGS preconditioned by its Gauss–Newton matrix, variable projection)
//! were measured and lost: they need fewer iterations but each costs many gradient passes.
use crate::kernels::{Batch, Packing};
use crate::mlp::{loss, Mlp};
use serde::{Deserialize, Serialize};
use slamcorr_geom::SplitMix64;

/// The optimiser of each ensemble member.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Optimizer {
    /// Minibatch Adam; one epoch = one pass over the fitting rows.
    Adam,
    /// Full-batch L-BFGS; one epoch = one iteration.
    Lbfgs,
    /// Adam for `max_epochs` epochs, then full-batch L-BFGS for `polish_iterations` iterations
    /// from Adam's result: the minibatch steps make the early progress cheaply (an epoch costs
    /// one pass, as an L-BFGS iteration does, and moves much further), the quasi-Newton steps
    /// go below the noise floor that minibatch gradients leave (BENCHMARKS.md, "Training").
    AdamLbfgs,
}

/// Adam's step size over the training (SGDR, Loshchilov & Hutter 2017, without restarts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LrSchedule {
    /// `learning_rate` throughout (scikit-learn's Adam).
    #[default]
    Constant,
    /// Cosine decay from `learning_rate` at the first step to `learning_rate / 100` at the last
    /// step of `max_epochs`: large steps early, fine ones at the end.
    Cosine,
}

impl LrSchedule {
    /// Step size at `progress` ∈ [0, 1] of the training.
    pub(crate) fn rate(self, lr: f32, progress: f64) -> f32 {
        match self {
            LrSchedule::Constant => lr,
            LrSchedule::Cosine => {
                let floor = lr as f64 / 100.0;
                (floor + 0.5 * (lr as f64 - floor) * (1.0 + (std::f64::consts::PI * progress.clamp(0.0, 1.0)).cos()))
                    as f32
            }
        }
    }
}

/// Optimiser settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimConfig {
    pub optimizer: Optimizer,
    /// Epochs (Adam) or iterations (L-BFGS) at most.
    pub max_epochs: usize,
    /// Stop after this many epochs without a new best validation loss.
    pub patience: usize,
    /// Adam step size.
    pub learning_rate: f32,
    /// Adam step size over the epochs.
    #[serde(default)]
    pub schedule: LrSchedule,
    /// Adam minibatch size.
    pub batch_size: usize,
    /// L2 penalty on the weights (scikit-learn's `alpha`).
    pub l2: f32,
    /// L-BFGS history length. 80 by default: 10, scipy's, is short for [30 × 25 × 2] nets (at
    /// 80 an iteration makes as much progress as scipy's L-BFGS-B, BENCHMARKS.md "Training").
    pub lbfgs_memory: usize,
    /// A validation loss counts as a new best when it improves by more than this (absolute,
    /// standardised units; scikit-learn's `tol` is 1e-4 on its score).
    pub tol: f64,
    /// L-BFGS iterations after Adam's epochs ([`Optimizer::AdamLbfgs`]).
    #[serde(default = "default_polish")]
    pub polish_iterations: usize,
}

fn default_polish() -> usize {
    250
}

impl Default for OptimConfig {
    /// The measured default (BENCHMARKS.md, "Training" and "learn"): 80 epochs of minibatch Adam
    /// at a cosine step size from 2e-2, then 250 L-BFGS iterations at memory 80, both with early
    /// stopping on the validation tracks. It reaches scikit-learn's 800-iteration L-BFGS error
    /// ~11× faster than scikit-learn, and gave lower held-out NRMSE than scikit-learn's own
    /// defaults (Adam, lr 1e-3, constant; `slamcorr train --optimizer adam --lr 1e-3 --schedule
    /// constant --epochs 200`) on KITTI and on the paper-scale simulated protocol.
    fn default() -> Self {
        OptimConfig {
            optimizer: Optimizer::AdamLbfgs,
            max_epochs: 80,
            patience: 10,
            learning_rate: 2e-2,
            schedule: LrSchedule::Cosine,
            batch_size: 200,
            l2: 1e-4,
            lbfgs_memory: 80,
            tol: 1e-6,
            polish_iterations: default_polish(),
        }
    }
}

/// What training did, for logs and the model file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MemberReport {
    pub epochs: usize,
    pub best_epoch: usize,
    pub best_val_loss: f64,
}

/// The rows one member trains on: the standardised design matrices `x` (N × I) and `y` (N × O),
/// row-major; the rows it fits (`fit`: a bootstrap sample repeats some) and those whose loss stops
/// it early (`val`; none: a fixed budget, the last parameters are the result).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rows<'a> {
    pub(crate) x: &'a [f32],
    pub(crate) y: &'a [f32],
    pub(crate) fit: &'a [u32],
    pub(crate) val: &'a [u32],
}

impl<'a> Rows<'a> {
    /// The rows `rows` of the matrices, for the kernels of the packing `pk`.
    fn batch(&self, pk: &Packing, rows: &'a [u32]) -> Batch<'a> {
        pk.batch(self.x, self.y, rows)
    }
}

/// Trains one perceptron from `init` on `rows.fit`, keeping the parameters with the lowest loss
/// on `rows.val` (or the last ones when `rows.val` is empty).
pub(crate) fn train(init: Mlp, rows: Rows, cfg: &OptimConfig, rng: &mut SplitMix64) -> (Mlp, MemberReport) {
    match cfg.optimizer {
        Optimizer::Adam => adam(init, rows, cfg, rng),
        Optimizer::Lbfgs => lbfgs(init, rows, cfg),
        Optimizer::AdamLbfgs => {
            let (mlp, adam_rep) = adam(init, rows, cfg, rng);
            if cfg.polish_iterations == 0 {
                return (mlp, adam_rep);
            }
            let polish = OptimConfig { max_epochs: cfg.polish_iterations, ..cfg.clone() };
            let (mlp, mut rep) = lbfgs(mlp, rows, &polish);
            rep.epochs += adam_rep.epochs;
            rep.best_epoch += adam_rep.epochs;
            (mlp, rep)
        }
    }
}

/// Early stopping: the parameters of the lowest validation loss so far.
struct Stopper<'a> {
    shape: Packing,
    rows: Rows<'a>,
    best: Vec<f32>,
    best_loss: f64,
    best_epoch: usize,
    since: usize,
}

impl<'a> Stopper<'a> {
    fn new(shape: Packing, rows: Rows<'a>, params: &[f32]) -> Self {
        Stopper { shape, rows, best: params.to_vec(), best_loss: f64::INFINITY, best_epoch: 0, since: 0 }
    }

    /// Returns true when training should stop.
    fn check(&mut self, params: &[f32], epoch: usize, cfg: &OptimConfig) -> bool {
        let patience = cfg.patience;
        if self.rows.val.is_empty() {
            // No validation rows: a fixed budget, the last parameters are the result.
            self.best.copy_from_slice(params);
            self.best_epoch = epoch;
            return false;
        }
        let l = loss(&self.shape, params, self.rows.batch(&self.shape, self.rows.val));
        if !l.is_finite() {
            return true;
        }
        if l < self.best_loss - cfg.tol {
            self.best_loss = l;
            self.best.copy_from_slice(params);
            self.best_epoch = epoch;
            self.since = 0;
        } else {
            self.since += 1;
        }
        self.since >= patience
    }

    /// The result after `epochs` epochs: the best parameters and their report (without
    /// validation rows, the fitting loss of the result).
    fn finish(self, epochs: usize) -> (Mlp, MemberReport) {
        let best_val_loss = if self.rows.val.is_empty() {
            loss(&self.shape, &self.best, self.rows.batch(&self.shape, self.rows.fit))
        } else {
            self.best_loss
        };
        let report = MemberReport { epochs, best_epoch: self.best_epoch, best_val_loss };
        (Mlp::from_packed(self.shape, self.best), report)
    }
}

fn adam(init: Mlp, rows: Rows, cfg: &OptimConfig, rng: &mut SplitMix64) -> (Mlp, MemberReport) {
    let shape = init.packing();
    let mut p = init.packed().to_vec();
    let np = p.len();
    let (mut m, mut v, mut g) = (vec![0f32; np], vec![0f32; np], vec![0f32; np]);
    let (b1, b2, eps) = (0.9f32, 0.999f32, 1e-8f32);
    let mut order = rows.fit.to_vec();
    let mut stop = Stopper::new(shape, rows, &p);
    let mut step = 0i32;
    let batch = cfg.batch_size.clamp(1, order.len().max(1));
    let total_steps = (cfg.max_epochs * order.len().div_ceil(batch)).max(1) as f64;
    let mut epochs = 0;
    for epoch in 1..=cfg.max_epochs {
        epochs = epoch;
        rng.shuffle(&mut order);
        for chunk in order.chunks(batch) {
            let l2 = cfg.l2 * chunk.len() as f32 / rows.fit.len() as f32;
            crate::mlp::grad(&shape, &p, rows.batch(&shape, chunk), l2, &mut g);
            step += 1;
            let c1 = 1.0 - b1.powi(step);
            let c2 = 1.0 - b2.powi(step);
            let lr = cfg.schedule.rate(cfg.learning_rate, (step - 1) as f64 / total_steps) * c2.sqrt() / c1;
            for i in 0..np {
                m[i] = b1 * m[i] + (1.0 - b1) * g[i];
                v[i] = b2 * v[i] + (1.0 - b2) * g[i] * g[i];
                p[i] -= lr * m[i] / (v[i].sqrt() + eps);
            }
        }
        if stop.check(&p, epoch, cfg) {
            break;
        }
    }
    stop.finish(epochs)
}

/// The fitting rows of a bootstrap sample grouped by how often each occurs: the full-batch
/// loss and gradient in one pass over the distinct rows (about 63 % of a bootstrap sample's),
/// each group's sum weighted by its count: the same function as the loss and gradient of the
/// rows with their repetitions, summed in another order.
struct CountedRows<'a> {
    /// The member's rows: the groups below are `rows.fit`'s, read from `rows.x` and `rows.y`.
    rows: Rows<'a>,
    /// (count, the rows that occur `count` times, ascending).
    groups: Vec<(u32, Vec<u32>)>,
    n: usize,
}

impl<'a> CountedRows<'a> {
    /// The fitting rows `rows.fit`, grouped.
    fn new(rows: Rows<'a>) -> CountedRows<'a> {
        let mut sorted = rows.fit.to_vec();
        sorted.sort_unstable();
        let mut groups: Vec<(u32, Vec<u32>)> = Vec::new();
        for run in sorted.chunk_by(|a, b| a == b) {
            let count = run.len() as u32;
            match groups.iter_mut().find(|(c, _)| *c == count) {
                Some((_, g)) => g.push(run[0]),
                None => groups.push((count, vec![run[0]])),
            }
        }
        groups.sort_unstable_by_key(|(c, _)| *c);
        CountedRows { rows, groups, n: rows.fit.len() }
    }

    /// The loss and gradient of the rows with their repetitions; `scratch` is a gradient-sized
    /// buffer.
    fn loss_grad(&self, pk: &Packing, p: &[f32], l2: f32, grad: &mut [f32], scratch: &mut [f32]) -> f64 {
        grad.fill(0.0);
        let mut sq = 0f64;
        for (count, rows) in &self.groups {
            sq += *count as f64 * pk.sq_error_grad(p, self.rows.batch(pk, rows), scratch);
            let c = *count as f32;
            for (g, s) in grad.iter_mut().zip(scratch.iter()) {
                *g = c.mul_add(*s, *g);
            }
        }
        crate::mlp::finish_grad(pk, p, l2, self.n, grad);
        crate::mlp::penalised_loss(pk, p, sq, l2, self.n)
    }
}

fn dot(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(x, y)| *x as f64 * *y as f64).sum()
}

/// `a · b` in 8 interleaved partial sums (a single chain of dependent additions is
/// latency-bound: the two-loop recursion's 2 × memory dot products an iteration cost as much
/// as a fifth of the gradient at memory 80).
fn dot64(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// `s · y` of the step `s = new − old` and the gradient change `y = g_new − g`, in f64.
fn dot64_with(new: &[f32], old: &[f32], g_new: &[f32], g: &[f32]) -> f64 {
    (0..new.len()).map(|i| (new[i] as f64 - old[i] as f64) * (g_new[i] as f64 - g[i] as f64)).sum()
}

fn lbfgs(init: Mlp, rows: Rows, cfg: &OptimConfig) -> (Mlp, MemberReport) {
    let shape = init.packing();
    let mut p = init.packed().to_vec();
    let np = p.len();
    let mut g = vec![0f32; np];
    let counted = CountedRows::new(rows);
    let mut scratch = vec![0f32; np];
    let mut eval = |p: &[f32], g: &mut [f32]| counted.loss_grad(&shape, p, cfg.l2, g, &mut scratch);
    let mut f = eval(&p, &mut g);
    // curvature pairs in f64: the two-loop recursion reads them 2 × memory times an iteration
    let mut s_hist: Vec<Vec<f64>> = Vec::new();
    let mut y_hist: Vec<Vec<f64>> = Vec::new();
    let mut rho: Vec<f64> = Vec::new();
    let mut stop = Stopper::new(shape, rows, &p);
    let (mut trial, mut g_new, mut dir) = (vec![0f32; np], vec![0f32; np], vec![0f32; np]);
    let mut epochs = 0;
    for iter in 1..=cfg.max_epochs {
        epochs = iter;
        // Two-loop recursion: dir = −H g.
        let mut q: Vec<f64> = g.iter().map(|&v| v as f64).collect();
        let mut alpha = vec![0f64; s_hist.len()];
        for k in (0..s_hist.len()).rev() {
            alpha[k] = rho[k] * dot64(&s_hist[k], &q);
            for (qi, yi) in q.iter_mut().zip(&y_hist[k]) {
                *qi -= alpha[k] * yi;
            }
        }
        let gamma = match (s_hist.last(), y_hist.last()) {
            (Some(s), Some(yv)) => dot64(s, yv) / dot64(yv, yv).max(1e-300),
            _ => 1.0 / dot(&g, &g).sqrt().max(1e-12),
        };
        for qi in q.iter_mut() {
            *qi *= gamma;
        }
        for k in 0..s_hist.len() {
            let beta = rho[k] * dot64(&y_hist[k], &q);
            for (qi, si) in q.iter_mut().zip(&s_hist[k]) {
                *qi += (alpha[k] - beta) * si;
            }
        }
        for (d, qi) in dir.iter_mut().zip(&q) {
            *d = -*qi as f32;
        }
        let mut slope = dot(&g, &dir);
        if slope >= 0.0 {
            // Not a descent direction (round-off): restart from steepest descent.
            s_hist.clear();
            y_hist.clear();
            rho.clear();
            let scale = 1.0 / dot(&g, &g).sqrt().max(1e-12);
            for (d, gi) in dir.iter_mut().zip(&g) {
                *d = -(*gi as f64 * scale) as f32;
            }
            slope = dot(&g, &dir);
        }
        // Armijo backtracking from the unit step.
        let mut step = 1.0f32;
        let mut accepted = None;
        for _ in 0..30 {
            for i in 0..np {
                trial[i] = p[i] + step * dir[i];
            }
            let f_new = eval(&trial, &mut g_new);
            if f_new.is_finite() && f_new <= f + 1e-4 * step as f64 * slope {
                accepted = Some(f_new);
                break;
            }
            step *= 0.5;
        }
        let Some(f_new) = accepted else { break };
        let sy = dot64_with(&trial, &p, &g_new, &g);
        if sy > 1e-12 {
            let (mut s, mut yv) = if s_hist.len() == cfg.lbfgs_memory.max(1) {
                rho.remove(0);
                (s_hist.remove(0), y_hist.remove(0))
            } else {
                (vec![0f64; np], vec![0f64; np])
            };
            for i in 0..np {
                s[i] = trial[i] as f64 - p[i] as f64;
                yv[i] = g_new[i] as f64 - g[i] as f64;
            }
            s_hist.push(s);
            y_hist.push(yv);
            rho.push(1.0 / sy);
        }
        std::mem::swap(&mut p, &mut trial);
        std::mem::swap(&mut g, &mut g_new);
        let converged = (f - f_new).abs() <= 1e-9 * f.abs().max(1e-12);
        f = f_new;
        if stop.check(&p, iter, cfg) || converged {
            break;
        }
    }
    stop.finish(epochs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mlp::MlpShape;

    /// A smooth target an [2 × 8 × 1] net can fit: y = sin(x0) · x1.
    fn problem(n: usize) -> (Vec<f32>, Vec<f32>) {
        let mut r = SplitMix64::new(9);
        let mut x = Vec::new();
        let mut y = Vec::new();
        for _ in 0..n {
            let a = (4.0 * r.next_f64() - 2.0) as f32;
            let b = (2.0 * r.next_f64() - 1.0) as f32;
            x.extend([a, b]);
            y.push(a.sin() * b);
        }
        (x, y)
    }

    fn fit(opt: Optimizer) -> f64 {
        let shape = MlpShape { inputs: 2, hidden: 8, outputs: 1 };
        let (x, y) = problem(1200);
        let fit_rows: Vec<u32> = (0..1000).collect();
        let val_rows: Vec<u32> = (1000..1200).collect();
        let cfg =
            OptimConfig { optimizer: opt, max_epochs: 400, patience: 30, learning_rate: 1e-2, ..Default::default() };
        let mut rng = SplitMix64::new(1);
        let init = Mlp::init(shape, &mut rng);
        let (mlp, rep) = train(init, Rows { x: &x, y: &y, fit: &fit_rows, val: &val_rows }, &cfg, &mut rng);
        assert!(rep.best_epoch > 0);
        let pk = mlp.packing();
        loss(&pk, mlp.packed(), pk.batch(&x, &y, &val_rows))
    }

    #[test]
    fn every_optimiser_fits_a_smooth_function() {
        // The target variance is ~0.15 (half of it 0.075): each must do far better than the mean.
        for opt in [Optimizer::Adam, Optimizer::Lbfgs, Optimizer::AdamLbfgs] {
            let l = fit(opt);
            assert!(l < 0.005, "{opt:?} val loss {l}");
        }
    }

    #[test]
    fn the_lbfgs_polish_starts_from_adam_and_lowers_its_loss() {
        let shape = MlpShape { inputs: 2, hidden: 8, outputs: 1 };
        let (x, y) = problem(1000);
        let rows: Vec<u32> = (0..1000).collect();
        let run = |optimizer, polish_iterations| {
            let cfg =
                OptimConfig { optimizer, max_epochs: 20, learning_rate: 1e-2, polish_iterations, ..Default::default() };
            let mut rng = SplitMix64::new(2);
            let init = Mlp::init(shape, &mut rng);
            let (mlp, rep) = train(init, Rows { x: &x, y: &y, fit: &rows, val: &[] }, &cfg, &mut rng);
            let pk = mlp.packing();
            (loss(&pk, mlp.packed(), pk.batch(&x, &y, &rows)), mlp.packed().to_vec(), rep.epochs)
        };
        let (adam, adam_p, _) = run(Optimizer::Adam, 0);
        let (none, none_p, _) = run(Optimizer::AdamLbfgs, 0);
        assert_eq!(adam_p, none_p, "no polish iterations: Adam's result");
        assert_eq!(adam, none);
        let (polished, _, epochs) = run(Optimizer::AdamLbfgs, 50);
        assert_eq!(epochs, 70, "20 Adam epochs + 50 L-BFGS iterations");
        assert!(polished < 0.8 * adam, "polished {polished} vs Adam {adam}");
    }

    #[test]
    fn counted_rows_give_the_loss_and_gradient_of_the_repeated_rows() {
        let shape = MlpShape { inputs: 2, hidden: 8, outputs: 1 };
        let (x, y) = problem(200);
        let mut rng = SplitMix64::new(4);
        let rows: Vec<u32> = (0..200).map(|_| rng.below(200) as u32).collect();
        let mlp = Mlp::init(shape, &mut rng);
        let pk = mlp.packing();
        let (mut want, mut got, mut scratch) = (vec![0f32; pk.len()], vec![0f32; pk.len()], vec![0f32; pk.len()]);
        let f_want = crate::mlp::loss_grad(&pk, mlp.packed(), pk.batch(&x, &y, &rows), 0.3, &mut want);
        let counted = CountedRows::new(Rows { x: &x, y: &y, fit: &rows, val: &[] });
        assert!(counted.groups.len() > 2, "a bootstrap sample repeats rows");
        let f_got = counted.loss_grad(&pk, mlp.packed(), 0.3, &mut got, &mut scratch);
        assert!((f_want - f_got).abs() < 1e-6 * f_want, "{f_want} vs {f_got}");
        for (w, g) in want.iter().zip(&got) {
            assert!((w - g).abs() < 1e-5 * (1.0 + w.abs()), "{w} vs {g}");
        }
    }

    #[test]
    fn training_is_deterministic_for_a_seed() {
        let shape = MlpShape { inputs: 2, hidden: 4, outputs: 1 };
        let (x, y) = problem(300);
        let rows: Vec<u32> = (0..250).collect();
        let val: Vec<u32> = (250..300).collect();
        for optimizer in [Optimizer::Adam, Optimizer::Lbfgs, Optimizer::AdamLbfgs] {
            let cfg = OptimConfig { optimizer, max_epochs: 20, ..Default::default() };
            let run = || {
                let mut rng = SplitMix64::new(5);
                let init = Mlp::init(shape, &mut rng);
                train(init, Rows { x: &x, y: &y, fit: &rows, val: &val }, &cfg, &mut rng).0
            };
            assert_eq!(run().params(), run().params(), "{optimizer:?}");
        }
    }
}
