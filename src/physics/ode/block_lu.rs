//! The linear algebra of the implicit methods: the block structure a system declares for
//! its Jacobian ([`Structure`]: blocks of states coupled only to the border, the states in no
//! block; the rollers, coupled to one another only through screw, nut and cage), the
//! block-bordered layout of a Jacobian or iteration matrix ([`Arrow`]), its LU ([`BlockLu`]:
//! each block's dense LU with partial pivoting, then the Schur complement of the border),
//! O(blocks x block^2 x border) instead of O(n^3), and a solve O(n x (block + border)) instead
//! of O(n^2); and how a finite-difference column is stored in that layout.

use super::OdeSystem;
use serde::{Deserialize, Serialize};

/// Longest block of a block structure (longer: dense).
const MAX_BLOCK: usize = 64;

/// Dense LU with partial pivoting of the n x n block at `a` (row stride `lda`), in place.
pub(super) fn lu_factor(a: &mut [f64], lda: usize, n: usize, piv: &mut [usize]) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * lda + k].abs();
        for i in k + 1..n {
            let v = a[i * lda + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best.is_finite() && best > 0.0) {
            return false;
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * lda + j, p * lda + j);
            }
        }
        let d = a[k * lda + k];
        for i in k + 1..n {
            let f = a[i * lda + k] / d;
            a[i * lda + k] = f;
            if f != 0.0 {
                for j in k + 1..n {
                    a[i * lda + j] -= f * a[k * lda + j];
                }
            }
        }
    }
    true
}

/// Solves with the LU of [`lu_factor`] in place (b of length n, stride 1).
#[allow(clippy::needless_range_loop)] // pivots and rows indexed together
pub(super) fn lu_solve(a: &[f64], lda: usize, n: usize, piv: &[usize], b: &mut [f64]) {
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        let row = &a[i * lda..i * lda + i];
        for (aij, bj) in row.iter().zip(&b[..i]) {
            s -= aij * bj;
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        let row = &a[i * lda + i + 1..i * lda + n];
        for (aij, bj) in row.iter().zip(&b[i + 1..n]) {
            s -= aij * bj;
        }
        b[i] = s / a[i * lda + i];
    }
}

/// The block structure of a system's Jacobian: blocks (first state, length), each coupled
/// only to itself and the border; the border, every state in no block, in increasing order.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Structure {
    pub blocks: Vec<(usize, usize)>,
    pub border: Vec<usize>,
    /// Block of each state (usize::MAX: border), and its index within the block or border.
    pub owner: Vec<(usize, usize)>,
}

impl Structure {
    /// The structure `sys` declares (checked for overlap and range; a bad declaration gives
    /// the dense structure).
    pub fn of<S: OdeSystem>(sys: &S) -> Structure {
        let n = sys.dim();
        let mut owner = vec![(usize::MAX, 0); n];
        let mut blocks = Vec::new();
        let mut ok = true;
        let mut k = 0;
        while let Some((start, len)) = sys.block(k) {
            if len == 0
                || len > MAX_BLOCK
                || start + len > n
                || owner[start..start + len].iter().any(|o| o.0 != usize::MAX)
            {
                ok = false;
                break;
            }
            for (i, o) in owner[start..start + len].iter_mut().enumerate() {
                *o = (blocks.len(), i);
            }
            blocks.push((start, len));
            k += 1;
        }
        if !ok {
            return Structure::dense(n);
        }
        let mut border = Vec::new();
        for (i, o) in owner.iter_mut().enumerate() {
            if o.0 == usize::MAX {
                *o = (usize::MAX, border.len());
                border.push(i);
            }
        }
        Structure {
            blocks,
            border,
            owner,
        }
    }

    /// One border holding every state.
    pub fn dense(n: usize) -> Structure {
        Structure {
            blocks: Vec::new(),
            border: (0..n).collect(),
            owner: (0..n).map(|i| (usize::MAX, i)).collect(),
        }
    }

    pub(super) fn dim(&self) -> usize {
        self.owner.len()
    }

    /// Values stored for a Jacobian of this structure: per block its rows over the block's
    /// and the border's columns, the border's rows over every column.
    pub(super) fn stored(&self) -> usize {
        let s = self.border.len();
        self.blocks.iter().map(|b| b.1 * (b.1 + s)).sum::<usize>() + s * self.dim()
    }
}

/// A Jacobian (or an iteration matrix I - c J) in the block-bordered layout of a
/// [`Structure`]: for each block its rows [A_k | B_k] (block columns, then border columns),
/// then the border's rows over all columns in state order [C | D].
/// Saved: the values only; the layout follows from the structure at the next step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Arrow {
    pub values: Vec<f64>,
    /// Offset of each block's rows in `values`.
    #[serde(skip)]
    pub(super) offsets: Vec<usize>,
    /// Offset of the border's rows.
    #[serde(skip)]
    pub(super) border_offset: usize,
}

impl Arrow {
    pub(super) fn new(st: &Structure) -> Arrow {
        let s = st.border.len();
        let mut offsets = Vec::with_capacity(st.blocks.len());
        let mut o = 0;
        for b in &st.blocks {
            offsets.push(o);
            o += b.1 * (b.1 + s);
        }
        Arrow {
            values: vec![0.0; st.stored()],
            offsets,
            border_offset: o,
        }
    }
}

/// The block-bordered LU of an [`Arrow`] iteration matrix, with its scratch.
#[derive(Clone, Debug, Default)]
pub(crate) struct BlockLu {
    /// Per block: LU of A_k in the first len x len of its rows (row stride len + s), W_k =
    /// A_k^-1 B_k in the last s columns.
    pub(super) m: Arrow,
    pub(super) piv: Vec<usize>,
    /// Schur complement S = D - sum C_k W_k, s x s, and its LU.
    pub(super) schur: Vec<f64>,
    pub(super) schur_piv: Vec<usize>,
    pub(super) border_rhs: Vec<f64>,
}

impl BlockLu {
    /// Factors I - c J; false if singular or not finite.
    pub(super) fn factor(&mut self, st: &Structure, jac: &Arrow, c: f64) -> bool {
        let s = st.border.len();
        let n = st.dim();
        if self.m.values.len() != jac.values.len() {
            self.m = Arrow::new(st);
            self.piv = vec![0; n];
            self.schur = vec![0.0; s * s];
            self.schur_piv = vec![0; s];
            self.border_rhs = vec![0.0; s];
        }
        for (m, j) in self.m.values.iter_mut().zip(&jac.values) {
            *m = -c * j;
        }
        for (k, &(start, len)) in st.blocks.iter().enumerate() {
            let o = self.m.offsets[k];
            let lda = len + s;
            for i in 0..len {
                self.m.values[o + i * lda + i] += 1.0;
            }
            let rows = &mut self.m.values[o..o + len * lda];
            if !lu_factor(rows, lda, len, &mut self.piv[start..start + len]) {
                return false;
            }
            // W_k = A_k^-1 B_k, column by column (in place in the B_k columns).
            for col in 0..s {
                // Gather, solve, scatter (blocks are at most MAX_BLOCK long).
                let mut buf = [0.0f64; MAX_BLOCK];
                for i in 0..len {
                    buf[i] = rows[i * lda + len + col];
                }
                lu_solve(
                    rows,
                    lda,
                    len,
                    &self.piv[start..start + len],
                    &mut buf[..len],
                );
                for i in 0..len {
                    rows[i * lda + len + col] = buf[i];
                }
            }
        }
        // Schur complement of the border: D - sum_k C_k W_k (rows of the border, I - c J).
        let bo = self.m.border_offset;
        for (r, &gi) in st.border.iter().enumerate() {
            for (q, &gj) in st.border.iter().enumerate() {
                let mut v = self.m.values[bo + r * n + gj];
                if gi == gj {
                    v += 1.0;
                }
                self.schur[r * s + q] = v;
            }
        }
        for (k, &(start, len)) in st.blocks.iter().enumerate() {
            let o = self.m.offsets[k];
            let lda = len + s;
            for r in 0..s {
                let crow = &self.m.values[bo + r * n + start..bo + r * n + start + len];
                for (i, &cri) in crow.iter().enumerate() {
                    if cri == 0.0 {
                        continue;
                    }
                    let wrow = &self.m.values[o + i * lda + len..o + i * lda + len + s];
                    for (sq, w) in self.schur[r * s..(r + 1) * s].iter_mut().zip(wrow) {
                        *sq -= cri * w;
                    }
                }
            }
        }
        s == 0 || lu_factor(&mut self.schur, s, s, &mut self.schur_piv)
    }

    /// Solves (I - c J) x = b in place.
    pub(super) fn solve(&mut self, st: &Structure, b: &mut [f64]) {
        let s = st.border.len();
        let n = st.dim();
        let bo = self.m.border_offset;
        for (k, &(start, len)) in st.blocks.iter().enumerate() {
            let o = self.m.offsets[k];
            let lda = len + s;
            let rows = &self.m.values[o..o + len * lda];
            lu_solve(
                rows,
                lda,
                len,
                &self.piv[start..start + len],
                &mut b[start..start + len],
            );
        }
        for (r, &gi) in st.border.iter().enumerate() {
            let mut v = b[gi];
            for &(start, len) in &st.blocks {
                let crow = &self.m.values[bo + r * n + start..bo + r * n + start + len];
                for (c, x) in crow.iter().zip(&b[start..start + len]) {
                    v -= c * x;
                }
            }
            self.border_rhs[r] = v;
        }
        if s > 0 {
            lu_solve(&self.schur, s, s, &self.schur_piv, &mut self.border_rhs);
        }
        for (r, &gi) in st.border.iter().enumerate() {
            b[gi] = self.border_rhs[r];
        }
        for (k, &(start, len)) in st.blocks.iter().enumerate() {
            let o = self.m.offsets[k];
            let lda = len + s;
            for i in 0..len {
                let wrow = &self.m.values[o + i * lda + len..o + i * lda + len + s];
                let mut v = b[start + i];
                for (w, x) in wrow.iter().zip(&self.border_rhs) {
                    v -= w * x;
                }
                b[start + i] = v;
            }
        }
    }
}

/// Stores column j of a finite-difference Jacobian, (f - base) / dh, in the block layout: a
/// border column's block rows in B, a block column's own rows in A (its other blocks' rows
/// must be zero: true if they are not, the blocks are coupled), the border's rows in C | D.
pub(super) fn store_column(
    st: &Structure,
    jac: &mut Arrow,
    f: &[f64],
    base: &[f64],
    j: usize,
    dh: f64,
) -> bool {
    let s = st.border.len();
    let n = st.dim();
    let (bj, lj) = st.owner[j];
    let mut coupled = false;
    for (k, &(start, len)) in st.blocks.iter().enumerate() {
        let o = jac.offsets[k];
        let lda = len + s;
        for i in 0..len {
            let d = (f[start + i] - base[start + i]) / dh;
            if bj == usize::MAX {
                jac.values[o + i * lda + len + lj] = d;
            } else if bj == k {
                jac.values[o + i * lda + lj] = d;
            } else if d != 0.0 {
                coupled = true;
            }
        }
    }
    let bo = jac.border_offset;
    for (r, &gi) in st.border.iter().enumerate() {
        jac.values[bo + r * n + j] = (f[gi] - base[gi]) / dh;
    }
    coupled
}
