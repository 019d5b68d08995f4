//! Properties of the initialisations: standardisation, the exact lines layout, determinism,
//! typed errors, LLE weight optimality and the Laplacian eigen-residual.

use crate::common;
use common::anchor_sequences;

use latent_dmp::Sequences;
use latent_dmp::init::{
    Init, InitError, InitParams, KnnGraph, LaplacianParams, LaplacianProblem, LeScaling, LineTime,
    LinesParams, LleParams, LleRegularisation, PpcaParams, RandomParams, heat_kernel_weights,
    initialise, isomap, laplacian_eigenmaps, lines, lle, ppca, random, reconstruction_weights,
};
use nalgebra::DMatrix;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Unequal-length noisy sequences of a smooth movement (lengths 20, 31, 26; D = 6).
fn unequal() -> Sequences {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let seqs: Vec<DMatrix<f64>> = [20usize, 31, 26]
        .iter()
        .enumerate()
        .map(|(s, &t)| {
            DMatrix::from_fn(t, 6, |i, j| {
                let u = i as f64 / (t - 1) as f64;
                (2.0 * u + 0.4 * j as f64).sin() * (1.0 + 0.2 * s as f64)
                    + 0.01 * rng.random_range(-1.0..1.0)
            })
        })
        .collect();
    Sequences::new(&seqs).unwrap()
}

/// Max |mean| and max |var − 1| (ddof 1) over the columns.
fn moments(x: &DMatrix<f64>) -> (f64, f64) {
    let n = x.nrows() as f64;
    let mut m = 0.0f64;
    let mut v = 0.0f64;
    for c in x.column_iter() {
        let mean = c.mean();
        let var = c.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0);
        m = m.max(mean.abs());
        v = v.max((var - 1.0).abs());
    }
    (m, v)
}

#[test]
fn every_init_is_standardised_and_deterministic() {
    let p = InitParams::default();
    for (name, seqs) in [("anchor", anchor_sequences()), ("unequal", unequal())] {
        for q in [1usize, 2, 3] {
            for init in Init::ALL {
                if init == Init::Lines && q == 3 {
                    continue; // third lines dimension is the documented zero column
                }
                let x = initialise(init, &seqs, q, &p, 5).unwrap();
                assert_eq!(x.shape(), (seqs.n_points(), q));
                let (m, v) = moments(&x);
                assert!(
                    m < 1e-13 && v < 1e-12,
                    "{name} {init} q={q}: mean {m:e}, var−1 {v:e}"
                );
                assert_eq!(
                    x,
                    initialise(init, &seqs, q, &p, 5).unwrap(),
                    "{init} not repeatable"
                );
            }
        }
    }
}

#[test]
fn random_depends_on_seed_only() {
    let seqs = anchor_sequences();
    let p = InitParams::default();
    let a = initialise(Init::Random, &seqs, 2, &p, 1).unwrap();
    let b = initialise(Init::Random, &seqs, 2, &p, 2).unwrap();
    assert_ne!(a, b);
    // The data do not matter, only N, q and the seed.
    let other = Sequences::from_stacked(DMatrix::zeros(99, 1), vec![99]).unwrap();
    assert_eq!(a, initialise(Init::Random, &other, 2, &p, 1).unwrap());
    // Same draws in another thread.
    let h = std::thread::spawn(move || random(99, 2, &RandomParams::default(), 1).unwrap());
    assert_eq!(a, h.join().unwrap());
    // Unstandardised: raw N(0,1) draws, sample moments within 5 standard errors.
    let raw = random(20_000, 2, &RandomParams { standardise: false }, 3).unwrap();
    for c in raw.column_iter() {
        let mean = c.mean();
        let var = c.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 19_999.0;
        assert!(mean.abs() < 5.0 / 20_000f64.sqrt(), "mean {mean}");
        assert!(
            (var - 1.0).abs() < 5.0 * (2.0 / 20_000f64).sqrt(),
            "var {var}"
        );
    }
}

/// Oracle for the lines layout: standardise the documented raw coordinates column by column.
fn lines_oracle(lengths: &[usize], q: usize, time: LineTime) -> DMatrix<f64> {
    let n: usize = lengths.iter().sum();
    let mut raw = vec![vec![0.0; q]; n];
    let mut row = 0;
    for (s, &t) in lengths.iter().enumerate() {
        for i in 0..t {
            raw[row][0] = match time {
                LineTime::Normalised => i as f64 / (t - 1) as f64,
                LineTime::Index => i as f64,
                _ => unreachable!(),
            };
            if q > 1 {
                raw[row][1] = s as f64;
            }
            row += 1;
        }
    }
    let mut x = DMatrix::zeros(n, q);
    for j in 0..q {
        let col: Vec<f64> = raw.iter().map(|r| r[j]).collect();
        let mean = col.iter().sum::<f64>() / n as f64;
        let sd = (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        for i in 0..n {
            x[(i, j)] = if sd > 0.0 { (col[i] - mean) / sd } else { 0.0 };
        }
    }
    x
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn lines_are_exactly_the_documented_layout(
        lengths in prop::collection::vec(2usize..25, 1..5),
        q in 1usize..5,
        index_time in any::<bool>(),
    ) {
        let n: usize = lengths.iter().sum();
        let seqs = Sequences::from_stacked(DMatrix::zeros(n, 3), lengths.clone()).unwrap();
        let time = if index_time { LineTime::Index } else { LineTime::Normalised };
        let x = lines(&seqs, q, &LinesParams { time }).unwrap();
        let oracle = lines_oracle(&lengths, q, time);
        prop_assert!((&x - &oracle).abs().max() < 1e-13);
        // Structure: per sequence, dimension 1 increases linearly, dimension 2 is constant
        // and increases with the sequence index; dimensions ≥ 3 are 0.
        for s in 0..seqs.n_seq() {
            let r = seqs.range(s);
            let step = x[(r.start + 1, 0)] - x[(r.start, 0)];
            prop_assert!(step > 0.0);
            for i in r.clone().skip(1) {
                prop_assert!((x[(i, 0)] - x[(i - 1, 0)] - step).abs() < 1e-12);
                if q > 1 {
                    prop_assert_eq!(x[(i, 1)], x[(r.start, 1)]);
                }
            }
            if q > 1 && s > 0 {
                prop_assert!(x[(r.start, 1)] > x[(seqs.offset(s - 1), 1)]);
            }
            if time == LineTime::Normalised && s > 0 {
                // Same start and end time coordinate for every sequence.
                prop_assert!((x[(r.start, 0)] - x[(0, 0)]).abs() < 1e-12);
                prop_assert!((x[(r.end - 1, 0)] - x[(seqs.lengths()[0] - 1, 0)]).abs() < 1e-12);
            }
        }
        for j in 2..q {
            prop_assert!(x.column(j).iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn random_is_standardised(n in 3usize..200, q in 1usize..6, seed in any::<u64>()) {
        let x = random(n, q, &RandomParams::default(), seed).unwrap();
        let (m, v) = moments(&x);
        prop_assert!(m < 1e-13 && v < 1e-12);
        prop_assert_eq!(x, random(n, q, &RandomParams::default(), seed).unwrap());
    }
}

/// Two well-separated clusters of 15 points each in 4-D.
fn two_clusters() -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    DMatrix::from_fn(30, 4, |i, _| {
        rng.random_range(-1.0..1.0) + if i < 15 { 0.0 } else { 1e3 }
    })
}

#[test]
fn disconnected_graph_is_a_typed_error() {
    let y = two_clusters();
    let r = isomap(&y, 2, &Default::default());
    assert!(
        matches!(
            r,
            Err(InitError::DisconnectedGraph {
                method: Init::Isomap,
                components: 2,
                first_size: 15,
                k: 8
            })
        ),
        "{r:?}"
    );
    let r = lle(&y, 2, &Default::default());
    assert!(
        matches!(
            r,
            Err(InitError::DisconnectedGraph {
                method: Init::Lle,
                components: 2,
                ..
            })
        ),
        "{r:?}"
    );
    let r = laplacian_eigenmaps(&y, 2, &Default::default());
    assert!(
        matches!(
            r,
            Err(InitError::DisconnectedGraph {
                method: Init::Le,
                components: 2,
                ..
            })
        ),
        "{r:?}"
    );
    let msg = isomap(&y, 2, &Default::default()).unwrap_err().to_string();
    assert!(msg.contains("2 connected components"), "{msg}");
    // PCA does not need a graph.
    assert!(ppca(&y, 2, &PpcaParams::default()).is_ok());
}

#[test]
fn parameter_and_data_errors() {
    let seqs = unequal();
    let y = seqs.y();
    let small = y.rows(0, 8).into_owned();
    assert!(matches!(
        isomap(&small, 2, &Default::default()),
        Err(InitError::TooFewPoints { n: 8, k: 8, .. })
    ));
    assert!(matches!(
        ppca(y, 0, &PpcaParams::default()),
        Err(InitError::LatentDimension { q: 0, .. })
    ));
    assert!(matches!(
        ppca(y, 7, &PpcaParams::default()),
        Err(InitError::LatentDimension { q: 7, max: 6, .. })
    ));
    assert!(matches!(
        lines(&seqs, 0, &LinesParams::default()),
        Err(InitError::LatentDimension { .. })
    ));
    let mut nan = y.clone();
    nan[(4, 2)] = f64::NAN;
    for r in [
        ppca(&nan, 2, &PpcaParams::default()),
        isomap(&nan, 2, &Default::default()),
        lle(&nan, 2, &Default::default()),
        laplacian_eigenmaps(&nan, 2, &Default::default()),
    ] {
        assert_eq!(r, Err(InitError::NonFinite { row: 4, col: 2 }));
    }
    let bad_sigma = LaplacianParams {
        sigma: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        laplacian_eigenmaps(y, 2, &bad_sigma),
        Err(InitError::InvalidParameter {
            name: "laplacian.sigma",
            ..
        })
    ));
    let bad_reg = LleParams {
        reg: LleRegularisation::Always { reg: -1.0 },
        ..Default::default()
    };
    assert!(matches!(
        lle(y, 2, &bad_reg),
        Err(InitError::InvalidParameter { .. })
    ));
    assert!(InitParams::default().validate().is_ok());
    // Rank-one data cannot give two PCA dimensions.
    let rank1 = DMatrix::from_fn(20, 3, |i, j| (i as f64) * (j as f64 + 1.0));
    assert!(matches!(
        ppca(&rank1, 2, &PpcaParams::default()),
        Err(InitError::DegenerateSpectrum { index: 1, .. })
    ));
}

#[test]
fn underflowing_heat_kernel_is_a_typed_error() {
    // Raw distances ~10 with σ = 0.19: exp(−d²/(2σ²)) underflows to 0 for every edge.
    let y = DMatrix::from_fn(20, 2, |i, j| 10.0 * i as f64 + j as f64);
    let p = LaplacianParams {
        scaling: LeScaling::None,
        ..Default::default()
    };
    let r = laplacian_eigenmaps(&y, 2, &p);
    assert!(
        matches!(r, Err(InitError::ZeroDegree { point: 0, .. })),
        "{r:?}"
    );
    // The default scaling makes the same data fine.
    assert!(laplacian_eigenmaps(&y, 2, &LaplacianParams::default()).is_ok());
    // Mixed scales: some edges underflow and split the positive-weight graph.
    let mut pts: Vec<f64> = (0..10).map(|i| i as f64 * 0.01).collect();
    pts.extend((0..10).map(|i| 50.0 + i as f64 * 0.01));
    let y = DMatrix::from_fn(20, 1, |i, _| pts[i]);
    let p = LaplacianParams {
        k: 10,
        scaling: LeScaling::None,
        ..Default::default()
    };
    let r = laplacian_eigenmaps(&y, 1, &p);
    assert!(
        matches!(r, Err(InitError::WeightUnderflow { components: 2, .. })),
        "{r:?}"
    );
}

#[test]
fn lle_singular_gram_without_regularisation() {
    // Every point duplicated: a zero row in Z makes C exactly singular; k = 3 ≤ D = 3, so
    // Roweis' rule adds no ridge.
    let base = DMatrix::from_fn(15, 3, |i, j| (0.1 * i as f64 + 0.3).powi(j as i32 + 1));
    let y = DMatrix::from_fn(30, 3, |i, j| base[(i / 2, j)]);
    let p = LleParams {
        k: 3,
        ..Default::default()
    };
    let r = lle(&y, 2, &p);
    assert!(
        matches!(
            r,
            Err(InitError::SingularLocalGram {
                point: 0,
                k: 3,
                d: 3
            })
        ),
        "{r:?}"
    );
    let reg = LleParams {
        k: 3,
        reg: LleRegularisation::Always { reg: 1e-3 },
    };
    let g = KnnGraph::new(&y, 3).unwrap();
    assert!(reconstruction_weights(&y, &g, reg.reg).is_ok());
}

#[test]
fn lle_weights_are_constrained_minimisers() {
    let seqs = unequal();
    let y = seqs.y();
    let g = KnnGraph::new(y, 8).unwrap();
    let reg = 1e-3;
    let w = reconstruction_weights(y, &g, LleRegularisation::Always { reg }).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for i in 0..y.nrows() {
        let nb = g.neighbours(i);
        let s: f64 = w.row(i).sum();
        assert!((s - 1.0).abs() < 1e-12);
        // Supported on the neighbours only.
        for j in (0..y.nrows()).filter(|&j| w[(i, j)] != 0.0) {
            assert!(
                nb.iter().any(|&(m, _)| m == j),
                "point {i}: weight outside the neighbourhood"
            );
        }
        // Regularised objective E(w) = ‖Σ w_j (y_j − y_i)‖² + r‖w‖², r = reg·tr C.
        let z = DMatrix::from_fn(8, y.ncols(), |a, c| y[(nb[a].0, c)] - y[(i, c)]);
        let r = reg * (&z * z.transpose()).trace();
        let e = |wv: &DMatrix<f64>| (wv.transpose() * &z).norm_squared() + r * wv.norm_squared();
        let w0 = DMatrix::from_fn(8, 1, |a, _| w[(i, nb[a].0)]);
        let e0 = e(&w0);
        for _ in 0..5 {
            let mut d = DMatrix::from_fn(8, 1, |_, _| rng.random_range(-1.0..1.0));
            let mean = d.mean();
            d.add_scalar_mut(-mean); // stay on Σ w = 1
            let e1 = e(&(&w0 + &d * 1e-3));
            assert!(e1 > e0, "point {i}: perturbation lowers the objective");
            // Quadratic: E(w0 + δ) − E(w0) = δᵀ(C + rI)δ exactly (gradient ⟂ the constraint).
            let quad = (d.transpose() * &z).norm_squared() + r * d.norm_squared();
            assert!(((e1 - e0) - 1e-6 * quad).abs() < 1e-9 * (e0 + 1e-6 * quad) + 1e-15);
        }
    }
}

#[test]
fn laplacian_generalized_eigen_residual() {
    let seqs = anchor_sequences();
    let y = seqs.y();
    let p = LaplacianParams::default();
    let w = heat_kernel_weights(y, &KnnGraph::new(y, p.k).unwrap(), &p).unwrap();
    let n = y.nrows();
    let deg = DMatrix::from_fn(n, 1, |i, _| w.row(i).sum());
    let l = DMatrix::from_diagonal(&deg.column(0)) - &w;
    let x = laplacian_eigenmaps(y, 3, &p).unwrap();
    let mut lams = Vec::new();
    for c in x.column_iter() {
        // Undo the centring: shift back to D-orthogonality with 1.
        let shift = c.dot(&deg.column(0)) / deg.sum();
        let v = c.add_scalar(-shift);
        let dv = v.component_mul(&deg.column(0));
        let lv = &l * &v;
        let lam = v.dot(&lv) / v.dot(&dv);
        let res = (&lv - &dv * lam).norm() / lv.norm();
        assert!(res < 1e-9, "generalized residual {res:e}");
        lams.push(lam);
    }
    assert!(
        lams[0] > 1e-8 && lams.windows(2).all(|p| p[0] <= p[1] + 1e-12),
        "{lams:?}"
    );
    // The normalised variant is a different (documented) embedding of the same graph.
    let nrm = LaplacianParams {
        problem: LaplacianProblem::Normalised,
        ..p
    };
    let xn = laplacian_eigenmaps(y, 3, &nrm).unwrap();
    let (m, v) = moments(&xn);
    assert!(m < 1e-13 && v < 1e-12);
    assert!((&xn - &x).abs().max() > 1e-3);
}

#[test]
fn defaults_and_serde() {
    let p = InitParams::default();
    assert_eq!(p.isomap.k, 8);
    assert_eq!(p.lle.k, 8);
    assert_eq!(p.lle.reg, LleRegularisation::Roweis { tol: 1e-3 });
    assert_eq!(p.laplacian.k, 6);
    assert_eq!(p.laplacian.sigma, 0.19);
    assert_eq!(p.laplacian.scaling, LeScaling::MaxEdge);
    assert_eq!(p.laplacian.problem, LaplacianProblem::Generalized);
    assert!(p.random.standardise && p.ppca.standardise);
    assert_eq!(p.lines.time, LineTime::Normalised);
    let json = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<InitParams>(&json).unwrap(), p);
    let partial: InitParams = serde_json::from_str(r#"{"laplacian":{"sigma":0.5}}"#).unwrap();
    assert_eq!(partial.laplacian.sigma, 0.5);
    assert_eq!(partial.laplacian.k, 6);
    fn send_sync<T: Send + Sync>() {}
    send_sync::<InitParams>();
    send_sync::<InitError>();
}

#[test]
fn laplacian_scalings_are_rescaled_kernel_widths() {
    // The scalings divide all squared distances by one constant c, which is the same as
    // σ → σ·√c: MaxDistance(σ) = MaxEdge(σ·d_max/e_max) = None(σ·d_max).
    let seqs = unequal();
    let y = seqs.y();
    let g = KnnGraph::new(y, 6).unwrap();
    let e_max = g.symmetric_edges().iter().fold(0.0f64, |m, e| m.max(e.2));
    let mut d_max = 0.0f64;
    for i in 0..y.nrows() {
        for j in 0..y.nrows() {
            d_max = d_max.max((y.row(i) - y.row(j)).norm());
        }
    }
    let sigma = 0.19;
    let base = LaplacianParams::default();
    let md = laplacian_eigenmaps(
        y,
        2,
        &LaplacianParams {
            scaling: LeScaling::MaxDistance,
            ..base
        },
    )
    .unwrap();
    let me = laplacian_eigenmaps(
        y,
        2,
        &LaplacianParams {
            sigma: sigma * d_max / e_max,
            ..base
        },
    )
    .unwrap();
    let no = laplacian_eigenmaps(
        y,
        2,
        &LaplacianParams {
            scaling: LeScaling::None,
            sigma: sigma * d_max,
            ..base
        },
    )
    .unwrap();
    assert!(
        (&md - &me).abs().max() < 1e-8,
        "{:e}",
        (&md - &me).abs().max()
    );
    assert!(
        (&md - &no).abs().max() < 1e-8,
        "{:e}",
        (&md - &no).abs().max()
    );
    // …and the default is a different embedding (d_max/e_max ≠ 1 here).
    let default = laplacian_eigenmaps(y, 2, &base).unwrap();
    assert!(d_max / e_max > 1.5 && (&md - &default).abs().max() > 1e-3);
}

#[test]
fn laplacian_normalised_is_d_half_times_generalized() {
    // u = D^{1/2} v: the normalised-Laplacian eigenvectors are the generalized ones times
    // D^{1/2}; both are then standardised and sign-fixed.
    let seqs = anchor_sequences();
    let y = seqs.y();
    let p = LaplacianParams::default();
    let w = heat_kernel_weights(y, &KnnGraph::new(y, p.k).unwrap(), &p).unwrap();
    let deg: Vec<f64> = (0..y.nrows()).map(|i| w.row(i).sum()).collect();
    let dsum: f64 = deg.iter().sum();
    let x = laplacian_eigenmaps(y, 2, &p).unwrap();
    let nrm = LaplacianParams {
        problem: LaplacianProblem::Normalised,
        ..p
    };
    let xn = laplacian_eigenmaps(y, 2, &nrm).unwrap();
    let mut u = x.clone();
    for mut c in u.column_iter_mut() {
        let shift = c.iter().zip(&deg).map(|(a, d)| a * d).sum::<f64>() / dsum;
        c.iter_mut()
            .zip(&deg)
            .for_each(|(a, d)| *a = (*a - shift) * d.sqrt());
    }
    latent_dmp::init::standardise(&mut u);
    latent_dmp::init::fix_signs(&mut u);
    let err = (&u - &xn).abs().max();
    assert!(err < 1e-9, "{err:e}");
}
