//! The BLAS and LAPACK symbols that Clarabel's PSD cones call (through the `blas` and
//! `lapack` crates, with no BLAS library linked), implemented by this crate's fixed-order
//! routines, with the reference implementations' Fortran calling convention: every
//! argument by pointer, matrices column-major, characters as their first byte (the hidden
//! length arguments that follow are ignored).
//!
//! Only the cases Clarabel uses are implemented: `?syevr` with `RANGE = 'A'`, `?gesdd` and
//! `?gesvd` with the thin factors (`'S'`) or none (`'N'`); any other case returns the
//! argument's position as a negative `INFO`, as LAPACK does for an illegal value. Workspace
//! queries (`LWORK = -1`) answer with this implementation's own sizes.
//!
//! Every pointer is turned into a slice of exactly the entries the routine may touch
//! (`mat::extent`), so an index outside the caller's arrays panics rather than reads or
//! writes memory that is not the caller's; the arrays themselves are the caller's promise,
//! as for any BLAS.

#![allow(unsafe_code, clippy::missing_safety_doc, clippy::too_many_arguments)]

use core::ffi::{c_char, c_int};
use core::slice;

use crate::blas::{self, Op, Uplo};
use crate::eigh::eigh;
use crate::factor;
use crate::mat::{MatMut, MatRef, Stride, extent};
use crate::real::Real;
use crate::svd::svd_tall;

/// Forces the linker to keep these symbols and [`crate::cmath`]'s: Clarabel's references to
/// `dgemm_` and the rest, and every call of `sin`, `exp`, ..., are resolved here only if
/// these object files are part of the link. Call it once before the first solve and the
/// first simulation (it does nothing else).
pub fn link() {
    let table: [*const (); 22] = [
        dgemm_ as *const (),
        sgemm_ as *const (),
        dgemv_ as *const (),
        sgemv_ as *const (),
        dsymv_ as *const (),
        ssymv_ as *const (),
        dsyrk_ as *const (),
        ssyrk_ as *const (),
        dsyr2k_ as *const (),
        ssyr2k_ as *const (),
        dpotrf_ as *const (),
        spotrf_ as *const (),
        dpotrs_ as *const (),
        spotrs_ as *const (),
        dsyevr_ as *const (),
        ssyevr_ as *const (),
        dgesdd_ as *const (),
        sgesdd_ as *const (),
        dgesvd_ as *const (),
        sgesvd_ as *const (),
        dgesv_ as *const (),
        sgesv_ as *const (),
    ];
    core::hint::black_box(table);
    core::hint::black_box(crate::cmath::table());
}

fn op(c: c_char) -> Option<Op> {
    match c as u8 {
        b'N' | b'n' => Some(Op::N),
        b'T' | b't' | b'C' | b'c' => Some(Op::T),
        _ => None,
    }
}

fn uplo(c: c_char) -> Option<Uplo> {
    match c as u8 {
        b'U' | b'u' => Some(Uplo::Upper),
        b'L' | b'l' => Some(Uplo::Lower),
        _ => None,
    }
}

fn dim(v: c_int) -> Option<usize> {
    usize::try_from(v).ok()
}

/// The matrix at `p`, `rows x cols` with leading dimension `ld`.
unsafe fn mat_ref<'a, T: Real>(
    p: *const T,
    rows: usize,
    cols: usize,
    ld: usize,
) -> Option<MatRef<'a, T>> {
    let len = extent(rows, cols, ld);
    // SAFETY: the caller passes an array of at least `len` entries (BLAS's contract).
    let data = if len == 0 {
        &[][..]
    } else {
        unsafe { slice::from_raw_parts(p, len) }
    };
    MatRef::new(data, rows, cols, ld)
}

/// The matrix at `p`, writable.
unsafe fn mat_mut<'a, T: Real>(
    p: *mut T,
    rows: usize,
    cols: usize,
    ld: usize,
) -> Option<MatMut<'a, T>> {
    let len = extent(rows, cols, ld);
    // SAFETY: as `mat_ref`, and the caller does not alias this array with another argument.
    let data = if len == 0 {
        &mut [][..]
    } else {
        unsafe { slice::from_raw_parts_mut(p, len) }
    };
    MatMut::new(data, rows, cols, ld)
}

/// The `n`-vector at `p` with increment `inc`.
unsafe fn vec_ref<'a, T>(p: *const T, n: usize, inc: c_int) -> Option<(&'a [T], Stride)> {
    let len = if n == 0 {
        0
    } else {
        (n - 1) * inc.unsigned_abs() as usize + 1
    };
    let stride = Stride::new(n, inc as isize, len.max(1))?;
    // SAFETY: the caller passes `1 + (n - 1) |inc|` entries (BLAS's contract).
    let data = if len == 0 {
        &[][..]
    } else {
        unsafe { slice::from_raw_parts(p, len) }
    };
    Some((data, stride))
}

/// The `n`-vector at `p`, writable.
unsafe fn vec_mut<'a, T>(p: *mut T, n: usize, inc: c_int) -> Option<(&'a mut [T], Stride)> {
    let len = if n == 0 {
        0
    } else {
        (n - 1) * inc.unsigned_abs() as usize + 1
    };
    let stride = Stride::new(n, inc as isize, len.max(1))?;
    // SAFETY: as `vec_ref`, not aliased.
    let data = if len == 0 {
        &mut [][..]
    } else {
        unsafe { slice::from_raw_parts_mut(p, len) }
    };
    Some((data, stride))
}

/// The rows and columns `op(A)` has when it is `rows x cols`: A's stored shape.
fn stored(op: Op, rows: usize, cols: usize) -> (usize, usize) {
    match op {
        Op::N => (rows, cols),
        Op::T => (cols, rows),
    }
}

unsafe fn gemm<T: Real>(
    ta: c_char,
    tb: c_char,
    m: c_int,
    n: c_int,
    k: c_int,
    alpha: T,
    a: *const T,
    lda: c_int,
    b: *const T,
    ldb: c_int,
    beta: T,
    c: *mut T,
    ldc: c_int,
) -> Option<()> {
    let (opa, opb) = (op(ta)?, op(tb)?);
    let (m, n, k) = (dim(m)?, dim(n)?, dim(k)?);
    let (ar, ac) = stored(opa, m, k);
    let (br, bc) = stored(opb, k, n);
    // SAFETY: BLAS's contract for DGEMM's arguments.
    unsafe {
        let a = mat_ref(a, ar, ac, dim(lda)?)?;
        let b = mat_ref(b, br, bc, dim(ldb)?)?;
        let mut c = mat_mut(c, m, n, dim(ldc)?)?;
        blas::gemm((opa, opb), k, alpha, &a, &b, beta, &mut c);
    }
    Some(())
}

unsafe fn gemv<T: Real>(
    t: c_char,
    m: c_int,
    n: c_int,
    alpha: T,
    a: *const T,
    lda: c_int,
    x: *const T,
    incx: c_int,
    beta: T,
    y: *mut T,
    incy: c_int,
) -> Option<()> {
    let op = op(t)?;
    let (m, n) = (dim(m)?, dim(n)?);
    let (xn, yn) = match op {
        Op::N => (n, m),
        Op::T => (m, n),
    };
    // SAFETY: BLAS's contract for DGEMV's arguments.
    unsafe {
        let a = mat_ref(a, m, n, dim(lda)?)?;
        blas::gemv(
            op,
            alpha,
            &a,
            vec_ref(x, xn, incx)?,
            beta,
            vec_mut(y, yn, incy)?,
        );
    }
    Some(())
}

unsafe fn symv<T: Real>(
    ul: c_char,
    n: c_int,
    alpha: T,
    a: *const T,
    lda: c_int,
    x: *const T,
    incx: c_int,
    beta: T,
    y: *mut T,
    incy: c_int,
) -> Option<()> {
    let (ul, n) = (uplo(ul)?, dim(n)?);
    // SAFETY: BLAS's contract for DSYMV's arguments.
    unsafe {
        let a = mat_ref(a, n, n, dim(lda)?)?;
        blas::symv(
            ul,
            alpha,
            &a,
            vec_ref(x, n, incx)?,
            beta,
            vec_mut(y, n, incy)?,
        );
    }
    Some(())
}

unsafe fn syrk<T: Real>(
    ul: c_char,
    t: c_char,
    n: c_int,
    k: c_int,
    alpha: T,
    a: *const T,
    lda: c_int,
    beta: T,
    c: *mut T,
    ldc: c_int,
) -> Option<()> {
    let (ul, op, n, k) = (uplo(ul)?, op(t)?, dim(n)?, dim(k)?);
    let (ar, ac) = stored(op, n, k);
    // SAFETY: BLAS's contract for DSYRK's arguments.
    unsafe {
        let a = mat_ref(a, ar, ac, dim(lda)?)?;
        let mut c = mat_mut(c, n, n, dim(ldc)?)?;
        blas::syrk(ul, op, k, alpha, &a, beta, &mut c);
    }
    Some(())
}

unsafe fn syr2k<T: Real>(
    ul: c_char,
    t: c_char,
    n: c_int,
    k: c_int,
    alpha: T,
    a: *const T,
    lda: c_int,
    b: *const T,
    ldb: c_int,
    beta: T,
    c: *mut T,
    ldc: c_int,
) -> Option<()> {
    let (ul, op, n, k) = (uplo(ul)?, op(t)?, dim(n)?, dim(k)?);
    let (ar, ac) = stored(op, n, k);
    // SAFETY: BLAS's contract for DSYR2K's arguments.
    unsafe {
        let a = mat_ref(a, ar, ac, dim(lda)?)?;
        let b = mat_ref(b, ar, ac, dim(ldb)?)?;
        let mut c = mat_mut(c, n, n, dim(ldc)?)?;
        blas::syr2k(ul, op, k, alpha, &a, &b, beta, &mut c);
    }
    Some(())
}

/// `INFO` for an argument that is out of range: its 1-based position, negated.
fn illegal(position: c_int) -> c_int {
    -position
}

unsafe fn potrf<T: Real>(ul: c_char, n: c_int, a: *mut T, lda: c_int) -> c_int {
    let Some(ul) = uplo(ul) else {
        return illegal(1);
    };
    let Some(n) = dim(n) else { return illegal(2) };
    // SAFETY: LAPACK's contract for DPOTRF's arguments.
    let Some(mut a) = (unsafe { mat_mut(a, n, n, dim(lda).unwrap_or(0)) }) else {
        return illegal(4);
    };
    match factor::cholesky(ul, &mut a) {
        Ok(()) => 0,
        Err(j) => c_int::try_from(j).unwrap_or(c_int::MAX),
    }
}

unsafe fn potrs<T: Real>(
    ul: c_char,
    n: c_int,
    nrhs: c_int,
    a: *const T,
    lda: c_int,
    b: *mut T,
    ldb: c_int,
) -> c_int {
    let Some(ul) = uplo(ul) else {
        return illegal(1);
    };
    let (Some(n), Some(nrhs)) = (dim(n), dim(nrhs)) else {
        return illegal(2);
    };
    // SAFETY: LAPACK's contract for DPOTRS's arguments; `a` is only read.
    unsafe {
        let Some(a) = mat_mut(a.cast_mut(), n, n, dim(lda).unwrap_or(0)) else {
            return illegal(5);
        };
        let Some(mut b) = mat_mut(b, n, nrhs, dim(ldb).unwrap_or(0)) else {
            return illegal(7);
        };
        factor::cholesky_solve(ul, &a, &mut b);
    }
    0
}

unsafe fn gesv<T: Real>(
    n: c_int,
    nrhs: c_int,
    a: *mut T,
    lda: c_int,
    ipiv: *mut c_int,
    b: *mut T,
    ldb: c_int,
) -> c_int {
    let (Some(n), Some(nrhs)) = (dim(n), dim(nrhs)) else {
        return illegal(1);
    };
    // SAFETY: LAPACK's contract for DGESV's arguments (`ipiv` has `n` entries).
    unsafe {
        let Some(mut a) = mat_mut(a, n, n, dim(lda).unwrap_or(0)) else {
            return illegal(4);
        };
        let Some(mut b) = mat_mut(b, n, nrhs, dim(ldb).unwrap_or(0)) else {
            return illegal(7);
        };
        let ipiv = if n == 0 {
            &mut [][..]
        } else {
            slice::from_raw_parts_mut(ipiv, n)
        };
        let mut piv = [0usize; 64];
        if n > piv.len() {
            return illegal(1);
        }
        let result = factor::lu(&mut a, &mut piv[..n]);
        for (o, &p) in ipiv.iter_mut().zip(&piv[..n]) {
            *o = c_int::try_from(p + 1).unwrap_or(c_int::MAX);
        }
        match result {
            Ok(()) => factor::lu_solve(&a, &piv[..n], &mut b),
            Err(j) => return c_int::try_from(j).unwrap_or(c_int::MAX),
        }
    }
    0
}

/// `?syevr` with `RANGE = 'A'`: all eigenvalues ascending into `w`, and with `JOBZ = 'V'`
/// the eigenvectors into `z`. Workspace: `n^2` reals, one integer.
unsafe fn syevr<T: Real>(
    jobz: c_char,
    range: c_char,
    ul: c_char,
    n: c_int,
    a: *mut T,
    lda: c_int,
    m: *mut c_int,
    w: *mut T,
    z: *mut T,
    ldz: c_int,
    isuppz: *mut c_int,
    work: *mut T,
    lwork: c_int,
    iwork: *mut c_int,
    liwork: c_int,
) -> c_int {
    let vectors = match jobz as u8 {
        b'V' | b'v' => true,
        b'N' | b'n' => false,
        _ => return illegal(1),
    };
    if !matches!(range as u8, b'A' | b'a') {
        return illegal(2);
    }
    let Some(ul) = uplo(ul) else {
        return illegal(3);
    };
    let Some(n) = dim(n) else { return illegal(4) };
    let need = (n * n).max(1);
    // SAFETY: LAPACK's contract for DSYEVR's arguments: `work` has `lwork` entries, `w`
    // and (for JOBZ = 'V') `z` hold `n` values and `n` columns, `isuppz` `2 n`.
    unsafe {
        if lwork == -1 || liwork == -1 {
            *work = T::of(need as f64);
            *iwork = 1;
            return 0;
        }
        if dim(lwork).is_none_or(|l| l < need) {
            return illegal(18);
        }
        if liwork < 1 {
            return illegal(20);
        }
        let Some(a) = mat_ref(a.cast_const(), n, n, dim(lda).unwrap_or(0)) else {
            return illegal(6);
        };
        let full = slice::from_raw_parts_mut(work, need);
        let Some(mut s) = MatMut::new(full, n, n, n.max(1)) else {
            return illegal(18);
        };
        for j in 0..n {
            for i in 0..n {
                s.set(i, j, blas::sym_at(&a, ul, i, j));
            }
        }
        let w = if n == 0 {
            &mut [][..]
        } else {
            slice::from_raw_parts_mut(w, n)
        };
        let result = if vectors {
            let Some(mut zm) = mat_mut(z, n, n, dim(ldz).unwrap_or(0)) else {
                return illegal(15);
            };
            let r = eigh(&mut s, w, Some(&mut zm));
            if n > 0 {
                let supp = slice::from_raw_parts_mut(isuppz, 2 * n);
                for k in 0..n {
                    supp[2 * k] = 1;
                    supp[2 * k + 1] = c_int::try_from(n).unwrap_or(c_int::MAX);
                }
            }
            r
        } else {
            eigh(&mut s, w, None)
        };
        match result {
            Ok(()) => {
                *m = c_int::try_from(n).unwrap_or(c_int::MAX);
                0
            }
            Err(_) => 1,
        }
    }
}

/// The thin SVD for `?gesdd` and `?gesvd`: `vectors` for `'S'`, none for `'N'`. Workspace:
/// `max(m, n) min(m, n) + min(m, n)^2` reals.
unsafe fn thin_svd<T: Real>(
    vectors: bool,
    m: usize,
    n: usize,
    a: *const T,
    lda: usize,
    s: *mut T,
    u: *mut T,
    ldu: c_int,
    vt: *mut T,
    ldvt: c_int,
    work: *mut T,
    lwork: c_int,
) -> c_int {
    let (big, small) = (m.max(n), m.min(n));
    let need = (big * small + small * small).max(1);
    // SAFETY: LAPACK's contract for DGESDD's and DGESVD's arguments.
    unsafe {
        if lwork == -1 {
            *work = T::of(need as f64);
            return 0;
        }
        if dim(lwork).is_none_or(|l| l < need) {
            return illegal(12);
        }
        let Some(am) = mat_ref(a, m, n, lda) else {
            return illegal(5);
        };
        let buf = slice::from_raw_parts_mut(work, need);
        let (tall, right) = buf.split_at_mut(big * small);
        // The taller of A and A' (big x small), whose SVD gives A's.
        let Some(mut t) = MatMut::new(tall, big, small, big.max(1)) else {
            return illegal(12);
        };
        for j in 0..small {
            for i in 0..big {
                t.set(i, j, if m >= n { am.at(i, j) } else { am.at(j, i) });
            }
        }
        let Some(mut v) = MatMut::new(right, small, small, small.max(1)) else {
            return illegal(12);
        };
        let sv = if small == 0 {
            &mut [][..]
        } else {
            slice::from_raw_parts_mut(s, small)
        };
        if svd_tall(&mut t, sv, &mut v).is_err() {
            return 1;
        }
        if !vectors {
            return 0;
        }
        // A = T S V' (m >= n) or A' = T S V', A = V S T' (m < n).
        let Some(mut um) = mat_mut(u, m, small, dim(ldu).unwrap_or(0)) else {
            return illegal(8);
        };
        let Some(mut vtm) = mat_mut(vt, small, n, dim(ldvt).unwrap_or(0)) else {
            return illegal(10);
        };
        for k in 0..small {
            for i in 0..m {
                um.set(i, k, if m >= n { t.at(i, k) } else { v.at(i, k) });
            }
            for j in 0..n {
                vtm.set(k, j, if m >= n { v.at(j, k) } else { t.at(j, k) });
            }
        }
    }
    0
}

unsafe fn gesdd<T: Real>(
    jobz: c_char,
    m: c_int,
    n: c_int,
    a: *mut T,
    lda: c_int,
    s: *mut T,
    u: *mut T,
    ldu: c_int,
    vt: *mut T,
    ldvt: c_int,
    work: *mut T,
    lwork: c_int,
) -> c_int {
    let vectors = match jobz as u8 {
        b'S' | b's' => true,
        b'N' | b'n' => false,
        _ => return illegal(1),
    };
    let (Some(m), Some(n), Some(lda)) = (dim(m), dim(n), dim(lda)) else {
        return illegal(2);
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        thin_svd(
            vectors,
            m,
            n,
            a.cast_const(),
            lda,
            s,
            u,
            ldu,
            vt,
            ldvt,
            work,
            lwork,
        )
    }
}

/// `?gesvd` with `JOBU = JOBVT`: the same thin factors as [`gesdd`].
unsafe fn gesvd<T: Real>(
    jobu: c_char,
    jobvt: c_char,
    m: c_int,
    n: c_int,
    a: *mut T,
    lda: c_int,
    svu: (*mut T, *mut T, c_int),
    vtw: (*mut T, c_int, *mut T, c_int),
) -> c_int {
    if !(jobu as u8).eq_ignore_ascii_case(&(jobvt as u8)) {
        return illegal(2);
    }
    let ((s, u, ldu), (vt, ldvt, work, lwork)) = (svu, vtw);
    // SAFETY: forwarded from the caller's contract.
    unsafe { gesdd(jobu, m, n, a, lda, s, u, ldu, vt, ldvt, work, lwork) }
}

/// The exported symbols, one `f64` (`d`) and one `f32` (`s`) name per routine.
macro_rules! export {
    ($t:ty, $gemm:ident, $gemv:ident, $symv:ident, $syrk:ident, $syr2k:ident, $potrf:ident,
     $potrs:ident, $gesv:ident, $syevr:ident, $gesdd:ident, $gesvd:ident) => {
        /// BLAS `?GEMM`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $gemm(
            ta: *const c_char,
            tb: *const c_char,
            m: *const c_int,
            n: *const c_int,
            k: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            b: *const $t,
            ldb: *const c_int,
            beta: *const $t,
            c: *mut $t,
            ldc: *const c_int,
        ) {
            // SAFETY: every scalar argument points at one value (Fortran's convention).
            unsafe {
                gemm(
                    *ta, *tb, *m, *n, *k, *alpha, a, *lda, b, *ldb, *beta, c, *ldc,
                )
            };
        }

        /// BLAS `?GEMV`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $gemv(
            t: *const c_char,
            m: *const c_int,
            n: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            x: *const $t,
            incx: *const c_int,
            beta: *const $t,
            y: *mut $t,
            incy: *const c_int,
        ) {
            // SAFETY: as above.
            unsafe { gemv(*t, *m, *n, *alpha, a, *lda, x, *incx, *beta, y, *incy) };
        }

        /// BLAS `?SYMV`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $symv(
            ul: *const c_char,
            n: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            x: *const $t,
            incx: *const c_int,
            beta: *const $t,
            y: *mut $t,
            incy: *const c_int,
        ) {
            // SAFETY: as above.
            unsafe { symv(*ul, *n, *alpha, a, *lda, x, *incx, *beta, y, *incy) };
        }

        /// BLAS `?SYRK`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $syrk(
            ul: *const c_char,
            t: *const c_char,
            n: *const c_int,
            k: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            beta: *const $t,
            c: *mut $t,
            ldc: *const c_int,
        ) {
            // SAFETY: as above.
            unsafe { syrk(*ul, *t, *n, *k, *alpha, a, *lda, *beta, c, *ldc) };
        }

        /// BLAS `?SYR2K`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $syr2k(
            ul: *const c_char,
            t: *const c_char,
            n: *const c_int,
            k: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            b: *const $t,
            ldb: *const c_int,
            beta: *const $t,
            c: *mut $t,
            ldc: *const c_int,
        ) {
            // SAFETY: as above.
            unsafe { syr2k(*ul, *t, *n, *k, *alpha, a, *lda, b, *ldb, *beta, c, *ldc) };
        }

        /// LAPACK `?POTRF`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $potrf(
            ul: *const c_char,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            info: *mut c_int,
        ) {
            // SAFETY: as above.
            unsafe { *info = potrf(*ul, *n, a, *lda) };
        }

        /// LAPACK `?POTRS`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $potrs(
            ul: *const c_char,
            n: *const c_int,
            nrhs: *const c_int,
            a: *const $t,
            lda: *const c_int,
            b: *mut $t,
            ldb: *const c_int,
            info: *mut c_int,
        ) {
            // SAFETY: as above.
            unsafe { *info = potrs(*ul, *n, *nrhs, a, *lda, b, *ldb) };
        }

        /// LAPACK `?GESV`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $gesv(
            n: *const c_int,
            nrhs: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            ipiv: *mut c_int,
            b: *mut $t,
            ldb: *const c_int,
            info: *mut c_int,
        ) {
            // SAFETY: as above.
            unsafe { *info = gesv(*n, *nrhs, a, *lda, ipiv, b, *ldb) };
        }

        /// LAPACK `?SYEVR` (`RANGE = 'A'` only).
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $syevr(
            jobz: *const c_char,
            range: *const c_char,
            ul: *const c_char,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            _vl: *const $t,
            _vu: *const $t,
            _il: *const c_int,
            _iu: *const c_int,
            _abstol: *const $t,
            m: *mut c_int,
            w: *mut $t,
            z: *mut $t,
            ldz: *const c_int,
            isuppz: *mut c_int,
            work: *mut $t,
            lwork: *const c_int,
            iwork: *mut c_int,
            liwork: *const c_int,
            info: *mut c_int,
        ) {
            // SAFETY: as above.
            unsafe {
                *info = syevr(
                    *jobz, *range, *ul, *n, a, *lda, m, w, z, *ldz, isuppz, work, *lwork, iwork,
                    *liwork,
                );
            }
        }

        /// LAPACK `?GESDD` (`JOBZ = 'S'` or `'N'`).
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $gesdd(
            jobz: *const c_char,
            m: *const c_int,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            s: *mut $t,
            u: *mut $t,
            ldu: *const c_int,
            vt: *mut $t,
            ldvt: *const c_int,
            work: *mut $t,
            lwork: *const c_int,
            _iwork: *mut c_int,
            info: *mut c_int,
        ) {
            // SAFETY: as above.
            unsafe {
                *info = gesdd(*jobz, *m, *n, a, *lda, s, u, *ldu, vt, *ldvt, work, *lwork);
            }
        }

        /// LAPACK `?GESVD` (`JOBU = JOBVT = 'S'` or `'N'`).
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $gesvd(
            jobu: *const c_char,
            jobvt: *const c_char,
            m: *const c_int,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            s: *mut $t,
            u: *mut $t,
            ldu: *const c_int,
            vt: *mut $t,
            ldvt: *const c_int,
            work: *mut $t,
            lwork: *const c_int,
            info: *mut c_int,
        ) {
            // SAFETY: as above.
            unsafe {
                *info = gesvd(
                    *jobu,
                    *jobvt,
                    *m,
                    *n,
                    a,
                    *lda,
                    (s, u, *ldu),
                    (vt, *ldvt, work, *lwork),
                );
            }
        }
    };
}

export!(
    f64, dgemm_, dgemv_, dsymv_, dsyrk_, dsyr2k_, dpotrf_, dpotrs_, dgesv_, dsyevr_, dgesdd_,
    dgesvd_
);
export!(
    f32, sgemm_, sgemv_, ssymv_, ssyrk_, ssyr2k_, spotrf_, spotrs_, sgesv_, ssyevr_, sgesdd_,
    sgesvd_
);
