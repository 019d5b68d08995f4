"""Reference numbers for the PCA, GTM and UKR latent models (tests/models_*.rs).

Data: ../anchors/gplvm_anchor_data.csv (99 x 57, three sequences of 33 frames).
Writes models_reference.json next to this file.  Needs numpy and scikit-learn; the Rust
tests only read the JSON.

* PCA: scikit-learn PCA (full SVD) explained variances / ratios.
* GTM: a numpy EM written from the formulas of Bishop, Svensen & Williams (1998) with
  netlab's gtminit ('regular') start and ugtm's defaults (k=16, m=4, s=0.3, lambda=0.1,
  200 iterations, 4 consecutive |dL|/N <= 1e-4).
* UKR: leave-one-out Nadaraya-Watson error at fixed latent points (the whitened PCA
  embedding of GPmat's ppcaEmbed, and a scaled copy), computed directly with np.exp.
"""
import json
import os

import numpy as np
from scipy.special import logsumexp
from sklearn.decomposition import PCA

HERE = os.path.dirname(os.path.abspath(__file__))
Y = np.loadtxt(os.path.join(HERE, "..", "anchors", "gplvm_anchor_data.csv"), delimiter=",")
N, D = Y.shape


def grid(k):
    g = np.linspace(-1.0, 1.0, k)
    return np.array([[g[i], g[j]] for i in range(k) for j in range(k)])


def sqdist(a, b):
    return ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)


def mean_nn(c):
    d = sqdist(c, c)
    np.fill_diagonal(d, np.inf)
    return d.min(1).mean()


def gtm(k=16, m=4, s=0.3, lam=0.1, niter=200, tol=1e-4, nconv=4):
    X = grid(k)
    C = grid(m)
    sig2 = s * mean_nn(C)
    Phi = np.hstack([np.exp(-sqdist(X, C) / (2 * sig2)), np.ones((len(X), 1))])
    evals, evecs = np.linalg.eigh(np.cov(Y.T))
    evals, evecs = evals[::-1], evecs[:, ::-1]
    A = evecs[:, :2] * np.sqrt(evals[:2])
    A = A * np.sign(A[np.abs(A).argmax(0), [0, 1]])  # largest-magnitude entry positive
    Xs = (X - X.mean(0)) / X.std(0, ddof=1)
    Wr = np.linalg.lstsq(Phi[:, :-1], Xs @ A.T, rcond=None)[0]
    W = np.vstack([Wr, Y.mean(0)])
    beta_inv = min(0.5 * mean_nn(Phi @ W), evals[2])
    beta = 1.0 / beta_inv

    def estep(W, beta):
        d = sqdist(Y, Phi @ W)
        lp = 0.5 * D * np.log(beta / (2 * np.pi)) - 0.5 * beta * d
        lse = logsumexp(lp, axis=1)
        R = np.exp(lp - lse[:, None])
        return R, (lse - np.log(len(X))).sum()

    R, ll = estep(W, beta)
    hist = [ll]
    beta0 = beta
    within = 0
    it = 0
    for it in range(1, niter + 1):
        G = R.sum(0)
        Amat = Phi.T @ (G[:, None] * Phi) + (lam / beta) * np.eye(Phi.shape[1])
        W = np.linalg.solve(Amat, Phi.T @ (R.T @ Y))
        d = sqdist(Y, Phi @ W)
        beta = 1.0 / ((R * d).sum() / (N * D))
        prev = ll
        R, ll = estep(W, beta)
        hist.append(ll)
        if abs(ll - prev) / N <= tol:
            within += 1
            if within >= nconv:
                break
        else:
            within = 0
    Z = R @ X
    return dict(rbf_variance=sig2, beta_init=beta0, loglik_history=hist, iterations=it,
                beta_final=beta, latent_first_rows=Z[:3].tolist(),
                map_at=[0.1234, -0.5678], map_value_first5=(np.hstack(
                    [np.exp(-sqdist(np.array([[0.1234, -0.5678]]), C) / (2 * sig2)), [[1.0]]])
                    @ W)[0, :5].tolist())


def ppca_embed(q):
    evals, evecs = np.linalg.eigh(np.cov(Y.T))
    evals, evecs = evals[::-1][:q], evecs[:, ::-1][:, :q]
    return (Y - Y.mean(0)) @ evecs / np.sqrt(evals)


def loo(X):
    d = sqdist(X, X)
    K = np.exp(-0.5 * d)
    np.fill_diagonal(K, 0.0)
    F = (K @ Y) / K.sum(1, keepdims=True)
    return ((Y - F) ** 2).sum() / N


def main():
    pca = PCA(svd_solver="full").fit(Y)
    X2 = ppca_embed(2)
    out = dict(
        pca=dict(explained_variance=pca.explained_variance_.tolist(),
                 explained_variance_ratio=pca.explained_variance_ratio_.tolist()),
        gtm=gtm(),
        gtm_lambda0_k8=gtm(k=8, lam=0.0, niter=50),
        ukr=dict(loo_ppca2=loo(X2), loo_ppca2_times_0_5=loo(0.5 * X2),
                 loo_ppca2_times_3=loo(3.0 * X2), loo_mean_only=((Y - Y.mean(0)) ** 2).sum() / N),
    )
    with open(os.path.join(HERE, "models_reference.json"), "w") as f:
        json.dump(out, f, indent=1)
    g = out["gtm"]
    print("gtm iterations", g["iterations"], "ll0", g["loglik_history"][0], "llend",
          g["loglik_history"][-1], "beta", g["beta_final"])
    print("ukr", out["ukr"])


if __name__ == "__main__":
    main()
