#!/usr/bin/env python3
"""Side-by-side benchmark of latent-dmp against its anchors, with agreement checks.

Usually started by ``bench/anchors/run.sh``, which creates the Python environment and builds
the Rust example first. Direct use (from the repository root):

    python bench/anchors/compare.py --rust target/release/examples/anchor_workloads

Workloads (identical inputs on both sides; the anchor data set is
``crates/latent-dmp/tests/data/anchors/gplvm_anchor_data.csv``, 99 x 57 = 3 sequences x 33):

1. GPLVM fit: rbf + bias + white kernel, centred data, N(0, 1) latent prior, whitened PPCA start
   (GPmat ``ppcaEmbed``), 500 SCG iterations. GPy 1.15 with the GPmat-like model of the
   anchors and paramz SCG forced to 500 iterations (xtol = ftol = gtol = 0); latent-dmp with
   netlab SCG and both tolerances 0. Agreement: final objective within 0.5 %, white variance
   within 5 %.
2. One objective + gradient at the PPCA start. Agreement: latent-dmp's objective within 1e-6
   (relative) of the numpy reference value 1452.951092762787 (GPy's differs by ~1e-7 relative
   because it adds a 1e-8 jitter to K).
3. Embeddings, q = 2: PCA (whitened), Isomap(k = 8), LLE(k = 8, reg = 1e-3 always, dense
   eigensolver), Laplacian eigenmaps / SpectralEmbedding(k = 6) on the heat-kernel affinity
   with sigma = 0.19 on squared edge lengths divided by their maximum (drtoolbox convention,
   latent-dmp's default). scikit-learn is timed including the affinity construction, as
   latent-dmp's timing includes its kNN graph. Agreement: relative Procrustes residual
   (optimal rotation/reflection and scale) and the correlation of the pairwise distances of
   the two embeddings, after standardising the scikit-learn columns.
4. DMP, 57 dims x 33 samples over 1 s, 20 basis functions, alpha = 25, beta = 6.25: a smooth
   random demonstration (fixed seed) is learned, reproduced, and generated with a new start
   and goal (amplitude ratios (g - z0)/(g* - z0*) from 0.71 to 1.90). Anchors:
   movement-primitives 0.9.1 (default step function, Cython RK4, dt = 1/32) and pydmps 0.2
   (Euler, dt = 1/256; its samples at multiples of 1/32 are compared). Agreement: latent-dmp's
   reproduction nMSE is at most each anchor's; generalisation nMSE against the affine-scaled
   demonstration z0 + r (y* - z0*) (the exact answer under the paper's scaling) is reported
   for every library.

5. Obstacle avoidance on the arm scenes of latent-dmp's coupling benchmark
   (``latent_dmp::experiments::coupling``; 100 scenes, 12 with ``--quick``): for each scene
   the Rust side exports the flange path of the request (the ground-truth movement the
   Cartesian baseline learns, 30 samples over T = 1 s) and the sphere (radius, phase on the
   unperturbed path). movement-primitives 0.9.1 learns a 3-D ``DMP`` on that path (20 weights
   per dimension, RK4 at the benchmark's 2 ms control step) and runs it to 1.5 T with its own
   ``CouplingTermObstacleAvoidance3D`` (a point obstacle: the sphere's centre, placed on its
   own unperturbed path at the scene's phase), at its default gamma = 1000 and at
   latent-dmp's gamma, beta = 20/pi. Success as in the Rust benchmark, without the IK's
   swivel and orientation constraints (the anchor has no arm): no sample inside the sphere
   and the flange at 1.5 T within 1 cm of the unperturbed run's; scenes whose sphere holds the
   start or the end of the unperturbed run are left out. Reported against the latent model's
   and the Cartesian + IK baseline's success and wall time per coupled control step.

Times are medians over repetitions (many for fast workloads). BLAS and OpenMP run
single-threaded on the Python side (threadpoolctl and the environment; set before numpy is
imported), as the numerics inside one latent-dmp fit are sequential.

Prints a table (anchor time, latent-dmp time, ratio = anchor / latent-dmp) and the agreement
checks; writes the full record as JSON (``--out``). Exit status 1 if an agreement check fails.
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings

# Single-threaded BLAS / OpenMP: must be set before numpy, scipy or GPy load their runtimes.
for _k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_k] = "1"

import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA_CSV = os.path.join(ROOT, "crates", "latent-dmp", "tests", "data", "anchors",
                        "gplvm_anchor_data.csv")
SEQ_LENGTHS = [33, 33, 33]
Q = 2
F_REF_AT_INIT = 1452.951092762787   # numpy reference (anchors' gplvm_reference.py)

# DMP workload
DMP_DIMS, DMP_SAMPLES, DMP_SEED = 57, 33, 20091207
DMP_BASIS, ALPHA, BETA = 20, 25.0, 6.25
PYDMPS_DT = 1.0 / 256.0

# Agreement thresholds
TOL_FIT_OBJECTIVE = 5e-3        # relative, final objective of the 500-iteration fit
TOL_FIT_WHITE = 5e-2            # relative, final white-noise variance
TOL_OBJ_AT_INIT = 1e-6          # relative, objective at the PPCA start vs the reference
# (max Procrustes residual, min distance correlation); measured agreement is 1e-13 .. 1e-9
TOL_EMBED = {
    "pca": (1e-10, 1.0 - 1e-12),
    "isomap": (1e-10, 1.0 - 1e-12),
    "lle": (1e-6, 1.0 - 1e-9),
    "le": (1e-8, 1.0 - 1e-10),
}


# --------------------------------------------------------------------------- helpers
def median_time(fn, reps, min_total=0.0, max_reps=None):
    """Median wall time (s) of ``fn()``; at least ``reps`` calls, more until ``min_total``
    seconds have been spent (up to ``max_reps``). Returns ((median, fastest), n_calls,
    last result)."""
    ts, out = [], None
    max_reps = max_reps or max(reps, 100000)
    while len(ts) < reps or (sum(ts) < min_total and len(ts) < max_reps):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return (float(np.median(ts)), float(np.min(ts))), len(ts), out


def nmse(ref, est):
    """Mean over dimensions of MSE / population variance of the reference (as latent-dmp's
    ``dmp::nmse``; numerically constant dimensions skipped)."""
    ref, est = np.asarray(ref), np.asarray(est)
    var = ref.var(0)
    keep = var > 1e-24 * np.maximum(1.0, np.abs(ref).max(0) ** 2)
    return float(np.mean(((ref - est) ** 2).mean(0)[keep] / var[keep]))


def standardise(x):
    """Zero-mean, unit sample-variance columns (as latent-dmp's init::standardise)."""
    x = np.asarray(x, float)
    x = x - x.mean(0)
    return x / x.std(0, ddof=1)


def procrustes_residual(a, b):
    """min over scale s and orthogonal R of ||a - s b R||_F / ||a||_F."""
    u, s, vt = np.linalg.svd(b.T @ a)
    r = u @ vt
    scale = s.sum() / np.sum(b * b)
    return float(np.linalg.norm(a - scale * b @ r) / np.linalg.norm(a))


def distance_correlation(a, b):
    """Pearson correlation of the pairwise Euclidean distances of two embeddings."""
    from scipy.spatial.distance import pdist
    return float(np.corrcoef(pdist(a), pdist(b))[0, 1])


def ppca_embed(y, q):
    """GPmat mltools/ppcaEmbed (N >= d): whitened PCA from eig(cov(Y)), N - 1 normalisation;
    signs with the first row positive."""
    yc = y - y.mean(0)
    v, u = np.linalg.eigh(np.cov(yc.T))
    order = np.argsort(v)[::-1]
    v, u = np.maximum(v[order], 0.0), u[:, order]
    x = yc @ u[:, :q] / np.sqrt(v[:q])
    return x * (np.sign(x[0])[None, :] + (x[0] == 0))


def heat_affinity(y, k=6, sigma=0.19):
    """Symmetrised k-NN graph, squared edge lengths divided by their maximum, heat kernel."""
    from sklearn.neighbors import kneighbors_graph
    g = kneighbors_graph(y, k, mode="distance").toarray()
    g = np.maximum(g, g.T)
    mask = g > 0
    d2 = g ** 2
    d2 = d2 / d2[mask].max()
    w = np.zeros_like(g)
    w[mask] = np.exp(-d2[mask] / (2.0 * sigma ** 2))
    return w


def machine_info():
    import scipy
    import sklearn
    import threadpoolctl
    info = dict(python=sys.version.split()[0], numpy=np.__version__, scipy=scipy.__version__,
                sklearn=sklearn.__version__, threadpoolctl=threadpoolctl.__version__,
                platform=platform.platform(), nproc=os.cpu_count(),
                loadavg_start="%.2f %.2f %.2f" % os.getloadavg())
    for mod in ("GPy", "paramz", "movement_primitives"):
        try:
            info[mod] = __import__(mod).__version__
        except Exception as e:  # pragma: no cover
            info[mod] = "unavailable: %r" % e
    try:
        from importlib.metadata import version
        info["pydmps"] = version("pydmps")
    except Exception as e:  # pragma: no cover
        info["pydmps"] = "unavailable: %r" % e
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    info["blas"] = [(d["internal_api"], d.get("version"), d["num_threads"])
                    for d in threadpoolctl.threadpool_info()]
    return info


# --------------------------------------------------------------------------- DMP workload
def dmp_workload():
    """Smooth random demonstration (min-jerk transition plus sinusoids under the window
    64 s^3 (1 - s)^3, so it starts and ends at rest), a new start and a new goal with
    amplitude ratios 0.71 .. 1.90, and the affine-scaled demonstration for that modulation."""
    rng = np.random.default_rng(DMP_SEED)
    t = np.linspace(0.0, 1.0, DMP_SAMPLES)
    s = t[:, None]
    z0 = rng.uniform(-1.0, 1.0, DMP_DIMS)
    gap = rng.uniform(0.3, 2.0, DMP_DIMS) * rng.choice([-1.0, 1.0], DMP_DIMS)
    amp = rng.uniform(-0.5, 0.5, (2, DMP_DIMS))
    phs = rng.uniform(0.0, 2.0 * np.pi, (2, DMP_DIMS))
    mj = s ** 3 * (10.0 - 15.0 * s + 6.0 * s ** 2)
    win = 64.0 * (s * (1.0 - s)) ** 3
    waves = sum(amp[k] * np.sin(2.0 * np.pi * (k + 1) * s + phs[k]) for k in range(2))
    demo = z0 + gap * mj + win * waves
    ratio = rng.permutation(np.linspace(0.71, 1.90, DMP_DIMS))
    new_z0 = demo[0] + rng.uniform(-0.5, 0.5, DMP_DIMS)
    new_g = new_z0 + ratio * (demo[-1] - demo[0])
    target = new_z0 + ratio * (demo - demo[0])
    return dict(times=t, demo=demo, z0=new_z0, g=new_g, ratio=ratio, target=target)


def run_movement_primitives(w, reps):
    from movement_primitives.dmp import DMP
    t, demo = w["times"], w["demo"]

    def learn():
        d = DMP(n_dims=DMP_DIMS, execution_time=1.0, dt=1.0 / (DMP_SAMPLES - 1),
                n_weights_per_dim=DMP_BASIS, alpha_y=ALPHA, beta_y=BETA)
        d.imitate(t, demo)
        return d

    t_learn, n_learn, d = median_time(learn, reps, min_total=1.0)
    d.configure(start_y=demo[0], goal_y=demo[-1])
    _, repro = d.open_loop()

    def generate():
        d.configure(start_y=w["z0"], goal_y=w["g"])
        return d.open_loop()[1]

    t_gen, n_gen, gen = median_time(generate, reps, min_total=1.0)
    assert repro.shape == demo.shape and gen.shape == demo.shape, (repro.shape, gen.shape)
    return dict(learn_s=t_learn, learn_reps=n_learn, generate_s=t_gen, generate_reps=n_gen,
                repro_nmse=nmse(demo, repro), gen_nmse=nmse(w["target"], gen),
                note="default step function (rk4-cython), dt = 1/32")


def run_mp_rollouts(w, reps, n_dims=59, n_rollouts=1000):
    """1000 rollouts of a joint-space DMP of the punch model's size (59 dimensions, 33
    samples, 20 weights per dimension) in movement_primitives: per rollout the weights are
    set to a perturbation of the learned ones and DMP.open_loop integrates the movement
    (no decoding, no cost: the part of a policy-improvement rollout that it offers)."""
    from movement_primitives.dmp import DMP
    t = w["times"]
    demo = np.tile(w["demo"], (1, (n_dims + DMP_DIMS - 1) // DMP_DIMS))[:, :n_dims]
    d = DMP(n_dims=n_dims, execution_time=1.0, dt=1.0 / (DMP_SAMPLES - 1),
            n_weights_per_dim=DMP_BASIS, alpha_y=ALPHA, beta_y=BETA)
    d.imitate(t, demo)
    d.configure(start_y=demo[0], goal_y=demo[-1])
    w0 = d.get_weights().copy()
    rng = np.random.default_rng(DMP_SEED)
    eps = rng.standard_normal((n_rollouts, w0.size)) * 0.1 * np.abs(w0).mean()

    def rollouts():
        last = None
        for e in eps:
            d.set_weights(w0 + e)
            last = d.open_loop()[1]
        return last

    t_roll, n_roll, last = median_time(rollouts, max(1, reps // 10), min_total=1.0)
    assert last.shape == demo.shape, last.shape
    return dict(s=t_roll, reps=n_roll, rollouts=n_rollouts, dims=n_dims,
                samples=DMP_SAMPLES, basis=DMP_BASIS)


def run_pydmps(w, reps):
    import pydmps.dmp_discrete
    demo = w["demo"]
    stride = round((1.0 / (DMP_SAMPLES - 1)) / PYDMPS_DT)      # 8 steps per demo interval

    def sample(track, y0):
        # rollout()'s row k is the state at time (k + 1) dt; t = 0 is the start y0.
        return np.vstack([y0, track[stride - 1::stride]])

    def learn():
        d = pydmps.dmp_discrete.DMPs_discrete(n_dmps=DMP_DIMS, n_bfs=DMP_BASIS, dt=PYDMPS_DT,
                                              ay=np.full(DMP_DIMS, ALPHA),
                                              by=np.full(DMP_DIMS, BETA))
        d.imitate_path(y_des=demo.T.copy())
        return d

    t_learn, n_learn, d = median_time(learn, max(3, reps // 10), min_total=1.0)
    repro = sample(d.rollout()[0], d.y0)
    y0_demo, g_demo = d.y0.copy(), d.goal.copy()

    def generate():
        d.y0, d.goal = w["z0"].copy(), w["g"].copy()
        return sample(d.rollout()[0], d.y0)

    t_gen, n_gen, gen = median_time(generate, max(3, reps // 10), min_total=1.0)
    d.y0, d.goal = y0_demo, g_demo
    assert repro.shape == demo.shape and gen.shape == demo.shape, (repro.shape, gen.shape)
    return dict(learn_s=t_learn, learn_reps=n_learn, generate_s=t_gen, generate_reps=n_gen,
                repro_nmse=nmse(demo, repro), gen_nmse=nmse(w["target"], gen),
                note="Euler, dt = 1/256")


# --------------------------------------------------------------------------- GPLVM (GPy)
def gpy_model(y, x0):
    """The GPmat-like GPy model of the anchors: rbf(gamma = 1, var = 1) + bias(e^-2) + white
    (Gaussian noise e^-2), centred data, N(0, 1) prior on the latent points."""
    import GPy
    k = GPy.kern.RBF(Q, variance=1.0, lengthscale=1.0, ARD=False) + \
        GPy.kern.Bias(Q, variance=np.exp(-2))
    m = GPy.models.GPLVM(y - y.mean(0), Q, X=x0.copy(), kernel=k)
    m.likelihood.variance = np.exp(-2)
    m.X.set_prior(GPy.priors.Gaussian(0.0, 1.0), warning=False)
    return m


def run_gpy(y, fit_reps, eval_reps):
    x0 = ppca_embed(y, Q)
    m = gpy_model(y, x0)
    x = m.optimizer_array.copy()
    f0, _ = m._objective_grads(x)
    t_eval, n_eval, _ = median_time(lambda: m._objective_grads(x), eval_reps, min_total=1.0)

    def fit():
        mm = gpy_model(y, x0)
        opt = mm.optimize(optimizer="scg", max_iters=500, xtol=0.0, ftol=0.0, gtol=0.0)
        return mm, opt

    t_fit, n_fit, (mm, opt) = median_time(fit, fit_reps)
    return dict(objective_at_init=float(f0), eval_s=t_eval, eval_reps=n_eval, fit_s=t_fit,
                fit_reps=n_fit, objective=float(mm.objective_function()),
                white_variance=float(mm.likelihood.variance.values[0]),
                rbf_variance=float(mm.kern.rbf.variance.values[0]),
                rbf_lengthscale=float(mm.kern.rbf.lengthscale.values[0]),
                bias_variance=float(mm.kern.bias.variance.values[0]),
                function_evaluations=int(opt.funct_eval), status=str(opt.status))


# --------------------------------------------------------------------------- scikit-learn
def run_sklearn(y, reps):
    from sklearn.decomposition import PCA
    from sklearn.manifold import Isomap, LocallyLinearEmbedding, SpectralEmbedding
    jobs = {
        "pca": ("PCA(2, whiten)", lambda: PCA(n_components=Q, whiten=True).fit_transform(y)),
        "isomap": ("Isomap(k=8)",
                   lambda: Isomap(n_neighbors=8, n_components=Q).fit_transform(y)),
        "lle": ("LLE(k=8)", lambda: LocallyLinearEmbedding(
            n_neighbors=8, n_components=Q, reg=1e-3, eigen_solver="dense").fit_transform(y)),
        "le": ("SpectralEmbedding(k=6)", lambda: SpectralEmbedding(
            n_components=Q, affinity="precomputed", random_state=0).fit_transform(
                heat_affinity(y))),
    }
    out = {}
    for key, (label, fn) in jobs.items():
        t, n, x = median_time(fn, reps, min_total=1.0)
        out[key] = dict(label=label, s=t, reps=n, x=np.asarray(x))
    return out


# --------------------------------------------------------------------------- obstacles
MP_DEFAULT_GAMMA = 1000.0   # CouplingTermObstacleAvoidance3D's default


def run_mp_obstacles(c):
    """movement_primitives' obstacle coupling on the exported arm scenes (workload 5)."""
    from movement_primitives.dmp import DMP, CouplingTermObstacleAvoidance3D
    duration, n, sub, span = c["duration"], c["samples"], c["substeps"], c["span"]
    dt = span * duration / ((n - 1) * sub)      # the control step of the Rust benchmark
    at_t = 2 * (n - 1) // 3                     # sample of t = T
    sample_t = np.linspace(0.0, span * duration, n)
    steering = c["avoidance"]
    beta = steering.get("beta", 20.0 / np.pi)
    gammas = [MP_DEFAULT_GAMMA]
    if "gamma" in steering and steering["gamma"] != MP_DEFAULT_GAMMA:
        gammas.append(float(steering["gamma"]))
    out = {}
    for gamma in gammas:
        rows, step_s = [], []
        for s in c["scenes"]:
            y = np.asarray(s["demonstration"], float)
            dmp = DMP(n_dims=3, execution_time=duration, dt=dt,
                      n_weights_per_dim=c["n_basis"], int_dt=dt)
            dmp.imitate(np.linspace(0.0, duration, len(y)), y)
            dmp.configure(start_y=y[0], goal_y=y[-1])
            t_free, free = dmp.open_loop(run_t=span * duration)
            idx = [int(np.argmin(np.abs(t_free - t))) for t in sample_t]
            free_s = free[idx]
            k = min(int(round(s["phase"] * at_t)), at_t)
            centre, radius = free_s[k], s["radius"]

            def clearance(p):
                return np.linalg.norm(p - centre, axis=-1) - radius
            unavoidable = clearance(free_s[0]) <= 0.0 or clearance(free_s[at_t]) <= 0.0
            term = CouplingTermObstacleAvoidance3D(centre, gamma=gamma, beta=beta)
            t0 = time.perf_counter()
            t_c, yc = dmp.open_loop(run_t=span * duration, coupling_term=term)
            step_s.append((time.perf_counter() - t0) / (len(t_c) - 1))
            yc_s = yc[[int(np.argmin(np.abs(t_c - t))) for t in sample_t]]
            min_clear = float(clearance(yc_s).min())
            goal_err = float(np.linalg.norm(yc_s[-1] - free_s[-1]))
            clear = bool(np.all(np.isfinite(yc_s))) and min_clear > 0.0
            goal = goal_err <= c["goal_tolerance"]
            rows.append(dict(scene=s["scene"], unavoidable=bool(unavoidable),
                             min_clearance=min_clear, goal_error=goal_err,
                             success=bool(clear and goal), clear=clear, goal=goal))
        counted = [r for r in rows if not r["unavoidable"]]
        nc = max(len(counted), 1)
        out["%g" % gamma] = dict(
            gamma=gamma, beta=beta, avoidable_scenes=len(counted),
            success_rate=sum(r["success"] for r in counted) / nc,
            clear_rate=sum(r["clear"] for r in counted) / nc,
            goal_rate=sum(r["goal"] for r in counted) / nc,
            seconds_per_step=float(np.median(step_s)), rows=rows)
    return out


def print_obstacles(rust_c, mp_obs):
    """Table of workload 5: success rates and time per coupled control step."""
    print("\nObstacle avoidance on the arm scenes (%d scenes, 1 sphere each, %.0f ms steps to "
          "1.5 T; success = no contact and goal within %.0f cm; the Rust rows also keep the "
          "IK's swivel and orientation within 5 deg):"
          % (len(rust_c["scenes"]), 1e3 * rust_c["span"] * rust_c["duration"]
             / ((rust_c["samples"] - 1) * rust_c["substeps"]), 100 * rust_c["goal_tolerance"]))
    print("| %-52s | %9s | %7s | %7s | %6s | %13s |"
          % ("method", "avoidable", "success", "clear", "goal", "time per step"))
    print("|%s|%s|%s|%s|%s|%s|" % ("-" * 54, "-" * 11, "-" * 9, "-" * 9, "-" * 8, "-" * 15))
    for r in rust_c["summary"]:
        print("| %-52s | %9d | %6.1f%% | %6.1f%% | %5.1f%% | %13s |"
              % ("latent-dmp " + r["method"], r["avoidable_scenes"], 100 * r["success_rate"],
                 100 * r["clear_rate"], 100 * r["goal_rate"], fmt_time(r["seconds_per_step"])))
    for key, r in mp_obs.items():
        print("| %-52s | %9d | %6.1f%% | %6.1f%% | %5.1f%% | %13s |"
              % ("movement-primitives DMP + CouplingTermObstacleAvoidance3D, gamma = %g"
                 % r["gamma"], r["avoidable_scenes"], 100 * r["success_rate"],
                 100 * r["clear_rate"], 100 * r["goal_rate"], fmt_time(r["seconds_per_step"])))


# --------------------------------------------------------------------------- driver
def run_rust(binary, workdir, w, quick, only=None):
    spec = dict(data_csv=DATA_CSV, seq_lengths=SEQ_LENGTHS, quick=quick, only=only,
                dmp=dict(times=w["times"].tolist(), demo=w["demo"].tolist(),
                         z0=w["z0"].tolist(), g=w["g"].tolist(), n_basis=DMP_BASIS,
                         alpha=ALPHA, beta=BETA))
    path = os.path.join(workdir, "workloads.json")
    with open(path, "w") as fh:
        json.dump(spec, fh)
    r = subprocess.run([binary, path], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("anchor_workloads failed (%d):\n%s" % (r.returncode, r.stderr))
    return json.loads(r.stdout)


def fmt_time(s):
    if s >= 1.0:
        return "%.2f s" % s
    if s >= 1e-3:
        return "%.3g ms" % (s * 1e3)
    return "%.3g µs" % (s * 1e6)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rust", required=True, help="path of the built anchor_workloads example")
    ap.add_argument("--out", default=None, help="write the JSON record here")
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    ap.add_argument("--only", choices=["coupling"], default=None,
                    help="run only this workload (coupling: obstacle avoidance, workload 5)")
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    import threadpoolctl
    limits = threadpoolctl.threadpool_limits(limits=1)   # BLAS / OpenMP: 1 thread

    info = machine_info()
    y = np.loadtxt(DATA_CSV, delimiter=",")
    w = dmp_workload()
    fit_reps = 1 if args.quick else 3
    reps = 3 if args.quick else 20

    with tempfile.TemporaryDirectory() as tmp:
        rust = run_rust(args.rust, tmp, w, args.quick, args.only)
    mp_obs = run_mp_obstacles(rust["coupling_arm"])
    if args.only == "coupling":
        limits.restore_original_limits()
        print("machine: %s, nproc %s, load average %s (start) / %.2f %.2f %.2f (end)"
              % (info.get("cpu"), info["nproc"], info["loadavg_start"], *os.getloadavg()))
        print("versions: movement-primitives %s; %s"
              % (info["movement_primitives"], rust.get("version", "?")))
        print_obstacles(rust["coupling_arm"], mp_obs)
        if args.out:
            with open(args.out, "w") as fh:
                json.dump(dict(machine=info, coupling_arm=dict(
                    (k, v) for k, v in rust["coupling_arm"].items() if k != "scenes"),
                    movement_primitives_obstacles=mp_obs), fh, indent=1)
            print("record written to %s" % args.out)
        return 0
    gpy = run_gpy(y, fit_reps, 10 if args.quick else 100)
    skl = run_sklearn(y, reps)
    mp = run_movement_primitives(w, reps)
    mp_roll = run_mp_rollouts(w, reps)
    pd = run_pydmps(w, reps)
    info["loadavg_end"] = "%.2f %.2f %.2f" % os.getloadavg()
    limits.restore_original_limits()

    def rt(d, key):
        """(median, fastest) of a latent-dmp timing."""
        return (d[key + "median_s"], d[key + "min_s"])

    rows = []   # (workload, anchor, anchor (median, fastest), latent-dmp (median, fastest))
    rows.append(("GPLVM fit, 500 SCG iterations", "GPy 1.15 (paramz SCG)", gpy["fit_s"],
                 rt(rust["gplvm_fit"], "")))
    rows.append(("GPLVM objective + gradient", "GPy 1.15", gpy["eval_s"],
                 rt(rust["objective_gradient"], "")))
    for key in ("pca", "isomap", "lle", "le"):
        rows.append((skl[key]["label"], "scikit-learn " + info["sklearn"], skl[key]["s"],
                     rt(rust["embeddings"][key], "")))
    rd = rust["dmp"]
    for lib, res in (("movement-primitives " + info["movement_primitives"], mp),
                     ("pydmps " + info["pydmps"], pd)):
        rows.append(("DMP learn (57 x 33, 20 basis)", lib, res["learn_s"], rt(rd, "learn_")))
        rows.append(("DMP generate, new start/goal", lib, res["generate_s"],
                     rt(rd, "generate_cold_")))

    ri = rust["improve_rollouts"]
    rows.append(("1000 rollouts: latent-dmp punch model (generate + decode + cost) vs "
                 "joint-space DMP 59 x 33, 20 basis (set_weights + open_loop)",
                 "movement-primitives " + info["movement_primitives"], mp_roll["s"],
                 (ri["median_s"], ri["min_s"])))

    checks = []   # (name, value text, threshold text, ok)

    def check(name, value, limit, ok):
        checks.append((name, value, limit, bool(ok)))

    rf = rust["gplvm_fit"]
    rel_f = abs(rf["objective"] - gpy["objective"]) / abs(gpy["objective"])
    rel_w = abs(rf["white_variance"] - gpy["white_variance"]) / gpy["white_variance"]
    check("GPLVM fit: final objective (ours %.4f, GPy %.4f)" % (rf["objective"],
          gpy["objective"]), "%.2e rel" % rel_f, "< %.1e" % TOL_FIT_OBJECTIVE,
          rel_f < TOL_FIT_OBJECTIVE)
    check("GPLVM fit: white variance (ours %.4e, GPy %.4e)" % (rf["white_variance"],
          gpy["white_variance"]), "%.2e rel" % rel_w, "< %.1e" % TOL_FIT_WHITE,
          rel_w < TOL_FIT_WHITE)
    ro = rust["objective_gradient"]
    rel0 = abs(ro["objective"] - F_REF_AT_INIT) / F_REF_AT_INIT
    rel0_gpy = abs(gpy["objective_at_init"] - F_REF_AT_INIT) / F_REF_AT_INIT
    check("objective at the PPCA start (ours %.10f; GPy %.10f, %.1e rel)"
          % (ro["objective"], gpy["objective_at_init"], rel0_gpy),
          "%.2e rel" % rel0, "< %.0e" % TOL_OBJ_AT_INIT, rel0 < TOL_OBJ_AT_INIT)
    embed = {}
    for key in ("pca", "isomap", "lle", "le"):
        ours = np.asarray(rust["embeddings"][key]["x"], float)
        theirs = standardise(skl[key]["x"])
        pr = procrustes_residual(ours, theirs)
        dc = distance_correlation(ours, theirs)
        embed[key] = dict(procrustes=pr, distance_correlation=dc)
        tp, td = TOL_EMBED[key]
        check("%s vs scikit-learn: Procrustes residual" % skl[key]["label"], "%.2e" % pr,
              "< %.0e" % tp, pr < tp)
        check("%s vs scikit-learn: distance correlation" % skl[key]["label"],
              "1 - %.1e" % (1.0 - dc), "> 1 - %.0e" % (1.0 - td), dc > td)
    demo = w["demo"]
    ours_repro = nmse(demo, np.asarray(rd["repro"]))
    ours_gen = nmse(w["target"], np.asarray(rd["gen"]))
    for lib, res in (("movement-primitives", mp), ("pydmps", pd)):
        check("DMP reproduction nMSE: ours %.2e <= %s %.2e" % (ours_repro, lib,
              res["repro_nmse"]), "%.2e" % ours_repro, "<= %.2e" % res["repro_nmse"],
              ours_repro <= res["repro_nmse"])

    # ---------------------------------------------------------------- print
    print("machine: %s, nproc %s, load average %s (start) / %s (end)"
          % (info.get("cpu"), info["nproc"], info["loadavg_start"], info["loadavg_end"]))
    print("versions: GPy %s, paramz %s, scikit-learn %s, movement-primitives %s, pydmps %s, "
          "numpy %s, scipy %s, python %s; BLAS %s" % (
              info["GPy"], info["paramz"], info["sklearn"], info["movement_primitives"],
              info["pydmps"], info["numpy"], info["scipy"], info["python"],
              ", ".join("%s %s x%d" % b for b in info["blas"])))
    print("latent-dmp: %s\n" % rust.get("version", "?"))
    w1 = max(len(r[0]) for r in rows)
    w2 = max(len(r[1]) for r in rows)
    print("Times: median (fastest) of the repetitions; ratio = anchor / latent-dmp, of the "
          "medians (of the fastest).")
    print("| %-*s | %-*s | %20s | %20s | %19s |" % (w1, "workload", w2, "anchor", "anchor",
                                                    "latent-dmp", "ratio"))
    print("|%s|%s|%s|%s|%s|" % ("-" * (w1 + 2), "-" * (w2 + 2), "-" * 22, "-" * 22, "-" * 21))
    table = []
    for name, lib, ta, tr in rows:
        ratio, ratio_min = ta[0] / tr[0], ta[1] / tr[1]
        table.append(dict(workload=name, anchor=lib, anchor_median_s=ta[0],
                          anchor_min_s=ta[1], latent_dmp_median_s=tr[0],
                          latent_dmp_min_s=tr[1], ratio=ratio, ratio_fastest=ratio_min))
        print("| %-*s | %-*s | %20s | %20s | %19s |" % (
            w1, name, w2, lib, "%s (%s)" % (fmt_time(ta[0]), fmt_time(ta[1])),
            "%s (%s)" % (fmt_time(tr[0]), fmt_time(tr[1])),
            "%.1fx (%.1fx)" % (ratio, ratio_min)))
    print("\nDMP accuracy (nMSE; generalisation against the affine-scaled demonstration):")
    print("| %-22s | %10s | %10s |" % ("library", "repro", "gen"))
    print("|%s|%s|%s|" % ("-" * 24, "-" * 12, "-" * 12))
    for lib, rn, gn in (("latent-dmp", ours_repro, ours_gen),
                        ("movement-primitives", mp["repro_nmse"], mp["gen_nmse"]),
                        ("pydmps", pd["repro_nmse"], pd["gen_nmse"])):
        print("| %-22s | %10.2e | %10.2e |" % (lib, rn, gn))
    print("latent-dmp generate with a warm response cache: %s (cold: %s)"
          % (fmt_time(rd["generate_warm_median_s"]), fmt_time(rd["generate_cold_median_s"])))
    print("GPLVM fit function evaluations: latent-dmp %s, GPy %d"
          % (rf.get("function_evaluations"), gpy["function_evaluations"]))
    print("\nAgreement checks:")
    for name, value, limit, ok in checks:
        print("  [%s] %s: %s (%s)" % ("ok" if ok else "FAIL", name, value, limit))
    print_obstacles(rust["coupling_arm"], mp_obs)
    slower = [t for t in table if t["ratio"] < 1.0 or t["ratio_fastest"] < 1.0]
    print("\nlatent-dmp faster on every row: %s" % ("yes" if not slower else
          "no (%s)" % "; ".join(t["workload"] + " vs " + t["anchor"] for t in slower)))

    record = dict(machine=info, table=table, rust=dict(
        (k, v) for k, v in rust.items() if k not in ("embeddings", "dmp", "coupling_arm")),
        gpy=gpy, sklearn={k: dict(label=v["label"], s=v["s"], reps=v["reps"])
                          for k, v in skl.items()},
        rust_embedding_times={k: rt(v, "") for k, v in rust["embeddings"].items()},
        rust_dmp={k: v for k, v in rd.items() if k not in ("repro", "gen")},
        embedding_agreement=embed, movement_primitives=mp, movement_primitives_rollouts=mp_roll,
        pydmps=pd,
        coupling_arm=dict((k, v) for k, v in rust["coupling_arm"].items() if k != "scenes"),
        movement_primitives_obstacles=mp_obs,
        dmp_nmse=dict(latent_dmp=dict(repro=ours_repro, gen=ours_gen)),
        checks=[dict(name=n, value=v, limit=lim, ok=ok) for n, v, lim, ok in checks])
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(record, fh, indent=1)
        print("record written to %s" % args.out)
    return 0 if all(c[3] for c in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
