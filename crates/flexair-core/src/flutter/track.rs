//! Mode tracking between consecutive sweep points by eigenvector correlation.
//!
//! Eigenvectors are normalised to unit length; the modal assurance criterion of two of them is
//! MAC(a, b) = |a^H b|^2 (1 for the same shape, 0 for orthogonal shapes). The cost of
//! continuing track t (eigenvalue l_t, vector a_t at the previous point) with eigenvalue l_j
//! (vector b_j) of the new point is
//!
//! c(t, j) = (1 - MAC(a_t, b_j)) + 0.5 min(1, |l_t - l_j| / max(|l_t|, |l_j|, floor))
//!
//! so the shape decides and the eigenvalue distance separates a root from its complex conjugate
//! (whose eigenvector is the conjugate, often with a high MAC) and near-identical shapes. Each
//! track is compared with its `CANDIDATES` nearest new eigenvalues (relative distance); the
//! candidate pairs are assigned greedily in order of increasing cost (pairs costing more than
//! 0.6 are not taken greedily), and whatever is left (conflicts, ambiguous shapes) is assigned
//! optimally by the Hungarian method on the cost matrix of the leftover tracks and eigenvalues,
//! where pairs outside a track's candidates are costed as if their MAC were 0. The leftovers
//! are first split into independent groups by nearest-eigenvalue links (`leftover_groups`), so
//! a cluster of hundreds of nearly coincident lag roots costs a few small assignments.

/// A complex number (re, im).
pub type C = (f64, f64);

/// Number of nearest eigenvalues each track is compared with before the leftover assignment.
pub const CANDIDATES: usize = 10;

/// Unit-length copy of a complex vector.
pub fn normalized(v: &[C]) -> Vec<C> {
    let mut v = v.to_vec();
    normalize(&mut v);
    v
}

/// Scale a complex vector to unit length (a zero vector stays zero).
pub fn normalize(v: &mut [C]) {
    let n = v.iter().map(|(a, b)| a * a + b * b).sum::<f64>().sqrt();
    if n > 0.0 {
        for c in v {
            *c = (c.0 / n, c.1 / n);
        }
    }
}

/// MAC of two unit vectors (the plain sum; the sweep's tracking uses [`Shapes`]).
pub fn mac(a: &[C], b: &[C]) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        // conj(x) * y
        re += x.0 * y.0 + x.1 * y.1;
        im += x.0 * y.1 - x.1 * y.0;
    }
    re * re + im * im
}

/// Unit eigenvectors stored for the MAC: row j holds vector j as (re, im) pairs and, beside it,
/// the same vector times i, (-im, re). With a and b flattened so, Re(a^H b) = a . b and
/// Im(a^H b) = (i a) . b, so one MAC is two real dot products over contiguous memory
/// ([`flexair_aero::kernel::dot_pair`], vectorised at run time), several times faster than the
/// complex sum over pairs.
#[derive(Debug, Clone, Default)]
pub struct Shapes {
    len: usize,
    flat: Vec<f64>,
    turned: Vec<f64>,
}

impl Shapes {
    /// From vectors of equal length `vecs[0].len()`.
    pub fn new(vecs: &[Vec<C>]) -> Self {
        let len = vecs.first().map_or(0, |v| v.len());
        let mut flat = vec![0.0; 2 * len * vecs.len()];
        let mut turned = vec![0.0; 2 * len * vecs.len()];
        for ((v, f), t) in vecs
            .iter()
            .zip(flat.chunks_exact_mut(2 * len.max(1)))
            .zip(turned.chunks_exact_mut(2 * len.max(1)))
        {
            assert_eq!(v.len(), len, "Shapes::new: vectors of different lengths");
            for ((&(re, im), f), t) in v
                .iter()
                .zip(f.chunks_exact_mut(2))
                .zip(t.chunks_exact_mut(2))
            {
                f[0] = re;
                f[1] = im;
                t[0] = -im;
                t[1] = re;
            }
        }
        Self { len, flat, turned }
    }
    /// Number of vectors.
    pub fn count(&self) -> usize {
        self.flat.len().checked_div(2 * self.len).unwrap_or(0)
    }
    /// Vector `j` as (re, im) pairs.
    pub fn vector(&self, j: usize) -> Vec<C> {
        self.row(&self.flat, j)
            .chunks_exact(2)
            .map(|c| (c[0], c[1]))
            .collect()
    }
    fn row<'a>(&self, data: &'a [f64], j: usize) -> &'a [f64] {
        &data[2 * self.len * j..2 * self.len * (j + 1)]
    }
    /// MAC of vector `j` of `self` with vector `k` of `other` (unit vectors).
    #[inline]
    pub fn mac(&self, j: usize, other: &Shapes, k: usize) -> f64 {
        let b = other.row(&other.flat, k);
        let (re, im) =
            flexair_aero::kernel::dot_pair(self.row(&self.flat, j), self.row(&self.turned, j), b);
        re * re + im * im
    }
}

// Moduli by sqrt(re^2 + im^2) rather than hypot (several times slower, and the sweep computes
// n^2 distances per point); eigenvalues of a state matrix are far from overflow.
#[inline]
fn abs(a: C) -> f64 {
    (a.0 * a.0 + a.1 * a.1).sqrt()
}

/// Relative eigenvalue distance with a floor on the scale.
#[inline]
pub fn distance(a: C, b: C, floor: f64) -> f64 {
    let d = abs((a.0 - b.0, a.1 - b.1));
    d / abs(a).max(abs(b)).max(floor)
}

/// Cost of continuing (a, la) with (b, lb).
#[inline]
pub fn cost(a: &[C], la: C, b: &[C], lb: C, floor: f64) -> f64 {
    cost_with(mac(a, b), la, lb, floor)
}

/// Cost of continuing la with lb when their vectors have the MAC `mac`.
#[inline]
pub fn cost_with(mac: f64, la: C, lb: C, floor: f64) -> f64 {
    (1.0 - mac).max(0.0) + 0.5 * distance(la, lb, floor).min(1.0)
}

/// Scale floor for relative distances: 1e-6 of the spectral radius (at least 1e-9).
pub fn floor_of(vals: &[C]) -> f64 {
    (vals.iter().map(|&v| abs(v)).fold(0.0, f64::max) * 1e-6).max(1e-9)
}

/// Assignment of previous tracks (values `pv`, unit vectors `pvec`) to new eigenvalues
/// (`nv`, unit vectors `nvec`): `perm[t]` is the index of the new eigenvalue continuing track t.
pub fn assign(pv: &[C], pvec: &[Vec<C>], nv: &[C], nvec: &[Vec<C>]) -> Vec<usize> {
    let rows: Vec<usize> = (0..pv.len()).collect();
    assign_shapes(pv, &Shapes::new(pvec), &rows, nv, &Shapes::new(nvec))
}

/// [`assign`] with the vectors as [`Shapes`]: track t has vector `prow[t]` of `pshapes`, new
/// eigenvalue j vector j of `nshapes`.
pub fn assign_shapes(
    pv: &[C],
    pshapes: &Shapes,
    prow: &[usize],
    nv: &[C],
    nshapes: &Shapes,
) -> Vec<usize> {
    let n = pv.len();
    assert!(
        nv.len() == n && prow.len() == n && nshapes.count() == n,
        "assign_shapes: {n} tracks, {} eigenvalues, {} rows, {} vectors",
        nv.len(),
        prow.len(),
        nshapes.count()
    );
    let floor = floor_of(pv).max(floor_of(nv));
    let k = CANDIDATES.min(n);
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * k);
    let mut dist: Vec<(f64, usize)> = Vec::with_capacity(n);
    // Candidates by the squared relative distance (same order as `distance`, no square roots
    // in the n^2 loop).
    let pabs: Vec<f64> = pv.iter().map(|&v| abs(v)).collect();
    let nabs: Vec<f64> = nv.iter().map(|&v| abs(v)).collect();
    // Tracks in the order of their eigenvalues (imaginary, then real part): neighbours share
    // most candidates, whose vectors then stay in cache (the products read about 10 n vectors
    // of n entries, more than the cache holds at hundreds of states). The pairs are sorted
    // below with ties broken by index, so the order does not change the result.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        pv[a]
            .1
            .total_cmp(&pv[b].1)
            .then(pv[a].0.total_cmp(&pv[b].0))
    });
    for &t in &order {
        dist.clear();
        dist.extend((0..n).map(|j| {
            let (dr, di) = (pv[t].0 - nv[j].0, pv[t].1 - nv[j].1);
            let s = pabs[t].max(nabs[j]).max(floor);
            ((dr * dr + di * di) / (s * s), j)
        }));
        if k < n {
            dist.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
        }
        for &(_, j) in &dist[..k] {
            let mac = pshapes.mac(prow[t], nshapes, j);
            pairs.push((cost_with(mac, pv[t], nv[j], floor), t, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut perm = vec![usize::MAX; n];
    let mut taken = vec![false; n];
    for &(c, t, j) in &pairs {
        // A pair that is poor in absolute terms is left to the optimal assignment.
        if c > 0.6 {
            break;
        }
        if perm[t] == usize::MAX && !taken[j] {
            perm[t] = j;
            taken[j] = true;
        }
    }
    let lt: Vec<usize> = (0..n).filter(|&t| perm[t] == usize::MAX).collect();
    if lt.is_empty() {
        return perm;
    }
    let lj: Vec<usize> = (0..n).filter(|&j| !taken[j]).collect();
    let m = lt.len();
    // Pairs outside each track's candidate list are costed with MAC = 0 (the upper bound
    // 1 + 0.5 min(1, d)): only the candidates' shapes are compared, which keeps this step
    // O(m^2) in the eigenvalue distances instead of O(m^2 n) in eigenvector products (a
    // model with hundreds of nearly coincident lag roots leaves most tracks here).
    let mut cand = std::collections::HashMap::new();
    for &(c, t, j) in &pairs {
        cand.entry((t, j)).or_insert(c);
    }
    let cost_of = |t: usize, j: usize| {
        cand.get(&(t, j))
            .copied()
            .unwrap_or_else(|| 1.0 + 0.5 * distance(pv[t], nv[j], floor).min(1.0))
    };
    for (ts, js) in leftover_groups(&lt, &lj, pv, nv, floor) {
        let k = ts.len();
        let c: Vec<f64> = ts
            .iter()
            .flat_map(|&t| js.iter().map(move |&j| (t, j)))
            .map(|(t, j)| cost_of(t, j))
            .collect();
        let h = hungarian(&c, k);
        for (a, &t) in ts.iter().enumerate() {
            perm[t] = js[h[a]];
        }
    }
    debug_assert!(m == 0 || perm.iter().all(|&j| j < n));
    perm
}

/// Independent groups of the leftover tracks `lt` (previous values `pv`) and eigenvalues `lj`
/// (new values `nv`) for the optimal assignment: each track is linked with its nearest
/// leftover eigenvalue and each eigenvalue with its nearest leftover track (relative
/// distance); connected groups with as many tracks as eigenvalues are assigned on their own,
/// the unbalanced ones together. Coincident clusters (hundreds of lag roots) so fall apart into
/// small groups, and the assignment costs about sum k^3 over the groups instead of m^3.
fn leftover_groups(
    lt: &[usize],
    lj: &[usize],
    pv: &[C],
    nv: &[C],
    floor: f64,
) -> Vec<(Vec<usize>, Vec<usize>)> {
    let m = lt.len();
    let mut parent: Vec<usize> = (0..2 * m).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let union = |p: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (root(p, a), root(p, b));
        if ra != rb {
            p[ra] = rb;
        }
    };
    let nearest = |x: C, ys: &mut dyn Iterator<Item = C>| {
        ys.enumerate()
            .map(|(k, y)| (distance(x, y, floor), k))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(0, |(_, k)| k)
    };
    for (a, &t) in lt.iter().enumerate() {
        let b = nearest(pv[t], &mut lj.iter().map(|&j| nv[j]));
        union(&mut parent, a, m + b);
    }
    for (b, &j) in lj.iter().enumerate() {
        let a = nearest(nv[j], &mut lt.iter().map(|&t| pv[t]));
        union(&mut parent, m + b, a);
    }
    let mut groups: std::collections::BTreeMap<usize, (Vec<usize>, Vec<usize>)> =
        std::collections::BTreeMap::new();
    for (a, &t) in lt.iter().enumerate() {
        let r = root(&mut parent, a);
        groups.entry(r).or_default().0.push(t);
    }
    for (b, &j) in lj.iter().enumerate() {
        let r = root(&mut parent, m + b);
        groups.entry(r).or_default().1.push(j);
    }
    let mut out = Vec::new();
    let mut rest = (Vec::new(), Vec::new());
    for (_, (ts, js)) in groups {
        if ts.len() == js.len() {
            out.push((ts, js));
        } else {
            rest.0.extend(ts);
            rest.1.extend(js);
        }
    }
    if !rest.0.is_empty() {
        out.push(rest);
    }
    out
}

/// Index of the eigenvalue of (`nv`, `nvec`) that best continues (a, la).
pub fn best_match(a: &[C], la: C, nv: &[C], nvec: &[Vec<C>]) -> usize {
    let floor = floor_of(nv);
    (0..nv.len())
        .min_by(|&i, &j| {
            cost(a, la, &nvec[i], nv[i], floor).total_cmp(&cost(a, la, &nvec[j], nv[j], floor))
        })
        .unwrap_or(0)
}

/// Optimal assignment (minimum total cost) of a square row-major cost matrix: `result[row]` is
/// the column. The O(m^3) shortest-augmenting-path form of the Hungarian method (Kuhn-Munkres
/// with potentials). The columns not yet in the current path tree are kept in a list in index
/// order, so each scan visits only those (ties go to the lowest column index, as in a scan of
/// all columns).
pub fn hungarian(c: &[f64], m: usize) -> Vec<usize> {
    if m == 0 {
        return Vec::new();
    }
    let inf = f64::INFINITY;
    // 1-based arrays as in the classical formulation; p[j] = row matched to column j.
    let mut u = vec![0.0; m + 1];
    let mut v = vec![0.0; m + 1];
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    let mut minv = vec![inf; m + 1];
    let mut free: Vec<usize> = Vec::with_capacity(m);
    let mut tree: Vec<usize> = Vec::with_capacity(m + 1);
    for i in 1..=m {
        p[0] = i;
        let mut j0 = 0usize;
        minv.fill(inf);
        free.clear();
        free.extend(1..=m);
        tree.clear();
        tree.push(0);
        loop {
            let i0 = p[j0];
            let row = &c[(i0 - 1) * m..i0 * m];
            let ui0 = u[i0];
            let mut delta = inf;
            let mut best = usize::MAX;
            for (k, &j) in free.iter().enumerate() {
                let cur = row[j - 1] - ui0 - v[j];
                if cur < minv[j] {
                    minv[j] = cur;
                    way[j] = j0;
                }
                if minv[j] < delta {
                    delta = minv[j];
                    best = k;
                }
            }
            if best == usize::MAX {
                // Non-finite costs: fall back to the first free column.
                best = 0;
                delta = 0.0;
            }
            for &j in &tree {
                u[p[j]] += delta;
                v[j] -= delta;
            }
            for &j in &free {
                minv[j] -= delta;
            }
            j0 = free.remove(best);
            tree.push(j0);
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut res = vec![0usize; m];
    for j in 1..=m {
        if p[j] > 0 {
            res[p[j] - 1] = j - 1;
        }
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hungarian_finds_the_optimum() {
        // Greedy would take (0,0) = 1 and then (1,1) = 10: total 11; optimum 2 + 3 = 5.
        let c = [1.0, 2.0, 3.0, 10.0];
        assert_eq!(hungarian(&c, 2), vec![1, 0]);
        let c = [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0];
        let r = hungarian(&c, 3);
        let total: f64 = r.iter().enumerate().map(|(i, &j)| c[i * 3 + j]).sum();
        assert_eq!(total, 5.0);
    }

    #[test]
    fn hungarian_equals_brute_force() {
        fn best(c: &[f64], m: usize, row: usize, used: &mut Vec<bool>) -> f64 {
            if row == m {
                return 0.0;
            }
            let mut b = f64::INFINITY;
            for j in 0..m {
                if !used[j] {
                    used[j] = true;
                    b = b.min(c[row * m + j] + best(c, m, row + 1, used));
                    used[j] = false;
                }
            }
            b
        }
        let mut state = 12345u64;
        for m in 1..=6 {
            for _ in 0..20 {
                let c: Vec<f64> = (0..m * m)
                    .map(|_| {
                        state = state
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        (state >> 40) as f64 / (1u64 << 24) as f64
                    })
                    .collect();
                let h = hungarian(&c, m);
                let mut seen = vec![false; m];
                for &j in &h {
                    assert!(!seen[j], "not a permutation: {h:?}");
                    seen[j] = true;
                }
                let total: f64 = h.iter().enumerate().map(|(i, &j)| c[i * m + j]).sum();
                let want = best(&c, m, 0, &mut vec![false; m]);
                assert!(
                    (total - want).abs() < 1e-12,
                    "m {m}: {total} vs optimum {want}"
                );
            }
        }
    }

    #[test]
    fn shapes_mac_equals_the_plain_sum() {
        for n in 0..11 {
            let a: Vec<C> = (0..n)
                .map(|i| (0.3 * i as f64 - 1.0, 0.7 - 0.2 * i as f64))
                .collect();
            let b: Vec<C> = (0..n)
                .map(|i| (1.0 / (i as f64 + 1.0), (i as f64).sin()))
                .collect();
            let (mut re, mut im) = (0.0, 0.0);
            for (x, y) in a.iter().zip(&b) {
                re += x.0 * y.0 + x.1 * y.1;
                im += x.0 * y.1 - x.1 * y.0;
            }
            let want = re * re + im * im;
            let (sa, sb) = (
                Shapes::new(std::slice::from_ref(&a)),
                Shapes::new(std::slice::from_ref(&b)),
            );
            assert!(
                (mac(&a, &b) - want).abs() <= 1e-12 * want.max(1.0),
                "n = {n}"
            );
            assert!(
                (sa.mac(0, &sb, 0) - want).abs() <= 1e-12 * want.max(1.0),
                "n = {n}"
            );
        }
    }

    #[test]
    fn shapes_give_the_mac_and_the_vectors_back() {
        let vecs: Vec<Vec<C>> = (0..5)
            .map(|k| {
                let v: Vec<C> = (0..13)
                    .map(|i| {
                        (
                            (0.3 * (i * k) as f64).sin(),
                            (0.7 * i as f64 + k as f64).cos(),
                        )
                    })
                    .collect();
                normalized(&v)
            })
            .collect();
        let s = Shapes::new(&vecs);
        assert_eq!(s.count(), 5);
        for j in 0..5 {
            assert_eq!(s.vector(j), vecs[j]);
            for k in 0..5 {
                let want = mac(&vecs[j], &vecs[k]);
                assert!((s.mac(j, &s, k) - want).abs() <= 1e-14, "{j} {k}");
            }
        }
        assert_eq!(Shapes::new(&[]).count(), 0);
    }

    #[test]
    fn swapped_shapes_are_followed() {
        let a = vec![(1.0, 0.0), (0.0, 0.0)];
        let b = vec![(0.0, 0.0), (1.0, 0.0)];
        // Eigenvalues nearly coincide (crossing), shapes decide.
        let pv = [(-0.1, 10.0), (-0.1, 10.01)];
        let nv = [(-0.1, 10.02), (-0.1, 10.0)];
        let perm = assign(&pv, &[a.clone(), b.clone()], &nv, &[a, b]);
        assert_eq!(perm, vec![0, 1]);
    }
}
