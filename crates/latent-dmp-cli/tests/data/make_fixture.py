#!/usr/bin/env python3
"""Writes results_fixture.json: a synthetic `ReproduceResults` (schema version 1) with every
section filled with plausible shapes (not real results), for the report renderer's tests.

Standard library only; deterministic (seeded). Run: python3 make_fixture.py
"""
import json
import math
import random

rng = random.Random(7)


def r(x, d=5):
    return round(x, d)


METHODS = ["pca", "gtm", "ukr", "gplvm", "gplvm-back", "gpdm", "ss-gplvm"]
INITS = ["lines", "random", "pca", "isomap", "lle", "le"]
WIDTHS = list(range(1, 9))
LABELS = ["high", "low", "very low"]


def rows_fig6():
    rows = [("joint", "none"), ("pca", "none"), ("gtm", "none")]
    for m in ["ukr", "gplvm", "gplvm-back", "gpdm", "ss-gplvm"]:
        rows += [(m, i) for i in INITS]
    return rows


def ratio(m, w):
    if m == "ss-gplvm":
        base = 1.0 if w <= 5 else max(0.0, 1.0 - 0.25 * (w - 5))
        return min(1.0, max(0.0, base - 0.05 * rng.random()))
    base = {"joint": 0.45, "pca": 0.2}.get(m, 0.35)
    return min(1.0, max(0.0, base * math.exp(-0.25 * (w - 1)) + 0.1 * rng.random()))


fig6, fig6_p, margins = [], [], []
for m, i in rows_fig6():
    for w in WIDTHS:
        s = ratio(m, w)
        fig6.append({"method": m, "init": i, "width": w, "success_ratio": r(s, 4), "n_trials": 3 * (36 // (w + 1))})
        for scale in [0.5, 1.0, 2.0, 4.0]:
            margins.append({"margin_scale": scale, "method": m, "init": i, "width": w,
                            "success_ratio": r(min(1.0, s * scale ** 0.4), 4)})
    if m != "joint":
        p = 1e-4 if m == "ss-gplvm" else 0.3 + 0.6 * rng.random()
        fig6_p.append({"method": m, "init": i, "p_value": r(p, 6)})

PAPER = {
    "gplvm": [0.233, 2.080, 0.649, 0.221, 1.304, 0.708],
    "gplvm-back": [0.521, 0.324, 0.422, 0.748, 0.459, 0.894],
    "gpdm": [0.241, 12.461, 0.541, 0.411, 1.043, 0.419],
    "ss-gplvm": [0.022, 0.037, 0.058, 0.040, 0.019, 0.023],
}


def t2row(m, i, em, paper, er=3e-6):
    return {"method": m, "init": i, "latent_dim": 2,
            "e_r_mean": r(er, 9), "e_r_std": r(er * 1.5, 9), "e_r_median": r(er * 0.6, 9),
            "e_m_ls_mean": r(em * 0.4, 5), "e_m_ls_std": r(em * 0.6, 5), "e_m_ls_median": r(em * 0.2, 5),
            "e_m_js_mean": r(em, 5), "e_m_js_std": r(em * 1.4, 5), "e_m_js_median": r(em * 0.5, 5),
            "collapsed": False, "stop_reason": "max iterations (500)" if m not in ("joint", "pca") else "",
            "objective": r(-13000.0 - 300 * rng.random(), 3) if m not in ("joint", "pca") else 0.0,
            "paper_e_m_js_mean": paper}


table2 = [t2row("joint", "none", 0.81, 0.75, 0.0), t2row("pca", "none", 4.9, 5.38, 11.0)]
for m, vals in PAPER.items():
    for i, pv in zip(INITS, vals):
        table2.append(t2row(m, i, pv * (0.6 + 0.8 * rng.random()), pv))
table2[5]["collapsed"] = True

templates = {
    "line": [[r(-1 + 2 * k / 32), 0.0] for k in range(33)],
    "arc": [[r(math.cos(math.pi * (1 - k / 32))), r(math.sin(math.pi * k / 32))] for k in range(33)],
    "zigzag": [[r(-1 + 2 * k / 32), r(0.3 * ((k // 4) % 2))] for k in range(33)],
    "circle": [[r(math.cos(2 * math.pi * k / 33)), r(math.sin(2 * math.pi * k / 33))] for k in range(33)],
}
fig9a = []
for n, t in templates.items():
    for s2 in [1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0]:
        bad = 3.0 if n == "circle" else 1.0
        e = bad * (0.02 + 2.0 * s2 ** 0.8) * (0.8 + 0.4 * rng.random())
        fig9a.append({"template": n, "sigma2": s2, "e_m_js_mean": r(e, 6), "e_m_js_median": r(0.5 * e, 6)})


def punch(peak, n=33, noise=0.0):
    pts = []
    for k in range(n):
        t = k / (n - 1)
        x = 0.1 + 0.45 * math.sin(math.pi * t)
        y = -0.35 + (peak + 0.35) * math.sin(math.pi * t) + noise * rng.gauss(0, 1)
        pts.append([r(x, 4), r(y, 4), r(0.15 * t, 4)])
    return pts


peaks = {"high": 0.25, "low": 0.0, "very low": -0.2}
originals = [{"label": l, "peak_hand_height": p, "hand": punch(p, noise=0.01)} for l, p in peaks.items()]
interp = []
for k in range(1, 10):
    lam = k / 10
    p = 0.25 + lam * (-0.45)
    interp.append({"lambda": lam, "peak_hand_height": r(p, 4), "hand": punch(p)})
fig9b = {"interpolants": interp, "originals": originals, "dmp_learned": punch(0.25),
         "dmp_modulated": punch(-0.19), "templates": [[n, t] for n, t in templates.items()]}


def arm_move(x0, n=40, wobble=0.0):
    return [[r(x0 + wobble * math.sin(math.pi * k / (n - 1)), 4), r(0.2 + 0.4 * k / (n - 1), 4)] for k in range(n)]


xs = [0.3 + 0.01 * j for j in range(36)]
demo_idx = list(range(0, 36, 6))
fig5 = {"width": 5, "demos": [arm_move(xs[j]) for j in demo_idx],
        "targets": [arm_move(xs[j]) for j in range(36) if j not in demo_idx]}
gt_idx = [7, 8, 9, 10]
joint_angles = []
for name, wob in [("ground truth", 0.0), ("joint-space DMP", 0.6), ("SS-GPLVM DMP", 0.05)]:
    moves = []
    for j in gt_idx:
        moves.append([[r(0.3 * q + 0.02 * j + wob * 0.3 * math.sin(math.pi * k / 39) * (q % 3 - 1) + 0.5 * math.sin(q + 3 * k / 39), 4)
                       for q in range(7)] for k in range(40)])
    joint_angles.append([name, moves])
fig2 = {"width": 5, "ground_truth": [arm_move(xs[j]) for j in gt_idx],
        "joint": [arm_move(xs[j], wobble=0.03 + 0.01 * q) for q, j in enumerate(gt_idx)],
        "ss_gplvm": [arm_move(xs[j] + 0.001, wobble=0.002) for j in gt_idx],
        "joint_angles": joint_angles}


def scatter(init):
    pts, seq = [], []
    for s in range(3):
        for k in range(33):
            t = k / 32
            if init == "lines":
                p = [-1 + 2 * t, -0.5 + 0.5 * s]
            elif init == "random":
                p = [rng.gauss(0, 1), rng.gauss(0, 1)]
            else:
                a = 3.0 * t + s * 0.4 + INITS.index(init)
                p = [math.cos(a) * (1 + 0.3 * s), math.sin(2 * a) * 0.8 + 0.1 * rng.gauss(0, 1)]
            pts.append([r(p[0], 4), r(p[1], 4)])
            seq.append(s)
    return {"init": init, "points": pts, "sequence": seq, "labels": LABELS}


fig7 = [scatter(i) for i in INITS]


def latent_map(method, init, em):
    sc = scatter(init if method != "ss-gplvm" else "lines")
    nx = ny = 30
    x0, x1, y0, y1 = -1.5, 1.5, -1.2, 1.2
    lv = []
    for iy in range(ny):
        for ix in range(nx):
            x = x0 + (x1 - x0) * ix / (nx - 1)
            y = y0 + (y1 - y0) * iy / (ny - 1)
            d = min((x - p[0]) ** 2 + (y - p[1]) ** 2 for p in sc["points"])
            lv.append(r(math.log(1e-3 + 1 - math.exp(-d / 0.05)), 4))
    first = sc["points"][:33]
    learned = [[p[0], p[1]] for p in first]
    mod = []
    for s in (1, 2):
        tgt = sc["points"][33 * s:33 * s + 33]
        mod.append([[r(a[0] + (b[0] - a[0]) * 0.9, 4), r(a[1] + (b[1] - a[1]) * 0.9, 4)] for a, b in zip(first, tgt)])
    return {"method": method, "init": init, "e_m_js_mean": em, "scatter": sc, "learned": learned,
            "modulated": mod, "grid": {"x_min": x0, "x_max": x1, "y_min": y0, "y_max": y1,
                                       "nx": nx, "ny": ny, "log_variance": lv}}


fig8 = [latent_map("gplvm", "isomap", 0.2), latent_map("ss-gplvm", "random", 0.03)]

findings = [
    {"claim": "No standard DR method beats joint space on arm interpolation (Fig. 6)", "holds": True,
     "detail": "best non-SS mean ratio 0.31 vs joint 0.29; all p > 0.05"},
    {"claim": "SS-GPLVM keeps a high success ratio up to width 5", "holds": True,
     "detail": "mean ratio 0.97 over widths 1–5, p = 1e-4"},
    {"claim": "SS-GPLVM has the lowest e_m^JS for every init (Table II)", "holds": True,
     "detail": "SS-GPLVM 0.015–0.060 vs GPLVM 0.17–2.4"},
    {"claim": "GPLVM results depend strongly on the initialisation", "holds": False,
     "detail": "max/min e_m^JS over inits 3.1 (paper 9.4); threshold 5"},
    {"claim": "Interpolated punches have intermediate heights (Fig. 9(b))", "holds": True,
     "detail": "9 of 9 peaks between 0.25 m and −0.20 m, monotone in λ"},
]

res = {
    "format_version": 1,
    "config": {"quick": False, "seed": 20090601, "iterations": 500, "methods": ["joint"] + METHODS,
               "inits": INITS, "widths": WIDTHS, "max_offsets": 3, "arm_samples": 40, "punch_frames": 33,
               "latent_dim": 2, "sigma2": 0.001,
               "margins": "end-effector within 1 cm of the target path at every sample; elbow angle within 5° of the IK solution",
               "notes": ["Synthetic fixture for the report renderer's tests — not results.",
                         "UKR bandwidth by leave-one-out cross-validation."]},
    "timing": {"total_seconds": 1834.2, "arm_seconds": 1321.0, "punch_seconds": 498.7, "n_fits": 612,
               "mean_fit_seconds": [["gplvm", 0.91], ["gplvm-back", 1.12], ["gpdm", 1.73], ["ss-gplvm", 0.98],
                                    ["pca", 0.0004], ["gtm", 0.21], ["ukr", 0.35]],
               "gpy_estimate_seconds": 14310.0, "threads": 2},
    "fig6": fig6, "fig6_pvalues": fig6_p, "fig6_margins": margins, "table2": table2,
    "fig9a": fig9a, "fig9b": fig9b, "fig2": fig2, "fig5": fig5, "fig7": fig7, "fig8": fig8,
    "findings": findings,
}

with open(__file__.replace("make_fixture.py", "results_fixture.json"), "w") as f:
    json.dump(res, f, separators=(",", ":"), ensure_ascii=False)
    f.write("\n")
