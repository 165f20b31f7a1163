"""Independent implementation (numpy, 3x3 homogeneous matrices) of the frame metrics of docs/design.md §3
and of the KITTI devkit's segment metric, on the 2D projection of ../shared/data/README.md, for
SiMpLE (simple_online) against the ground truth of KITTI sequences 00-10.

Written from the specs, not from the Rust code: poses become SE(2) matrices, displacements
inv(X_{t-1}) X_t, frame errors inv(D_est) D_gt (= δ ⊖ δ̂), the devkit loop as in
evaluate_odometry.cpp (dist accumulated on the gt positions; first frames every 10; last frame =
first index whose distance exceeds dist[first] + len; E = inv(Δ_est) Δ_gt; t_err = |t(E)|/len,
r_err = |angle(E)| / len, the angle by atan2 of the rotation's entries). Also reports the devkit's
own angle formula acos(clamp((tr R(E)_3x3 - 1)/2)) (R embedded in 3D as a rotation about one axis),
which loses ~1e-9 relative on small angles, and the devkit figure with float32 distances (the
devkit's own type), for comparison.

Run from the repository root:  bench/.venv/bin/python crates/metrics/tests/golden/kitti_independent/make.py
Writes crates/metrics/tests/golden/kitti_independent/simple_online.json
"""
import json, math, os, sys
import numpy as np

root = os.path.dirname(os.path.abspath(__file__))
repo = os.path.abspath(os.path.join(root, "../../../../.."))
data = os.path.join(repo, "../shared/data/kitti")


def load(path):
    m = np.loadtxt(path).reshape(-1, 3, 4)
    x, y = m[:, 2, 3], -m[:, 0, 3]                 # (X, Y) = (t_z, -t_x)
    yaw = np.arctan2(-m[:, 0, 2], m[:, 2, 2])      # atan2(-R[0][2], R[2][2])
    T = np.zeros((len(m), 3, 3))
    c, s = np.cos(yaw), np.sin(yaw)
    T[:, 0, 0], T[:, 0, 1], T[:, 0, 2] = c, -s, x
    T[:, 1, 0], T[:, 1, 1], T[:, 1, 2] = s, c, y
    T[:, 2, 2] = 1.0
    return T


def angle(T):
    return math.atan2(T[1, 0], T[0, 0])


def frame_metrics(gt, est):
    D = np.linalg.inv(gt[:-1]) @ gt[1:]
    Dh = np.linalg.inv(est[:-1]) @ est[1:]
    E = np.linalg.inv(Dh) @ D                      # ε = δ ⊖ δ̂ = δ̂⁻¹ δ
    lin = E[:, 0, 2]
    rot = np.arctan2(E[:, 1, 0], E[:, 0, 0])
    lat = E[:, 1, 2]
    comp = lambda v: {"mae": float(np.mean(np.abs(v))), "rmse": float(np.sqrt(np.mean(v * v))), "msd": float(np.mean(v))}
    return {"frames": int(len(E)), "lin_m": comp(lin), "rot_rad": comp(rot), "lateral_m": comp(lat)}


def kitti(gt, est, dtype, angle_by_acos=False):
    lengths = [100, 200, 300, 400, 500, 600, 700, 800]
    dist = [dtype(0.0)]
    for i in range(1, len(gt)):
        dx = gt[i - 1, 0, 2] - gt[i, 0, 2]
        dy = gt[i - 1, 1, 2] - gt[i, 1, 2]
        dist.append(dtype(dist[i - 1] + dtype(math.sqrt(dx * dx + dy * dy))))
    errs = []
    for first in range(0, len(gt), 10):
        for L in lengths:
            last = -1
            for i in range(first, len(dist)):
                if dist[i] > dist[first] + dtype(L):
                    last = i
                    break
            if last == -1:
                continue
            dg = np.linalg.inv(gt[first]) @ gt[last]
            de = np.linalg.inv(est[first]) @ est[last]
            E = np.linalg.inv(de) @ dg
            if angle_by_acos:
                # the devkit: embed in 3D (rotation about one axis, trace = 2 cos θ + 1)
                d = 0.5 * ((E[0, 0] + E[1, 1] + 1.0) - 1.0)
                r = math.acos(max(min(d, 1.0), -1.0))
            else:
                r = abs(angle(E))
            t = math.hypot(E[0, 2], E[1, 2])
            errs.append((L, t / L, r / L))
    if not errs:
        return None
    out = {
        "segments": len(errs),
        "t_err_pct": 100.0 * sum(e[1] for e in errs) / len(errs),
        "r_err_deg_per_100m": math.degrees(sum(e[2] for e in errs) / len(errs)) * 100.0,
        "per_length": [],
    }
    for L in lengths:
        sel = [e for e in errs if e[0] == L]
        if sel:
            out["per_length"].append({
                "length_m": float(L), "segments": len(sel),
                "t_err_pct": 100.0 * sum(e[1] for e in sel) / len(sel),
                "r_err_deg_per_100m": math.degrees(sum(e[2] for e in sel) / len(sel)) * 100.0,
            })
    return out


doc = {"note": __doc__.strip().splitlines()[0], "numpy": np.__version__, "sequences": {}}
for seq in [f"{i:02d}" for i in range(11)]:
    gt = load(os.path.join(data, "poses", f"{seq}.txt"))
    est = load(os.path.join(data, "simple_online", f"{seq}.txt"))
    k64 = kitti(gt, est, float)
    k32 = kitti(gt, est, np.float32)
    kacos = kitti(gt, est, float, angle_by_acos=True)
    doc["sequences"][seq] = {
        **frame_metrics(gt, est),
        "kitti": k64,
        "kitti_float32_distances": {k: k32[k] for k in ("segments", "t_err_pct", "r_err_deg_per_100m")},
        "kitti_acos_angle": {k: kacos[k] for k in ("segments", "t_err_pct", "r_err_deg_per_100m")},
    }
    f = doc["sequences"][seq]
    print(seq, f["frames"], "lin rmse cm %.6f msd cm %.6f rot rmse deg %.7f" % (f["lin_m"]["rmse"] * 100, f["lin_m"]["msd"] * 100, math.degrees(f["rot_rad"]["rmse"])),
          "kitti %d %.6f %% %.6f deg/100m | f32: %d %.6f %.6f | acos r_err rel diff %.1e" % (k64["segments"], k64["t_err_pct"], k64["r_err_deg_per_100m"], k32["segments"], k32["t_err_pct"], k32["r_err_deg_per_100m"], abs(kacos["r_err_deg_per_100m"] / k64["r_err_deg_per_100m"] - 1)))
with open(os.path.join(root, "simple_online.json"), "w") as fh:
    json.dump(doc, fh, indent=1)
    fh.write("\n")
