//! The branch and bound every prover shares, over boxes of any dimension `N` (the tip's
//! three coordinates, or an arm's `3 S`): the box split in [`PARTS`] parts proved on as many
//! threads as the machine offers, largest boxes first within each part's share of the box
//! budget, the parts' tallies merged in their order (the same result on any machine).

use std::collections::BinaryHeap;

use super::{MAX_COUNTEREXAMPLES, ProofError, ProofSettings};
use crate::interval::Interval;

/// What the branch and bound asks of a prover: how many conditions, which hold on a whole
/// box, and which fail at a point.
pub(super) trait BoxProver<const N: usize> {
    fn conditions(&self) -> usize;
    /// The `pending` conditions proved on the box `b` (centre `centre`), as a bit mask.
    fn proved_on(&mut self, b: &[Interval; N], centre: &[f64; N], pending: u64) -> u64;
    /// The `pending` conditions failing at `eta` (float eigenvalues: a finding, not a
    /// proof), and the least relative eigenvalue there.
    fn check_at(&mut self, eta: &[f64; N], pending: u64) -> (u64, f64);
}

/// A box on the stack: its sides, the conditions still to prove, its share of the volume.
#[derive(Debug, Clone, Copy)]
struct Pending<const N: usize> {
    b: [[f64; 2]; N],
    mask: u64,
}

/// Parts the workspace is cut into for the prover's threads: a fixed number, so that the
/// result does not depend on how many cores run it.
pub const PARTS: usize = 8;

/// What the branch and bound over one part of the workspace found.
#[derive(Debug)]
pub(super) struct Tally<const N: usize> {
    pub(super) boxes: usize,
    /// Share of the whole workspace's volume proved.
    pub(super) proved_volume: f64,
    pub(super) failing: usize,
    pub(super) unproved: usize,
    /// Its budget ran out with boxes left.
    pub(super) exhausted: bool,
    /// The worst failing centres: (relative eigenvalue, centre, failing conditions).
    pub(super) found: Vec<(f64, [f64; N], u64)>,
    /// The weakest unproved centres.
    pub(super) weak: Vec<(f64, [f64; N], u64)>,
}

impl<const N: usize> Tally<N> {
    /// The share of the workspace proved: 1 exactly when no box failed or was left
    /// unproved, otherwise the proved volume, kept below 1 (a partial proof never reads as a
    /// complete one after rounding).
    pub(super) fn fraction(&self) -> f64 {
        if self.failing == 0 && self.unproved == 0 {
            1.0
        } else {
            self.proved_volume.min(1.0 - f64::EPSILON)
        }
    }
}

/// The branch and bound of [`prove`] for any [`BoxProver`] (`make` builds one per thread):
/// the workspace cut into [`PARTS`] parts, each with an equal share of the box budget, on as
/// many threads as the machine offers, the parts' tallies merged in their order.
pub(super) fn branch_and_bound<const N: usize, P: BoxProver<N>>(
    make: impl Fn() -> Result<P, ProofError> + Sync,
    workspace: [[f64; 2]; N],
    settings: &ProofSettings,
) -> Result<Tally<N>, ProofError> {
    let parts = partition(workspace);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(PARTS));
    let worker = || -> Result<Vec<(usize, Tally<N>)>, ProofError> {
        let mut prover = make()?;
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(part) = parts.get(i) else {
                return Ok(done);
            };
            // Equal shares of the budget, the remainder to the first parts.
            let budget = settings.max_boxes / PARTS + usize::from(i < settings.max_boxes % PARTS);
            done.push((
                i,
                prove_part(&mut prover, *part, workspace, budget, settings),
            ));
        }
    };
    let mut tallies: Vec<(usize, Tally<N>)> = Vec::with_capacity(PARTS);
    std::thread::scope(|s| -> Result<(), ProofError> {
        let handles: Vec<_> = (0..threads).map(|_| s.spawn(worker)).collect();
        for h in handles {
            let done = h
                .join()
                .map_err(|_| ProofError::Invalid("a prover thread stopped".into()))??;
            tallies.extend(done);
        }
        Ok(())
    })?;
    tallies.sort_by_key(|(i, _)| *i);
    let mut all = Tally::new();
    for (_, t) in tallies {
        all.boxes += t.boxes;
        all.proved_volume += t.proved_volume;
        all.failing += t.failing;
        all.unproved += t.unproved;
        all.exhausted |= t.exhausted;
        for f in t.found {
            keep_worst(&mut all.found, f);
        }
        for w in t.weak {
            keep_worst(&mut all.weak, w);
        }
    }
    Ok(all)
}

/// The workspace cut into [`PARTS`] boxes by halving, [`PARTS`]`.ilog2()` times, every
/// box's longest side in metres.
fn partition<const N: usize>(ws: [[f64; 2]; N]) -> Vec<[[f64; 2]; N]> {
    let mut parts = vec![ws];
    while parts.len() < PARTS {
        parts = parts
            .into_iter()
            .flat_map(|b| {
                let axis = split_axis(&b, &[1.0; N], 0.0).unwrap_or(0);
                let [lo, hi] = b[axis];
                let mid = 0.5 * lo + 0.5 * hi;
                let (mut left, mut right) = (b, b);
                left[axis] = [lo, mid];
                right[axis] = [mid, hi];
                [left, right]
            })
            .collect();
    }
    parts
}

/// Branch and bound over one part of the workspace `ws`, largest boxes first, within
/// `budget` boxes.
fn prove_part<const N: usize>(
    prover: &mut impl BoxProver<N>,
    part: [[f64; 2]; N],
    ws: [[f64; 2]; N],
    budget: usize,
    settings: &ProofSettings,
) -> Tally<N> {
    let conditions = prover.conditions();
    let all = if conditions == 64 {
        u64::MAX
    } else {
        (1u64 << conditions) - 1
    };
    let extent = ws.map(|[lo, hi]| hi - lo);
    // Largest boxes first (then in order of creation): the budget is spread over the whole
    // part, so counterexamples anywhere are found before it runs out. Or the newest first
    // ([`ProofSettings::depth_first`]).
    let mut queue = BinaryHeap::with_capacity(budget.min(1 << 14));
    let mut created = 0u64;
    let depth_first = settings.depth_first;
    queue.push(Queued {
        depth: 0,
        seq: 0,
        depth_first,
        p: Pending { b: part, mask: all },
    });
    let mut t = Tally::new();
    while let Some(Queued { depth, p, .. }) = queue.pop() {
        if t.boxes >= budget {
            t.unproved += 1 + queue.len();
            t.exhausted = true;
            break;
        }
        t.boxes += 1;
        let b: [Interval; N] = p.b.map(|[lo, hi]| Interval::new(lo, hi));
        let centre = p.b.map(|[lo, hi]| 0.5 * lo + 0.5 * hi);
        let mask = p.mask & !prover.proved_on(&b, &centre, p.mask);
        let rel =
            std::array::from_fn(|a| (p.b[a][1] - p.b[a][0]) / extent[a].max(f64::MIN_POSITIVE));
        if mask == 0 {
            t.proved_volume += rel.iter().product::<f64>();
            continue;
        }
        let (bits, worst) = prover.check_at(&centre, mask);
        if bits != 0 {
            t.failing += 1;
            keep_worst(&mut t.found, (worst, centre, bits));
            continue;
        }
        let Some(axis) = split_axis(&p.b, &rel, settings.min_width) else {
            t.unproved += 1;
            keep_worst(&mut t.weak, (worst, centre, 0));
            continue;
        };
        let [lo, hi] = p.b[axis];
        let mid = 0.5 * lo + 0.5 * hi;
        let (mut left, mut right) = (p, p);
        left.b[axis] = [lo, mid];
        right.b[axis] = [mid, hi];
        left.mask = mask;
        right.mask = mask;
        for half in [left, right] {
            created += 1;
            queue.push(Queued {
                depth: depth + 1,
                seq: created,
                depth_first,
                p: half,
            });
        }
    }
    t
}

/// The side to halve: the longest in metres among those still wider than `min_width` of
/// the workspace's (`rel`); `None` when none is. (Metres, not shares of the workspace: the
/// memberships' widths and the arc's curvature, which the enclosures must resolve, are
/// lengths.)
fn split_axis<const N: usize>(b: &[[f64; 2]; N], rel: &[f64; N], min_width: f64) -> Option<usize> {
    (0..N).filter(|&k| rel[k] > min_width).max_by(|&i, &k| {
        (b[i][1] - b[i][0])
            .total_cmp(&(b[k][1] - b[k][0]))
            .then(k.cmp(&i))
    })
}

/// A box in the queue: fewer splits (a larger box) first, then the older.
#[derive(Debug, Clone, Copy)]
struct Queued<const N: usize> {
    depth: u32,
    seq: u64,
    /// The newest first (the same in every box of a queue).
    depth_first: bool,
    p: Pending<N>,
}

impl<const N: usize> PartialEq for Queued<N> {
    fn eq(&self, other: &Self) -> bool {
        (self.depth, self.seq) == (other.depth, other.seq)
    }
}

impl<const N: usize> Eq for Queued<N> {}

impl<const N: usize> PartialOrd for Queued<N> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl<const N: usize> Ord for Queued<N> {
    /// `BinaryHeap` pops the greatest: the smallest depth, then the smallest sequence
    /// number; depth first, the largest sequence number.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        if self.depth_first {
            self.seq.cmp(&other.seq)
        } else {
            (other.depth, other.seq).cmp(&(self.depth, self.seq))
        }
    }
}

/// Keeps the `MAX_COUNTEREXAMPLES` smallest margins, smallest first.
pub(super) fn keep_worst<const N: usize>(
    found: &mut Vec<(f64, [f64; N], u64)>,
    item: (f64, [f64; N], u64),
) {
    let at = found.partition_point(|f| f.0 <= item.0);
    if at < MAX_COUNTEREXAMPLES {
        found.insert(at, item);
        found.truncate(MAX_COUNTEREXAMPLES);
    }
}

impl<const N: usize> Tally<N> {
    fn new() -> Self {
        Tally {
            boxes: 0,
            proved_volume: 0.0,
            failing: 0,
            unproved: 0,
            exhausted: false,
            found: Vec::new(),
            weak: Vec::new(),
        }
    }
}
