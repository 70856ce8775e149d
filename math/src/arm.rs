//! Any arm: `S` constant-curvature sections from the base outwards, section `s` moved by
//! `n_s` tendons (docs/kinematics.md). One mechanism for every size, bounded before any
//! work ([`MAX_SECTIONS`], [`MAX_TENDONS`]).
//!
//! - **Coordinates.** Section `t` has the bending coordinates `m_t = (l_t, a_t, b_t)` of
//!   [`crate::kinematics`] (`(a, b) = k l (cos phi, sin phi)`, regular on the straight arm),
//!   in the frame of its base; the frames follow each other without twist.
//! - **Forward map.** `P_s = P_{s-1} + R_{s-1} p(m_s)` and `R_s = R_{s-1} Rot(m_s)` (eq. K1),
//!   with `p` = [`crate::kinematics::tip_of_bend`] and `Rot` =
//!   [`crate::kinematics::rotation_of_bend`]; the state `eta = [P_1; ...; P_S]` stacks the
//!   end of every section in the base frame (`3 S` values).
//! - **Tendons.** Tendon `k` of section `s` (angle `psi_sk`, radius `d_s`) runs from the base
//!   through every section `t <= s` at the same angle; in section `t` its length is
//!   `l_t - d_s (a_t cos psi_sk + b_t sin psi_sk)` (eq. K2). Every tendon length is the
//!   constant routing matrix `C` (block lower triangular) times `m = [m_1; ...; m_S]`.
//! - **Inverse map.** Section by section: `m_s` is the arc to `R_{s-1}' (P_s - P_{s-1})`
//!   ([`crate::kinematics::bend_of_tip`]), unique where it exists.
//! - **Jacobian.** `d P_s / d m_t = R_{t-1} (d p / d m_t + d (Rot(m_t) v) / d m_t)` for
//!   `t <= s`, `v = R_t' (P_s - P_t)` the rest of the chain in section `t`'s end frame
//!   (eq. K3), and `J = (d eta / d m) C^+` with `C^+ = (C' C)^-1 C'`: with three tendons a
//!   section `C` is square and `C^+ = C^-1`; with more, only lengths in the range of `C`
//!   are consistent and [`Arm::project`] maps a command there.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-safe tests, see `crate::interval`

use crate::dense::{Matrix, cholesky_n, lower_inverse_n};
use crate::kinematics::{
    bend_of_tip, rotation_derivatives, rotation_of_bend, tip_jacobian_of_bend, tip_of_bend,
};
use crate::mat3::{self, Mat3, Vec3};

pub mod fuzzy;

/// Most sections an arm may have.
pub const MAX_SECTIONS: usize = 3;
/// Fewest tendons a section needs (its bending and length have three coordinates).
pub const MIN_TENDONS: usize = 3;
/// Most tendons a section may have.
pub const MAX_TENDONS: usize = 8;

/// One section's tendons: radius `d` (m) and angles `psi` (degrees, as given).
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Distance of the section's tendons from the backbone (m).
    pub d: f64,
    /// The angles of its tendons around the backbone (degrees).
    pub tendon_angles_deg: Vec<f64>,
}

/// Why an arm cannot be built; `section` counts from 0.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmError {
    /// No section, or more than [`MAX_SECTIONS`].
    Sections(usize),
    /// A section with fewer than [`MIN_TENDONS`] or more than [`MAX_TENDONS`] tendons.
    Tendons {
        /// The section.
        section: usize,
        /// How many it has.
        count: usize,
    },
    /// A radius that is not positive and finite.
    Radius {
        /// The section.
        section: usize,
        /// The radius.
        d: f64,
    },
    /// Angles that are not finite, coincide, or leave the section's bending undetermined
    /// (its block of the routing matrix is singular).
    Angles {
        /// The section.
        section: usize,
        /// The angles (degrees).
        angles: Vec<f64>,
    },
    /// Every section's own tendons determine its bending, but the whole routing matrix is
    /// numerically singular (radii of very different scales, e.g. one near underflow).
    Routing,
}

impl std::fmt::Display for ArmError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArmError::Sections(n) => write!(f, "expected 1 to {MAX_SECTIONS} sections, found {n}"),
            ArmError::Tendons { section, count } => write!(
                f,
                "section {}: expected {MIN_TENDONS} to {MAX_TENDONS} tendons, found {count}",
                section + 1
            ),
            ArmError::Radius { section, d } => write!(
                f,
                "section {}: expected a positive tendon radius d, found {}",
                section + 1,
                crate::text::Num(*d)
            ),
            ArmError::Angles { section, angles } => write!(
                f,
                "section {}: tendon angles {angles:?} do not determine the bending (angles that coincide, or a singular routing matrix)",
                section + 1
            ),
            ArmError::Routing => f.write_str(
                "the routing matrix C' C is numerically singular: tendon radii of very different scales",
            ),
        }
    }
}

impl std::error::Error for ArmError {}

/// An arm of `S` sections (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    sections: Vec<Section>,
    /// `C`: tendon lengths `= C m`, tendons in section order.
    routing: Matrix,
    /// `C^+ = (C' C)^-1 C'`.
    pseudo_inverse: Matrix,
    /// An orthonormal basis of the range of `C` (tendons x `3 S`).
    consistent: Matrix,
}

/// The routing matrix's rows for section `s`'s tendons: `(1, -d cos psi, -d sin psi)` in
/// the columns of every section `t <= s` (eq. K2).
fn routing_matrix(sections: &[Section]) -> Matrix {
    let n = 3 * sections.len();
    let rows: Vec<(usize, f64, f64)> = sections
        .iter()
        .enumerate()
        .flat_map(|(s, sec)| {
            sec.tendon_angles_deg.iter().map(move |deg| {
                let psi = deg.to_radians();
                (s, -sec.d * psi.cos(), -sec.d * psi.sin())
            })
        })
        .collect();
    Matrix::from_fn(rows.len(), n, |r, c| {
        let (s, ca, cb) = rows[r];
        if c / 3 > s { 0.0 } else { [1.0, ca, cb][c % 3] }
    })
}

/// `(C' C)^-1 C'` and `C L^-T`, with `(C' C)^-1 = L^-T L^-1` from the Cholesky factor `L`
/// of `C' C` (at most 9 x 9, `dense::cholesky_n`); `None` when `C' C` is not numerically
/// positive definite. `C L^-T` has orthonormal columns (`L^-1 C' C L^-T = I`) spanning the
/// range of `C`: the consistent commands.
fn pseudo_inverse(c: &Matrix) -> Option<(Matrix, Matrix)> {
    let ct = c.transpose();
    let g = ct.mul(c);
    let n = g.rows();
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|r| (0..n).map(|k| g.at(r, k)).collect())
        .collect();
    let l_inv = Matrix::from_fn(n, n, {
        let li = lower_inverse_n(&cholesky_n(&rows)?)?;
        move |r, k| li[r][k]
    });
    let l_inv_t = l_inv.transpose();
    Some((l_inv_t.mul(&l_inv).mul(&ct), c.mul(&l_inv_t)))
}

/// Checks one section's sizes and angles; its own block of the routing matrix must have
/// full column rank (scale-free condition number below 1e6, as a single section's).
fn check_section(s: usize, sec: &Section) -> Result<(), ArmError> {
    let count = sec.tendon_angles_deg.len();
    if !(MIN_TENDONS..=MAX_TENDONS).contains(&count) {
        return Err(ArmError::Tendons { section: s, count });
    }
    if !(sec.d > 0.0 && sec.d.is_finite()) {
        return Err(ArmError::Radius {
            section: s,
            d: sec.d,
        });
    }
    let bad = || ArmError::Angles {
        section: s,
        angles: sec.tendon_angles_deg.clone(),
    };
    let angles = &sec.tendon_angles_deg;
    if angles.iter().any(|a| !a.is_finite()) {
        return Err(bad());
    }
    for (i, a) in angles.iter().enumerate() {
        for b in &angles[..i] {
            let gap = (a - b).rem_euclid(360.0);
            if gap.min(360.0 - gap) < 1e-6 {
                return Err(bad());
            }
        }
    }
    // Normalised columns (1, cos psi, sin psi): the radius only scales two of them.
    let own = Section {
        d: 1.0,
        tendon_angles_deg: angles.clone(),
    };
    let block = routing_matrix(std::slice::from_ref(&own));
    let g = block.transpose().mul(&block);
    let g3: Mat3 = [0, 1, 2].map(|r| [0, 1, 2].map(|c| g.at(r, c)));
    let sv = mat3::singular_values(&g3);
    if !(sv[2] > 0.0 && sv[0] / sv[2] < 1e12) {
        return Err(bad());
    }
    Ok(())
}

impl Arm {
    /// The arm of `sections`, from the base outwards. Refuses sizes outside the bounds and
    /// tendon sets that do not determine a section's bending.
    pub fn new(sections: Vec<Section>) -> Result<Arm, ArmError> {
        if sections.is_empty() || sections.len() > MAX_SECTIONS {
            return Err(ArmError::Sections(sections.len()));
        }
        for (s, sec) in sections.iter().enumerate() {
            check_section(s, sec)?;
        }
        let routing = routing_matrix(&sections);
        let (pseudo_inverse, consistent) = pseudo_inverse(&routing).ok_or(ArmError::Routing)?;
        Ok(Arm {
            sections,
            routing,
            pseudo_inverse,
            consistent,
        })
    }

    /// The sections.
    pub fn sections(&self) -> &[Section] {
        &self.sections
    }

    /// The state's size, `3 S`.
    pub fn state_dim(&self) -> usize {
        3 * self.sections.len()
    }

    /// Tendons in all, in section order.
    pub fn tendons(&self) -> usize {
        self.routing.rows()
    }

    /// The routing matrix `C` (tendons x `3 S`): tendon lengths `= C m` (eq. K2).
    pub fn routing(&self) -> &Matrix {
        &self.routing
    }

    /// `C^+ = (C' C)^-1 C'` (`3 S` x tendons).
    pub fn pseudo_inverse(&self) -> &Matrix {
        &self.pseudo_inverse
    }

    /// `R = C L^-T` (tendons x `3 S`, `L L' = C' C`): orthonormal columns (`R' R = I`)
    /// spanning the range of `C`. Every `u = R v` is a consistent command, and the arm's
    /// response to any command is that of its consistent part, `J u = J R R' u` (`C^+ R R' =
    /// C^+`): a law may decide `v` (`3 S` values) against the square `J R` and command
    /// `R v` (docs/kinematics.md, "Commands in the range of C"). With three tendons a
    /// section every command is consistent and `R` is orthogonal.
    pub fn consistent_basis(&self) -> &Matrix {
        &self.consistent
    }

    /// An orthonormal basis of the commands no arm can follow, the complement of the range
    /// of `C` (`tendons - 3 S` vectors of `tendons` entries, orthogonal to every column of
    /// [`Arm::consistent_basis`]): `u - N N' u` is `u`'s consistent part. Empty with three
    /// tendons a section. Built by Gram-Schmidt, twice, on `e_k - R R' e_k` in tendon order,
    /// keeping each residual longer than `1/(2 sqrt(tendons))`: while the basis is
    /// incomplete, the projector `Q` onto what remains has trace at least 1, so some `e_k`
    /// has `|Q e_k| >= 1/sqrt(tendons)`, and it was kept when its turn came.
    pub fn inconsistent_basis(&self) -> Vec<Vec<f64>> {
        let (n, r) = (self.tendons(), &self.consistent);
        let want = n - self.state_dim();
        let mut basis: Vec<Vec<f64>> = Vec::with_capacity(want);
        for k in 0..n {
            if basis.len() == want {
                break;
            }
            let mut v: Vec<f64> = (0..n).map(|i| if i == k { 1.0 } else { 0.0 }).collect();
            for _ in 0..2 {
                for c in 0..r.cols() {
                    let dot: f64 = (0..n).map(|i| r.at(i, c) * v[i]).sum();
                    (0..n).for_each(|i| v[i] -= dot * r.at(i, c));
                }
                for b in &basis {
                    let dot: f64 = b.iter().zip(&v).map(|(x, y)| x * y).sum();
                    v.iter_mut().zip(b).for_each(|(x, y)| *x -= dot * y);
                }
            }
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 1.0 / (2.0 * (n as f64).sqrt()) {
                basis.push(v.iter().map(|x| x / norm).collect());
            }
        }
        basis
    }

    /// Tendon lengths of bending coordinates `m` (one `(l, a, b)` per section).
    pub fn tendon_lengths_of(&self, m: &[Vec3]) -> Vec<f64> {
        let flat: Vec<f64> = m.iter().flatten().copied().collect();
        self.routing.apply(&flat)
    }

    /// The bending coordinates whose lengths are nearest `lengths` (least squares; exact
    /// for lengths in the range of `C`).
    pub fn bend_of_lengths(&self, lengths: &[f64]) -> Vec<Vec3> {
        let m = self.pseudo_inverse.apply(lengths);
        m.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
    }

    /// `u` projected onto the range of `C` (`C C^+ u`): the consistent command nearest `u`.
    /// With three tendons a section every command is consistent and this is `u` (up to
    /// rounding).
    pub fn project(&self, u: &[f64]) -> Vec<f64> {
        self.routing.apply(&self.pseudo_inverse.apply(u))
    }

    /// The frames along the chain: `(P_s, R_s)` for `s = 0..S` (eq. K1), `P_0 = 0`,
    /// `R_0 = I` first.
    /// Entries of `m` past the arm's sections are ignored.
    fn chain(&self, m: &[Vec3]) -> Vec<(Vec3, Mat3)> {
        let (mut p, mut r) = ([0.0; 3], mat3::IDENTITY);
        let mut out = vec![(p, r)];
        for ms in m.iter().take(self.sections.len()) {
            let tip = mat3::mul_vec(&r, &tip_of_bend(ms));
            p = [0, 1, 2].map(|i| p[i] + tip[i]);
            r = mat3::mul(&r, &rotation_of_bend(ms));
            out.push((p, r));
        }
        out
    }

    /// `eta = [P_1; ...; P_S]`, every section's end in the base frame, from bending
    /// coordinates (eq. K1).
    pub fn forward(&self, m: &[Vec3]) -> Vec<f64> {
        self.chain(m)[1..].iter().flat_map(|(p, _)| *p).collect()
    }

    /// The bending coordinates that put every section's end at `eta`, section by section;
    /// `None` where `eta` has the wrong size or no arc reaches one end.
    pub fn inverse(&self, eta: &[f64]) -> Option<Vec<Vec3>> {
        if eta.len() != self.state_dim() {
            return None;
        }
        let (mut p, mut r) = ([0.0; 3], mat3::IDENTITY);
        let mut out = Vec::with_capacity(self.sections.len());
        for end in eta.chunks(3) {
            let rel = [0, 1, 2].map(|i| end[i] - p[i]);
            let ms = bend_of_tip(&mat3::mul_vec(&mat3::transpose(&r), &rel))?;
            p = [end[0], end[1], end[2]];
            r = mat3::mul(&r, &rotation_of_bend(&ms));
            out.push(ms);
        }
        Some(out)
    }

    /// Every section's end in the frame of its base, `R_{s-1}' (P_s - P_{s-1})`: the
    /// coordinates a section's memberships act on (the paper's `x, y, z` for `S = 1`).
    /// `None` where `eta` has the wrong size or no arc reaches one end.
    pub fn local_ends(&self, eta: &[f64]) -> Option<Vec<Vec3>> {
        let m = self.inverse(eta)?;
        Some(m.iter().map(tip_of_bend).collect())
    }

    /// `eta` from every section's end in the frame of its base (the inverse of
    /// [`Arm::local_ends`]); `None` where no arc reaches one of them.
    pub fn from_local_ends(&self, ends: &[Vec3]) -> Option<Vec<f64>> {
        if ends.len() != self.sections.len() {
            return None;
        }
        let m: Option<Vec<Vec3>> = ends.iter().map(bend_of_tip).collect();
        Some(self.forward(&m?))
    }

    /// `d eta / d m` (`3 S` x `3 S`, block lower triangular; eq. K3).
    pub fn jacobian_of_bend(&self, m: &[Vec3]) -> Matrix {
        // One entry per section: extra entries are ignored, missing ones leave zero rows.
        let m = &m[..m.len().min(self.sections.len())];
        let chain = self.chain(m);
        let n = self.state_dim();
        let mut j = vec![0.0; n * n];
        for s in 1..=m.len() {
            for t in 1..=s {
                let (p_t, r_t) = chain[t];
                let r_before = chain[t - 1].1;
                let rest: Vec3 = [0, 1, 2].map(|i| chain[s].0[i] - p_t[i]);
                let v = mat3::mul_vec(&mat3::transpose(&r_t), &rest);
                let mut local = tip_jacobian_of_bend(&m[t - 1]);
                let [da, db] = rotation_derivatives(&m[t - 1], &v);
                for i in 0..3 {
                    local[i][1] += da[i];
                    local[i][2] += db[i];
                }
                let block = mat3::mul(&r_before, &local);
                for (i, row) in block.iter().enumerate() {
                    for (k, x) in row.iter().enumerate() {
                        j[(3 * (s - 1) + i) * n + 3 * (t - 1) + k] = *x;
                    }
                }
            }
        }
        Matrix::from_fn(n, n, |r, c| j[r * n + c])
    }

    /// `J(eta) = (d eta / d m) C^+` (`3 S` x tendons): `eta' = J u` for tendon speeds `u` in
    /// the range of `C`. `None` where no arc reaches `eta`.
    pub fn jacobian(&self, eta: &[f64]) -> Option<Matrix> {
        let m = self.inverse(eta)?;
        Some(self.jacobian_of_bend(&m).mul(&self.pseudo_inverse))
    }

    /// Tendon lengths that put every section's end at `eta`; `None` where no arc reaches.
    pub fn tendon_lengths(&self, eta: &[f64]) -> Option<Vec<f64>> {
        self.inverse(eta).map(|m| self.tendon_lengths_of(&m))
    }
}
