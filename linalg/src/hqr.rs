//! Eigenvalues of a general real matrix: reduction to upper Hessenberg form by stabilised
//! elementary similarity transformations, then the Francis double-shift QR iteration
//! (EISPACK's `elmhes` and `hqr`; Press et al., *Numerical Recipes*, 2nd ed., Sections
//! 11.5 and 11.6). Indices below are 1-based, as in those listings, so that the code can be
//! read beside them.

/// Iterations per eigenvalue before the method gives up, times the order `n` (EISPACK's
/// budget of `30 n`), with an exceptional shift every 10 (`hqr` shifts at 10 and 20 and gives
/// up at 30: the loop with a bending mode and an integrator, 12 x 12 with repeated
/// structure, needed more).
const MAX_ITS: usize = 30;

/// An `(n + 1) x (n + 1)` row-major buffer addressed from 1.
struct OneBased {
    n: usize,
    v: Vec<f64>,
}

impl OneBased {
    fn at(&self, i: usize, j: usize) -> f64 {
        self.v[i * (self.n + 1) + j]
    }
    fn set(&mut self, i: usize, j: usize, x: f64) {
        self.v[i * (self.n + 1) + j] = x;
    }
    fn sub(&mut self, i: usize, j: usize, x: f64) {
        self.v[i * (self.n + 1) + j] -= x;
    }
}

/// The eigenvalues `(re, im)` of the `n x n` matrix stored row-major in `m`; `None` if the
/// iteration does not converge (a NaN or infinite entry, in practice).
pub fn eigenvalues(m: &[f64], n: usize) -> Option<Vec<(f64, f64)>> {
    if m.len() < n * n || m[..n * n].iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut a = OneBased {
        n,
        v: vec![0.0; (n + 1) * (n + 1)],
    };
    for i in 1..=n {
        for j in 1..=n {
            a.set(i, j, m[(i - 1) * n + j - 1]);
        }
    }
    elmhes(&mut a);
    let mut wr = vec![0.0; n + 1];
    let mut wi = vec![0.0; n + 1];
    hqr(&mut a, &mut wr, &mut wi)?;
    Some((1..=n).map(|i| (wr[i], wi[i])).collect())
}

/// The largest real part of an eigenvalue of the `n x n` matrix stored row-major in `m`.
pub fn spectral_abscissa(m: &[f64], n: usize) -> Option<f64> {
    let e = eigenvalues(m, n)?;
    Some(e.iter().fold(f64::NEG_INFINITY, |a, &(re, _)| a.max(re)))
}

/// Upper Hessenberg form by Gaussian elimination with pivoting (`elmhes`); the entries
/// below the subdiagonal are cleared.
fn elmhes(a: &mut OneBased) {
    let n = a.n;
    for m in 2..n {
        let mut x: f64 = 0.0;
        let mut i = m;
        for j in m..=n {
            if a.at(j, m - 1).abs() > x.abs() {
                x = a.at(j, m - 1);
                i = j;
            }
        }
        if i != m {
            for j in m - 1..=n {
                let (p, q) = (a.at(i, j), a.at(m, j));
                a.set(i, j, q);
                a.set(m, j, p);
            }
            for j in 1..=n {
                let (p, q) = (a.at(j, i), a.at(j, m));
                a.set(j, i, q);
                a.set(j, m, p);
            }
        }
        if x != 0.0 {
            for i in m + 1..=n {
                let mut y = a.at(i, m - 1);
                if y != 0.0 {
                    y /= x;
                    a.set(i, m - 1, y);
                    for j in m..=n {
                        let d = y * a.at(m, j);
                        a.sub(i, j, d);
                    }
                    for j in 1..=n {
                        let d = y * a.at(j, i);
                        a.sub(j, m, -d);
                    }
                }
            }
        }
    }
    for i in 3..=n {
        for j in 1..i - 1 {
            a.set(i, j, 0.0);
        }
    }
}

/// `|a|` with the sign of `b` (Fortran's `SIGN`).
fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 { a.abs() } else { -a.abs() }
}

/// The Francis double-shift QR iteration on the upper Hessenberg `a` (`hqr`): eigenvalues
/// into `wr`, `wi` (1-based).
fn hqr(a: &mut OneBased, wr: &mut [f64], wi: &mut [f64]) -> Option<()> {
    let n = a.n;
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in (i.max(2) - 1)..=n {
            anorm += a.at(i, j).abs();
        }
    }
    let mut nn = n;
    let mut t = 0.0;
    while nn >= 1 {
        let mut its = 0;
        loop {
            let l = small_subdiagonal(a, nn, anorm);
            let x = a.at(nn, nn);
            if l == nn {
                wr[nn] = x + t;
                wi[nn] = 0.0;
                nn -= 1;
                break;
            }
            let y = a.at(nn - 1, nn - 1);
            let w = a.at(nn, nn - 1) * a.at(nn - 1, nn);
            if l == nn - 1 {
                two_by_two((x, t), y, w, (&mut wr[nn - 1..=nn], &mut wi[nn - 1..=nn]));
                nn -= 2;
                break;
            }
            if its == MAX_ITS * n {
                return None;
            }
            let (mut x, mut y, mut w) = (x, y, w);
            if its > 0 && its % 10 == 0 {
                // An exceptional shift.
                t += x;
                for i in 1..=nn {
                    a.sub(i, i, x);
                }
                let s = a.at(nn, nn - 1).abs() + a.at(nn - 1, nn - 2).abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            qr_step(a, l, nn, (x, y, w));
        }
    }
    Some(())
}

/// The `l` at which the active block `l..=nn` starts: the first negligible subdiagonal
/// entry from the bottom (set to zero), or 1.
fn small_subdiagonal(a: &mut OneBased, nn: usize, anorm: f64) -> usize {
    let mut l = nn;
    while l >= 2 {
        let mut s = a.at(l - 1, l - 1).abs() + a.at(l, l).abs();
        if s == 0.0 {
            s = anorm;
        }
        if a.at(l, l - 1).abs() + s == s {
            a.set(l, l - 1, 0.0);
            break;
        }
        l -= 1;
    }
    l.max(1)
}

/// The eigenvalues of the trailing 2 x 2 block `[[y, .], [., x]]` (shifted back by `t`),
/// `w` the product of its off-diagonal entries, into `wr`, `wi` (its two rows).
fn two_by_two((x, t): (f64, f64), y: f64, w: f64, (wr, wi): (&mut [f64], &mut [f64])) {
    let p = 0.5 * (y - x);
    let q = p * p + w;
    let z = q.abs().sqrt();
    let x = x + t;
    if q >= 0.0 {
        let z = p + sign(z, p);
        wr[0] = x + z;
        wr[1] = if z != 0.0 { x - w / z } else { x + z };
        wi[0] = 0.0;
        wi[1] = 0.0;
    } else {
        wr[0] = x + p;
        wr[1] = x + p;
        wi[0] = -z;
        wi[1] = z;
    }
}

/// The first row `m` (from `nn - 2` down to `l`) at which the double shift can start, and
/// the first column `(p, q, r)` of the shifted product, scaled (`hqr`).
fn shift_start(a: &OneBased, l: usize, nn: usize, (x, y, w): (f64, f64, f64)) -> (usize, [f64; 3]) {
    let mut m = nn - 2;
    loop {
        let z = a.at(m, m);
        let r = x - z;
        let s = y - z;
        let p = (r * s - w) / a.at(m + 1, m) + a.at(m, m + 1);
        let q = a.at(m + 1, m + 1) - z - r - s;
        let r = a.at(m + 2, m + 1);
        let s = p.abs() + q.abs() + r.abs();
        let (p, q, r) = (p / s, q / s, r / s);
        if m == l {
            return (m, [p, q, r]);
        }
        let u = a.at(m, m - 1).abs() * (q.abs() + r.abs());
        let v = p.abs() * (a.at(m - 1, m - 1).abs() + z.abs() + a.at(m + 1, m + 1).abs());
        if u + v == v {
            return (m, [p, q, r]);
        }
        m -= 1;
    }
}

/// One double-shift QR step on rows and columns `l..=nn` with shifts from `(x, y, w)`
/// (`hqr`'s Householder reflections, applied as the listing orders them).
fn qr_step(a: &mut OneBased, l: usize, nn: usize, shifts: (f64, f64, f64)) {
    let (m, [mut p, mut q, mut r]) = shift_start(a, l, nn, shifts);
    for i in m + 2..=nn {
        a.set(i, i - 2, 0.0);
        if i != m + 2 {
            a.set(i, i - 3, 0.0);
        }
    }
    let mut x = 0.0;
    for k in m..nn {
        if k != m {
            p = a.at(k, k - 1);
            q = a.at(k + 1, k - 1);
            r = if k != nn - 1 { a.at(k + 2, k - 1) } else { 0.0 };
            x = p.abs() + q.abs() + r.abs();
            if x != 0.0 {
                p /= x;
                q /= x;
                r /= x;
            }
        }
        let s = sign((p * p + q * q + r * r).sqrt(), p);
        if s == 0.0 {
            continue;
        }
        if k == m {
            if l != m {
                let v = -a.at(k, k - 1);
                a.set(k, k - 1, v);
            }
        } else {
            a.set(k, k - 1, -s * x);
        }
        p += s;
        let (hx, hy, hz) = (p / s, q / s, r / s);
        let (q, r) = (q / p, r / p);
        for j in k..=nn {
            let mut p = a.at(k, j) + q * a.at(k + 1, j);
            if k != nn - 1 {
                p += r * a.at(k + 2, j);
                a.sub(k + 2, j, p * hz);
            }
            a.sub(k + 1, j, p * hy);
            a.sub(k, j, p * hx);
        }
        let mmin = nn.min(k + 3);
        for i in l..=mmin {
            let mut p = hx * a.at(i, k) + hy * a.at(i, k + 1);
            if k != nn - 1 {
                p += hz * a.at(i, k + 2);
                a.sub(i, k + 2, p * r);
            }
            a.sub(i, k + 1, p * q);
            a.sub(i, k, p);
        }
    }
}
