#!/usr/bin/env python3
"""scikit-learn peer of `slamcorr bench correct` (docs/design.md §9, BENCHMARKS.md "learn"): trains the
paper's ensemble, 5 x MLPRegressor [30 x 25 x 2] (tanh, Adam; each member its own seed and
bootstrap sample), on the standardised design matrices `slamcorr bench correct --dump DIR`
wrote, and reports the training wall time and the held-out RMSE of the ensemble mean
(standardised target units), the numbers slamcorr prints.

Usage:
  bench/sklearn_setup.sh /tmp/skl-venv
  slamcorr bench correct --dump /tmp/dump
  /tmp/skl-venv/bin/python bench/sklearn_mlp.py /tmp/dump defaults [--threads N] [--reps R]
  /tmp/skl-venv/bin/python bench/sklearn_mlp.py /tmp/dump fixed LR EPOCHS BATCH [--threads N] [--reps R]
  /tmp/skl-venv/bin/python bench/sklearn_mlp.py /tmp/dump lbfgs MAX_ITER [--threads N] [--reps R]
  /tmp/skl-venv/bin/python bench/sklearn_mlp.py /tmp/dump lbfgs-port MAX_ITER [--threads N] [--reps R]
  /tmp/skl-venv/bin/python bench/sklearn_mlp.py /tmp/dump sweep [--threads N]

"defaults": scikit-learn's defaults (Adam lr 1e-3, batch 200, <= 200 epochs) with its early
stopping (10 % random validation rows, 10 epochs patience). "fixed": a fixed budget, no
validation split, all rows bootstrapped (what `slamcorr bench correct --val 0` does).
"lbfgs": scikit-learn's full-batch L-BFGS solver, MAX_ITER iterations (no early stopping).
"lbfgs-port": "lbfgs" with scipy.optimize.minimize replaced by a numpy port of slamcorr's L-BFGS
(two-loop recursion, memory 10, Armijo backtracking from the unit step): the same loss, initial
weights and bootstraps, only the optimiser differs.
"sweep": "fixed" over lr {1e-3, 3e-3, 1e-2, 3e-2} x epochs {15, 30, 60, 120} x batch {200}
and "lbfgs" over max_iter {100, 200, 400, 800}, one repetition each: scikit-learn's best
held-out RMSE over it is the time-to-accuracy threshold ("sweep-lbfgs": the L-BFGS part only).

--threads N sets OMP_NUM_THREADS, OPENBLAS_NUM_THREADS and MKL_NUM_THREADS before numpy loads
(threadpoolctl reports what BLAS actually uses); scikit-learn's MLP itself is single-threaded
apart from BLAS.
"""
import os
import sys

args = sys.argv[1:]


def option(name, default):
    if name in args:
        i = args.index(name)
        value = args[i + 1]
        del args[i : i + 2]
        return value
    return default


threads = option("--threads", None)
reps = int(option("--reps", "3"))
if threads is not None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = threads

import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import scipy.optimize  # noqa: E402
import sklearn  # noqa: E402
from sklearn.neural_network import MLPRegressor  # noqa: E402
from threadpoolctl import threadpool_info  # noqa: E402

d, mode = args[0], args[1] if len(args) > 1 else "defaults"
x, y = np.load(f"{d}/x_train.npy"), np.load(f"{d}/y_train.npy")
xt, yt = np.load(f"{d}/x_test.npy"), np.load(f"{d}/y_test.npy")
members, hidden = 5, 25
pools = ", ".join(f"{p['internal_api']} {p['num_threads']} threads" for p in threadpool_info())
print(f"scikit-learn {sklearn.__version__}, numpy {np.__version__}; thread pools: {pools}")


def run(make, rep):
    """Trains the ensemble once; returns (seconds, held-out RMSE, CPU seconds)."""
    start, cpu = time.perf_counter(), time.process_time()
    preds = []
    for m in range(members):
        rng = np.random.default_rng(1000 * rep + m)
        idx = rng.integers(0, len(x), len(x))
        net = make(1000 * rep + m)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ConvergenceWarning of a fixed budget
            net.fit(x[idx], y[idx])
        preds.append(net)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    mean = np.mean([net.predict(xt) for net in preds], axis=0)
    return seconds, float(np.sqrt(np.mean((mean - yt) ** 2))), cpu


def fixed(lr, epochs, batch):
    return lambda seed: MLPRegressor(
        hidden_layer_sizes=(hidden,), activation="tanh", solver="adam", alpha=1e-4,
        batch_size=batch, learning_rate_init=lr, max_iter=epochs, early_stopping=False,
        n_iter_no_change=10**9, tol=0.0, random_state=seed)


def lbfgs(iters):
    return lambda seed: MLPRegressor(
        hidden_layer_sizes=(hidden,), activation="tanh", solver="lbfgs", alpha=1e-4,
        max_iter=iters, max_fun=10**9, tol=0.0, random_state=seed)


def slamcorr_lbfgs(fun, x0, method=None, jac=None, options=None, args=()):
    """scipy.optimize.minimize's interface, slamcorr's L-BFGS (crates/learn/src/optim.rs)."""
    def fg(p):
        f, g = fun(p, *args)
        return float(f), np.asarray(g, np.float64)

    p = np.asarray(x0, np.float64).copy()
    f, g = fg(p)
    s_hist, y_hist, rho = [], [], []
    for _ in range(options["maxiter"]):
        q, a = g.copy(), [0.0] * len(s_hist)
        for k in reversed(range(len(s_hist))):
            a[k] = rho[k] * (s_hist[k] @ q)
            q -= a[k] * y_hist[k]
        q *= (s_hist[-1] @ y_hist[-1]) / (y_hist[-1] @ y_hist[-1]) if s_hist else 1 / np.linalg.norm(g)
        for k in range(len(s_hist)):
            q += (a[k] - rho[k] * (y_hist[k] @ q)) * s_hist[k]
        d, step = -q, 1.0
        slope = g @ d
        for _ in range(30):
            f_new, g_new = fg(p + step * d)
            if f_new <= f + 1e-4 * step * slope:
                break
            step *= 0.5
        s, yv = step * d, g_new - g
        if s @ yv > 1e-12:
            if len(s_hist) == 10:
                s_hist.pop(0), y_hist.pop(0), rho.pop(0)
            s_hist.append(s), y_hist.append(yv), rho.append(1 / (s @ yv))
        p, f, g = p + s, f_new, g_new
    fun(p, *args)
    return scipy.optimize.OptimizeResult(x=p, fun=f, nit=options["maxiter"], status=1, success=False, message="max_iter")


def defaults(seed):
    return MLPRegressor(hidden_layer_sizes=(hidden,), activation="tanh", solver="adam",
                        early_stopping=True, random_state=seed)


def report(label, results):
    times = [t for t, _, _ in results]
    rmses = [r for _, r, _ in results]
    cpus = [c for _, _, c in results]
    print(f"sklearn {label}: {members} x [{x.shape[1]} x {hidden} x {y.shape[1]}] on {len(x)} frames: "
          f"median {np.median(times):.2f} s (runs {', '.join(f'{t:.2f}' for t in times)}; "
          f"CPU {', '.join(f'{c:.2f}' for c in cpus)} s), "
          f"held-out RMSE {np.median(rmses):.4f} (runs {', '.join(f'{r:.4f}' for r in rmses)})",
          flush=True)


if mode == "defaults":
    report("defaults (Adam 1e-3, batch 200, early stopping)", [run(defaults, r) for r in range(reps)])
elif mode == "fixed":
    lr, epochs, batch = float(args[2]), int(args[3]), int(args[4])
    report(f"fixed lr {lr:g} epochs {epochs} batch {batch}", [run(fixed(lr, epochs, batch), r) for r in range(reps)])
elif mode == "lbfgs":
    iters = int(args[2])
    report(f"lbfgs max_iter {iters}", [run(lbfgs(iters), r) for r in range(reps)])
elif mode == "lbfgs-port":
    import sklearn.neural_network._multilayer_perceptron as mlp_module
    from types import SimpleNamespace
    mlp_module.scipy = SimpleNamespace(optimize=SimpleNamespace(minimize=slamcorr_lbfgs))
    iters = int(args[2])
    report(f"lbfgs-port max_iter {iters}", [run(lbfgs(iters), r) for r in range(reps)])
elif mode == "sweep":
    for lr in (1e-3, 3e-3, 1e-2, 3e-2):
        for epochs in (15, 30, 60, 120):
            report(f"fixed lr {lr:g} epochs {epochs} batch 200", [run(fixed(lr, epochs, 200), 0)])
    for iters in (100, 200, 400, 800):
        report(f"lbfgs max_iter {iters}", [run(lbfgs(iters), 0)])
elif mode == "sweep-lbfgs":
    for iters in (100, 200, 400, 800):
        report(f"lbfgs max_iter {iters}", [run(lbfgs(iters), 0)])
else:
    sys.exit(f"unknown mode {mode!r} (defaults, fixed, lbfgs, lbfgs-port, sweep, sweep-lbfgs)")
