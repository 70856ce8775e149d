//! Each routine against the identity that defines it, on random matrices (proptest):
//! `A V = V diag(w)` with `V` orthonormal, `A = U S V'`, `L L' = A`, `P A = L U`, and the
//! general eigenvalues' sum and product against the trace and the determinant.

use linalg::blas::{self, Op, Uplo};
use linalg::mat::{MatMut, MatRef, Stride};
use linalg::{eigh, factor, hqr, svd};
use proptest::prelude::*;

fn sym(n: usize, v: &[f64]) -> Vec<f64> {
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i + j * n] = v[i.min(j) * n + i.max(j)];
        }
    }
    a
}

fn matmul(a: &[f64], b: &[f64], n: usize, k: usize, m: usize) -> Vec<f64> {
    // column-major: a n x k, b k x m
    let mut c = vec![0.0; n * m];
    for j in 0..m {
        for i in 0..n {
            c[i + j * n] = (0..k).map(|l| a[i + l * n] * b[l + j * k]).sum();
        }
    }
    c
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

proptest! {
    #[test]
    fn eigh_diagonalises(n in 1usize..13, v in prop::collection::vec(-10.0f64..10.0, 144)) {
        let a0 = sym(n, &v);
        let mut a = a0.clone();
        let mut vec = vec![0.0; n * n];
        let mut w = vec![0.0; n];
        let mut am = MatMut::new(&mut a, n, n, n).unwrap();
        let mut vm = MatMut::new(&mut vec, n, n, n).unwrap();
        eigh::eigh(&mut am, &mut w, Some(&mut vm)).unwrap();
        let scale = max_abs(&a0).max(1.0);
        let av = matmul(&a0, &vec, n, n, n);
        for j in 0..n {
            for i in 0..n {
                prop_assert!((av[i + j * n] - vec[i + j * n] * w[j]).abs() < 1e-12 * scale * n as f64);
            }
        }
        let mut vt = vec![0.0; n * n];
        for i in 0..n { for j in 0..n { vt[j + i * n] = vec[i + j * n]; } }
        let g = matmul(&vt, &vec, n, n, n);
        for i in 0..n { for j in 0..n {
            let want = if i == j { 1.0 } else { 0.0 };
            prop_assert!((g[i + j * n] - want).abs() < 1e-13 * n as f64);
        }}
        prop_assert!(w.windows(2).all(|p| p[0] <= p[1]));
        let values = eigh::eigenvalues(&a0, n).unwrap();
        prop_assert_eq!(values, w);
    }

    #[test]
    fn svd_reconstructs(m in 1usize..10, n in 1usize..10, v in prop::collection::vec(-5.0f64..5.0, 100), rank_cut in 0usize..3) {
        // Column-major m x n, with `rank_cut` columns repeated to make zero singular values.
        let mut a: Vec<f64> = (0..m * n).map(|k| v[k]).collect();
        for c in 0..rank_cut.min(n.saturating_sub(1)) {
            for i in 0..m { a[i + (c + 1) * m] = a[i]; }
        }
        let (r, c) = (m.max(n), m.min(n));
        let mut t = vec![0.0; r * c];
        for j in 0..c { for i in 0..r {
            t[i + j * r] = if m >= n { a[i + j * m] } else { a[j + i * m] };
        }}
        let mut vv = vec![0.0; c * c];
        let mut s = vec![0.0; c];
        {
            let mut tm = MatMut::new(&mut t, r, c, r).unwrap();
            let mut vm = MatMut::new(&mut vv, c, c, c).unwrap();
            svd::svd_tall(&mut tm, &mut s, &mut vm).unwrap();
        }
        prop_assert!(s.windows(2).all(|p| p[0] >= p[1]));
        // T S V' reproduces the taller of A and A'.
        for j in 0..c { for i in 0..r {
            let got: f64 = (0..c).map(|k| t[i + k * r] * s[k] * vv[j + k * c]).sum();
            let want = if m >= n { a[i + j * m] } else { a[j + i * m] };
            prop_assert!((got - want).abs() < 1e-12 * (1.0 + max_abs(&a)) * r as f64);
        }}
        // The left vectors are orthonormal, zero singular values' included.
        for p in 0..c { for q in 0..c {
            let d: f64 = (0..r).map(|i| t[i + p * r] * t[i + q * r]).sum();
            let want = if p == q { 1.0 } else { 0.0 };
            prop_assert!((d - want).abs() < 1e-12, "p {} q {} d {} s {:?}", p, q, d, s);
        }}
        let sv = svd::singular_values(&(0..m * n).map(|k| a[(k % n) * m + k / n]).collect::<Vec<_>>(), m, n).unwrap();
        for (x, y) in sv.iter().zip(&s) { prop_assert!((x - y).abs() < 1e-12 * (1.0 + s[0])); }
    }

    #[test]
    fn cholesky_and_lu_solve(n in 1usize..10, v in prop::collection::vec(-1.0f64..1.0, 100), upper in any::<bool>()) {
        // A = B B' + n I is positive definite.
        let b: Vec<f64> = v[..n * n].to_vec();
        let mut a0 = vec![0.0; n * n];
        for j in 0..n { for i in 0..n {
            a0[i + j * n] = (0..n).map(|k| b[i + k * n] * b[j + k * n]).sum::<f64>() + if i == j { n as f64 } else { 0.0 };
        }}
        let rhs: Vec<f64> = v[..n].iter().map(|x| x * 3.0).collect();
        let uplo = if upper { Uplo::Upper } else { Uplo::Lower };
        let mut a = a0.clone();
        let mut x = rhs.clone();
        {
            let mut am = MatMut::new(&mut a, n, n, n).unwrap();
            factor::cholesky(uplo, &mut am).unwrap();
            let mut xm = MatMut::new(&mut x, n, 1, n).unwrap();
            factor::cholesky_solve(uplo, &am, &mut xm);
        }
        let back = matmul(&a0, &x, n, n, 1);
        for i in 0..n { prop_assert!((back[i] - rhs[i]).abs() < 1e-11 * (1.0 + max_abs(&rhs))); }
        // LU of B + n I (not symmetric).
        let mut l = b.clone();
        for i in 0..n { l[i + i * n] += n as f64; }
        let l0 = l.clone();
        let mut piv = vec![0; n];
        let mut y = rhs.clone();
        {
            let mut lm = MatMut::new(&mut l, n, n, n).unwrap();
            factor::lu(&mut lm, &mut piv).unwrap();
            let mut ym = MatMut::new(&mut y, n, 1, n).unwrap();
            factor::lu_solve(&lm, &piv, &mut ym);
        }
        let back = matmul(&l0, &y, n, n, 1);
        for i in 0..n { prop_assert!((back[i] - rhs[i]).abs() < 1e-11 * (1.0 + max_abs(&rhs))); }
    }

    #[test]
    fn general_eigenvalues_match_trace_and_determinant(n in 1usize..8, v in prop::collection::vec(-3.0f64..3.0, 64)) {
        let a: Vec<f64> = v[..n * n].to_vec(); // row-major
        let e = hqr::eigenvalues(&a, n).unwrap();
        let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
        let sum: f64 = e.iter().map(|z| z.0).sum();
        prop_assert!((sum - trace).abs() < 1e-9 * (1.0 + trace.abs()));
        let imag: f64 = e.iter().map(|z| z.1).sum();
        prop_assert!(imag.abs() < 1e-9);
        // det by LU, product of eigenvalues in complex arithmetic.
        let mut lu: Vec<f64> = (0..n * n).map(|k| a[(k % n) * n + k / n]).collect();
        let mut piv = vec![0; n];
        let mut det = 1.0;
        {
            let mut m = MatMut::new(&mut lu, n, n, n).unwrap();
            let _ = factor::lu(&mut m, &mut piv);
            for (i, &p) in piv.iter().enumerate() { det *= m.at(i, i); if p != i { det = -det; } }
        }
        let (mut pr, mut pi) = (1.0, 0.0);
        for &(re, im) in &e { let t = pr * re - pi * im; pi = pr * im + pi * re; pr = t; }
        prop_assert!((pr - det).abs() < 1e-8 * (1.0 + det.abs()) * 10f64.powi(n as i32 / 2), "{} vs {}", pr, det);
        prop_assert!(pi.abs() < 1e-8 * (1.0 + det.abs()) * 10f64.powi(n as i32 / 2));
    }
}

#[test]
fn general_eigenvalues_of_known_matrices() {
    // A rotation-and-scaling block, a triangular block, a companion matrix of (x-1)(x-2)(x-3).
    let e = hqr::eigenvalues(&[-1.0, 2.0, -2.0, -1.0], 2).unwrap();
    assert!(
        e.iter()
            .all(|z| (z.0 + 1.0).abs() < 1e-15 && (z.1.abs() - 2.0).abs() < 1e-15)
    );
    let c = [6.0, -11.0, 6.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let mut re: Vec<f64> = hqr::eigenvalues(&c, 3)
        .unwrap()
        .iter()
        .map(|z| z.0)
        .collect();
    re.sort_by(f64::total_cmp);
    for (r, want) in re.iter().zip([1.0, 2.0, 3.0]) {
        assert!((r - want).abs() < 1e-12, "{re:?}");
    }
    assert_eq!(hqr::spectral_abscissa(&[1.0, 5.0, 0.0, -2.0], 2), Some(1.0));
    assert_eq!(hqr::eigenvalues(&[f64::NAN], 1), None);
}

#[test]
fn level_two_and_three_products_match_their_definitions() {
    // A 3 x 2 (ld 4), B 2 x 3, C = 2 A B + 0.5 C.
    let a = [1.0, 2.0, 3.0, 99.0, 4.0, 5.0, 6.0, 99.0];
    let b = [1.0, -1.0, 2.0, 0.0, 0.5, 3.0];
    let mut c = [1.0; 9];
    let am = MatRef::new(&a, 3, 2, 4).unwrap();
    let bm = MatRef::new(&b, 2, 3, 2).unwrap();
    let mut cm = MatMut::new(&mut c, 3, 3, 3).unwrap();
    blas::gemm((Op::N, Op::N), 2, 2.0, &am, &bm, 0.5, &mut cm);
    assert_eq!(c, [-5.5, -5.5, -5.5, 4.5, 8.5, 12.5, 25.5, 32.5, 39.5]);
    // y = A' x with a negative increment: x runs backwards.
    let x = [1.0, 0.0, 2.0];
    let mut y = [0.0, 0.0];
    blas::gemv(
        Op::T,
        1.0,
        &am,
        (&x, Stride::new(3, -1, 3).unwrap()),
        0.0,
        (&mut y, Stride::new(2, 1, 2).unwrap()),
    );
    assert_eq!(y, [2.0 * 1.0 + 3.0, 2.0 * 4.0 + 6.0]);
    // syrk's upper triangle of A A' equals gemm's.
    let mut s = [0.0; 9];
    let mut sm = MatMut::new(&mut s, 3, 3, 3).unwrap();
    blas::syrk(Uplo::Upper, Op::N, 2, 1.0, &am, 0.0, &mut sm);
    let mut g = [0.0; 9];
    let mut gm = MatMut::new(&mut g, 3, 3, 3).unwrap();
    blas::gemm((Op::N, Op::T), 2, 1.0, &am, &am, 0.0, &mut gm);
    for j in 0..3 {
        for i in 0..=j {
            assert_eq!(s[i + 3 * j], g[i + 3 * j]);
        }
        for i in j + 1..3 {
            assert_eq!(s[i + 3 * j], 0.0, "the other triangle is not touched");
        }
    }
}
