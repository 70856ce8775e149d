//! The exported BLAS and LAPACK symbols as Clarabel calls them (pointer arguments, a
//! workspace query first), against the identities that define them, including the cases
//! Clarabel does not reach (an SVD of a wide matrix, a transposed product).

#![allow(unsafe_code)]

use linalg::fortran::{dgemm_, dgesdd_, dgesv_, dpotrf_, dpotrs_, dsyevr_};

fn c(b: u8) -> core::ffi::c_char {
    b as core::ffi::c_char
}

#[test]
fn dsyevr_queries_then_diagonalises() {
    // Upper triangle of a symmetric 4 x 4 (column-major), the lower one garbage.
    let a0 = [
        4.0, 99.0, 99.0, 99.0, 1.0, 3.0, 99.0, 99.0, -2.0, 0.5, 5.0, 99.0, 0.0, 1.5, 2.0, 1.0,
    ];
    let n = 4;
    let full = |i: usize, j: usize| if i <= j { a0[i + 4 * j] } else { a0[j + 4 * i] };
    let (mut a, mut w, mut z) = (a0, [0.0; 4], [0.0; 16]);
    let (mut m, mut info, mut isuppz) = (0, 0, [0; 8]);
    let (mut work, mut iwork) = (vec![0.0; 1], vec![0; 1]);
    for lwork in [-1, 0] {
        let (lw, liw) = if lwork == -1 {
            (-1, -1)
        } else {
            (work.len() as i32, iwork.len() as i32)
        };
        // SAFETY: every array is as long as the arguments say.
        unsafe {
            dsyevr_(
                &c(b'V'),
                &c(b'A'),
                &c(b'U'),
                &n,
                a.as_mut_ptr(),
                &n,
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &n,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &lw,
                iwork.as_mut_ptr(),
                &liw,
                &mut info,
            );
        }
        assert_eq!(info, 0);
        if lwork == -1 {
            work = vec![0.0; work[0] as usize];
            iwork = vec![0; iwork[0] as usize];
        }
    }
    assert_eq!(m, 4);
    assert!(w.windows(2).all(|p| p[0] <= p[1]));
    for k in 0..4 {
        for i in 0..4 {
            let av: f64 = (0..4).map(|j| full(i, j) * z[j + 4 * k]).sum();
            assert!((av - w[k] * z[i + 4 * k]).abs() < 1e-13, "{k} {i}");
        }
    }
}

#[test]
fn dgesdd_gives_the_thin_svd_of_a_wide_matrix() {
    let (m, n) = (3, 5);
    let a0: Vec<f64> = (0..15)
        .map(|k: i32| f64::from((k * 7) % 11) - 5.0)
        .collect();
    let mut a = a0.clone();
    let (mut s, mut u, mut vt) = ([0.0; 3], [0.0; 9], [0.0; 15]);
    let (mut info, mut iwork, mut q) = (0, [0; 24], [0.0]);
    // SAFETY: as above; a workspace query first.
    unsafe {
        dgesdd_(
            &c(b'S'),
            &m,
            &n,
            a.as_mut_ptr(),
            &m,
            s.as_mut_ptr(),
            u.as_mut_ptr(),
            &m,
            vt.as_mut_ptr(),
            &3,
            q.as_mut_ptr(),
            &-1,
            iwork.as_mut_ptr(),
            &mut info,
        );
        let mut work = vec![0.0; q[0] as usize];
        dgesdd_(
            &c(b'S'),
            &m,
            &n,
            a.as_mut_ptr(),
            &m,
            s.as_mut_ptr(),
            u.as_mut_ptr(),
            &m,
            vt.as_mut_ptr(),
            &3,
            work.as_mut_ptr(),
            &(work.len() as i32),
            iwork.as_mut_ptr(),
            &mut info,
        );
    }
    assert_eq!(info, 0);
    assert!(s.windows(2).all(|p| p[0] >= p[1]));
    for j in 0..5 {
        for i in 0..3 {
            let back: f64 = (0..3).map(|k| u[i + 3 * k] * s[k] * vt[k + 3 * j]).sum();
            assert!((back - a0[i + 3 * j]).abs() < 1e-12, "({i}, {j})");
        }
    }
}

#[test]
fn dgemm_transposes_and_factorisations_solve() {
    // C = A' B with A 2 x 3 stored, B 2 x 2.
    let a = [1.0, 4.0, 2.0, 5.0, 3.0, 6.0];
    let b = [1.0, 0.0, 0.0, 1.0];
    let mut cm = [0.0; 6];
    // SAFETY: as above.
    unsafe {
        dgemm_(
            &c(b'T'),
            &c(b'N'),
            &3,
            &2,
            &2,
            &1.0,
            a.as_ptr(),
            &2,
            b.as_ptr(),
            &2,
            &0.0,
            cm.as_mut_ptr(),
            &3,
        );
    }
    assert_eq!(cm, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    // Cholesky (lower) and LU of [[4, 2], [2, 3]], x for b = [2, 1].
    let (spd, rhs) = ([4.0, 2.0, 2.0, 3.0], [2.0, 1.0]);
    let (mut l, mut x, mut info) = (spd, rhs, 0);
    let (mut lu, mut y, mut piv) = (spd, rhs, [0; 2]);
    // SAFETY: as above.
    unsafe {
        dpotrf_(&c(b'L'), &2, l.as_mut_ptr(), &2, &mut info);
        assert_eq!(info, 0);
        dpotrs_(
            &c(b'L'),
            &2,
            &1,
            l.as_ptr(),
            &2,
            x.as_mut_ptr(),
            &2,
            &mut info,
        );
        dgesv_(
            &2,
            &1,
            lu.as_mut_ptr(),
            &2,
            piv.as_mut_ptr(),
            y.as_mut_ptr(),
            &2,
            &mut info,
        );
    }
    assert_eq!(info, 0);
    for v in [x, y] {
        assert!((v[0] - 0.5).abs() < 1e-15 && v[1].abs() < 1e-15, "{v:?}");
    }
    // Not positive definite: INFO names the order of the failing minor.
    let mut bad = [1.0, 2.0, 2.0, 1.0];
    // SAFETY: as above.
    unsafe { dpotrf_(&c(b'U'), &2, bad.as_mut_ptr(), &2, &mut info) };
    assert_eq!(info, 2);
}
