#!/usr/bin/env python3
"""scikit-learn peer of `slamcorr bench correct` (DESIGN §9): trains 5 x MLPRegressor
[30 x 25 x 2] (tanh, Adam, early stopping, the paper's ensemble: each member its own seed and
bootstrap sample) on the design matrices `slamcorr bench correct --dump DIR` wrote, and reports
the training time and the held-out RMSE of the ensemble mean (standardised target units), the
same numbers slamcorr prints.

Usage: bench/sklearn_setup.sh /tmp/skl-venv
       slamcorr bench correct --dump /tmp/dump
       /tmp/skl-venv/bin/python bench/sklearn_mlp.py /tmp/dump
"""
import sys
import time
import warnings

import numpy as np
from sklearn.neural_network import MLPRegressor

d = sys.argv[1]
# "defaults": scikit-learn's defaults with early stopping; "matched": the fixed budget of
# `slamcorr bench correct --lr 1e-2 --epochs 15` (Adam 1e-2, 15 epochs, no early stopping).
mode = sys.argv[2] if len(sys.argv) > 2 else "defaults"
x, y = np.load(f"{d}/x_train.npy"), np.load(f"{d}/y_train.npy")
xt, yt = np.load(f"{d}/x_test.npy"), np.load(f"{d}/y_test.npy")
members, hidden = 5, 25
times, rmses = [], []
for rep in range(3):
    start = time.perf_counter()
    preds = []
    for m in range(members):
        rng = np.random.default_rng(1000 * rep + m)
        idx = rng.integers(0, len(x), len(x))
        if mode == "matched":
            net = MLPRegressor(hidden_layer_sizes=(hidden,), activation="tanh", solver="adam",
                               alpha=1e-4, batch_size=200, learning_rate_init=1e-2, max_iter=15,
                               early_stopping=False, random_state=1000 * rep + m)
        else:
            net = MLPRegressor(hidden_layer_sizes=(hidden,), activation="tanh", solver="adam",
                               alpha=1e-4, batch_size=200, learning_rate_init=1e-3, max_iter=200,
                               early_stopping=True, validation_fraction=0.15, n_iter_no_change=10,
                               random_state=1000 * rep + m)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ConvergenceWarning of the fixed budget
            net.fit(x[idx], y[idx])
        preds.append(net.predict(xt))
    times.append(time.perf_counter() - start)
    mean = np.mean(preds, axis=0)
    rmses.append(float(np.sqrt(np.mean((mean - yt) ** 2))))
print(f"sklearn ({mode}) {members} x [{x.shape[1]} x {hidden} x {y.shape[1]}] on {len(x)} frames: "
      f"median {np.median(times):.2f} s (runs {', '.join(f'{t:.2f}' for t in times)}), "
      f"held-out RMSE {np.median(rmses):.4f} std units")
