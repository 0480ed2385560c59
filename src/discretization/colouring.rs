//! The column colouring of the sparse Jacobian, and the coloured assembly of the Jacobian
//! by dual-number directional derivatives.
//!
//! Every assembly of the Jacobian costs one full evaluation of the right-hand side in dual
//! numbers per colour: the columns of one colour are seeded together, and as no row has
//! non-zeros in two columns of a colour, each row of the JVP is the one entry of the one
//! column of that colour in the row. The fewer colours, the cheaper every Jacobian of the
//! time march, of the Newton finish and of the stability analysis. No colouring can use
//! fewer colours than the most non-zeros of a row (22 on the stencil of this model).
//!
//! The colouring is DSATUR (Brelaz 1979) on the column graph (columns adjacent when a row
//! has non-zeros in both): it colours next the uncoloured column with the most distinct
//! colours among its coloured neighbours (its saturation), ties broken by its number of
//! neighbours (its degree), then by the lowest index, and gives it the smallest colour none
//! of its neighbours has. On the stencil's pattern this needs 30 colours on the 10 x 36
//! grid, 32 on 40 x 144 and 33 on 128 x 256, where a greedy colouring in the natural order
//! of the unknowns (diffsol's `JacobianColoring`, used before) needs 35, 37 and 37: 14%
//! fewer JVPs per Jacobian on the paper's grid. It is deterministic: it depends on the
//! pattern alone, not on a hash order.
//!
//! It runs once per system (and per Newton try), so its cost must stay small beside the
//! system's other set-up at any grid size. Its work is that of the column graph: finding
//! each column's distinct neighbours walks every row of the column and every column of
//! those rows, about 360 steps per column for 68 neighbours on the stencil. The graph is
//! built once, in the order of the columns (cache-friendly), and stored with 32-bit indices
//! (35 MB on the 128 x 256 grid, while it is coloured): walking the rows again at every
//! colouring step, in the colouring's scattered order, made the colouring loop five times
//! slower. Each column keeps the colours of its neighbours as a bitset, and the next column
//! comes from buckets by (saturation, degree) (`Queue`). On the 128 x 256 grid (130,688
//! unknowns) the colouring takes 0.155 s on the 2-core machine it was written on (0.26 s
//! with the machine busy), about a third of it building the graph: less than one Jacobian
//! assembly there (0.24 s) and than the sparsity probe (0.41 s); diffsol's greedy colouring
//! took 1.03 s.
//!
//! [`ColouredJacobian`] holds the colouring of one compressed-column pattern together with,
//! per colour, the (value index, row) pairs that the colour's JVP fills, so that an
//! assembly is one JVP and one gather per colour straight into the matrix's values.

use crate::discretization::balances::Model;
use crate::discretization::jacobian::jvp;
use rayon::prelude::*;
use std::cell::{Cell, RefCell};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The compressed columns (`col_ptr`, `row_idx`) of an n x n pattern of (row, column)
/// pairs, the rows of a column in the order of the pairs (sorted when the pairs are sorted
/// by column, then row).
pub fn compress_columns(n: usize, pattern: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
    let mut col_ptr = vec![0usize; n + 1];
    for &(_, c) in pattern {
        col_ptr[c + 1] += 1;
    }
    for c in 0..n {
        col_ptr[c + 1] += col_ptr[c];
    }
    let mut next = col_ptr.clone();
    let mut row_idx = vec![0usize; pattern.len()];
    for &(r, c) in pattern {
        row_idx[next[c]] = r;
        next[c] += 1;
    }
    (col_ptr, row_idx)
}

/// The colour classes of the columns of an n x n pattern of (row, column) non-zeros, by
/// DSATUR (module doc): no two columns of a class have a non-zero in the same row, every
/// column is in exactly one class, and the columns of a class are in increasing order.
/// Repeated pairs are allowed.
pub fn dsatur(pattern: &[(usize, usize)], n: usize) -> Vec<Vec<usize>> {
    let (col_ptr, row_idx) = compress_columns(n, pattern);
    dsatur_columns(&col_ptr, &row_idx)
}

/// [`dsatur`] of the n x n pattern in compressed columns: the rows of column c are
/// `row_idx[col_ptr[c]..col_ptr[c + 1]]`, `col_ptr` of length n + 1.
pub fn dsatur_columns(col_ptr: &[usize], row_idx: &[usize]) -> Vec<Vec<usize>> {
    let graph = ColumnGraph::new(col_ptr, row_idx);
    let n = graph.len();
    let degree: Vec<u32> = (0..n).map(|v| graph.of(v).len() as u32).collect();
    let width = degree.iter().max().map_or(1, |&d| d as usize + 1);
    assert!(
        width < 1 << 16,
        "a column with {} neighbours: more than the queue's keys hold",
        width - 1
    );
    // the queue's key of each uncoloured column, saturation * width + degree; COLOURED after
    const COLOURED: u32 = u32::MAX;
    let mut key = degree.clone();
    let mut colour = vec![0u32; n];
    // the colours of each column's neighbours, `words` 64-bit words per column (one unless
    // a colouring needs more than 64 colours)
    let mut words = 1;
    let mut taken = vec![0u64; n];
    let mut queue = Queue::new(&degree, width);
    for _ in 0..n {
        let v = queue.pop(&key);
        key[v] = COLOURED;
        let bits = &taken[v * words..(v + 1) * words];
        let c = match bits.iter().position(|b| *b != u64::MAX) {
            Some(w) => 64 * w + bits[w].trailing_ones() as usize,
            None => 64 * words,
        };
        if c / 64 == words {
            // a colour beyond the bitsets: one more word for every column
            let wider = words + 1;
            let mut more = vec![0u64; n * wider];
            for (m, t) in more.chunks_mut(wider).zip(taken.chunks(words)) {
                m[..words].copy_from_slice(t);
            }
            (taken, words) = (more, wider);
        }
        colour[v] = c as u32;
        let (word, bit) = (c / 64, 1u64 << (c % 64));
        for &u in graph.of(v) {
            let u = u as usize;
            let b = &mut taken[u * words + word];
            if *b & bit == 0 {
                *b |= bit;
                if key[u] != COLOURED {
                    key[u] += width as u32;
                    queue.push(key[u], u);
                }
            }
        }
    }
    let ncolours = colour.iter().max().map_or(0, |&c| c as usize + 1);
    let mut classes = vec![Vec::new(); ncolours];
    for (v, &c) in colour.iter().enumerate() {
        classes[c as usize].push(v);
    }
    classes
}

/// The column graph of a pattern: the distinct other columns that share a row with each
/// column, `adj[ptr[v]..ptr[v + 1]]` (in no particular order).
struct ColumnGraph {
    ptr: Vec<usize>,
    adj: Vec<u32>,
}

impl ColumnGraph {
    fn new(col_ptr: &[usize], row_idx: &[usize]) -> Self {
        let n = col_ptr.len() - 1;
        assert!(
            u32::try_from(n).is_ok_and(|n| n < u32::MAX),
            "{n} columns: more than 32-bit indices hold"
        );
        assert!(
            row_idx.iter().all(|&r| r < n),
            "a row outside the {n} x {n} pattern"
        );
        // the rows in compressed form: the columns of row r are cols[row_ptr[r]..row_ptr[r + 1]]
        let mut row_ptr = vec![0usize; n + 1];
        for &r in row_idx {
            row_ptr[r + 1] += 1;
        }
        for r in 0..n {
            row_ptr[r + 1] += row_ptr[r];
        }
        let mut next = row_ptr.clone();
        let mut cols = vec![0u32; row_idx.len()];
        for c in 0..n {
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                cols[next[r]] = c as u32;
                next[r] += 1;
            }
        }
        // each column's neighbours, marked with the column's own index as they are found
        let mut seen = vec![u32::MAX; n];
        let mut ptr = Vec::with_capacity(n + 1);
        ptr.push(0);
        let mut adj = Vec::with_capacity(4 * row_idx.len());
        for v in 0..n {
            let mark = v as u32;
            seen[v] = mark;
            for &r in &row_idx[col_ptr[v]..col_ptr[v + 1]] {
                for &w in &cols[row_ptr[r]..row_ptr[r + 1]] {
                    if seen[w as usize] != mark {
                        seen[w as usize] = mark;
                        adj.push(w);
                    }
                }
            }
            ptr.push(adj.len());
        }
        Self { ptr, adj }
    }

    fn len(&self) -> usize {
        self.ptr.len() - 1
    }

    fn of(&self, v: usize) -> &[u32] {
        &self.adj[self.ptr[v]..self.ptr[v + 1]]
    }
}

/// DSATUR's choice of the next column: the uncoloured column of the highest key
/// (saturation * width + degree), the lowest of a key first.
///
/// The columns of saturation 0 keep their order (degree, then index) until their first
/// coloured neighbour, so they are taken from that order, sorted once. The others are in a
/// bucket per key, found from the highest key that may be non-empty; a column whose key
/// grows is pushed again into its new bucket, and the stale entry left in the old one is
/// dropped when that bucket is next searched. A bucket is searched by a scan for its lowest
/// column: on a stencil's pattern the top bucket holds a handful of columns of the
/// colouring front (8 entries scanned per column coloured on the 128 x 256 grid), where a
/// heap per bucket made the colouring loop 1.7 times slower; a bucket found with more than
/// `SCAN_LIMIT` columns becomes a heap, so that no pattern makes the scans quadratic.
struct Queue {
    /// The columns by degree, highest first, then by index.
    order: Vec<u32>,
    /// The first entry of `order` that may still have saturation 0.
    cursor: usize,
    /// The bucket of key k >= width is `buckets[k - width]`, grown as the keys come.
    buckets: Vec<Bucket>,
    /// The highest bucket that may hold a current entry.
    top: usize,
    width: u32,
}

enum Bucket {
    Scan(Vec<u32>),
    Heap(BinaryHeap<Reverse<u32>>),
}

impl Queue {
    const SCAN_LIMIT: usize = 64;

    /// The queue of all columns at saturation 0, with `degree` below `width`.
    fn new(degree: &[u32], width: usize) -> Self {
        // a counting sort by degree, highest first; the indices stay in order
        let mut start = vec![0usize; width + 1];
        for &d in degree {
            start[width - d as usize] += 1;
        }
        for k in 0..width {
            start[k + 1] += start[k];
        }
        let mut order = vec![0u32; degree.len()];
        for (v, &d) in degree.iter().enumerate() {
            let k = width - 1 - d as usize;
            order[start[k]] = v as u32;
            start[k] += 1;
        }
        Self {
            order,
            cursor: 0,
            buckets: Vec::new(),
            top: 0,
            width: width as u32,
        }
    }

    /// Queue `column` at its new `key` (at least `width`).
    fn push(&mut self, key: u32, column: usize) {
        let k = (key - self.width) as usize;
        if k >= self.buckets.len() {
            self.buckets.resize_with(k + 1, || Bucket::Scan(Vec::new()));
        }
        match &mut self.buckets[k] {
            Bucket::Scan(b) => b.push(column as u32),
            Bucket::Heap(h) => h.push(Reverse(column as u32)),
        }
        self.top = self.top.max(k);
    }

    /// Take the next column to colour, `key` the current keys (u32::MAX once coloured);
    /// some column must be uncoloured.
    fn pop(&mut self, key: &[u32]) -> usize {
        while !self.buckets.is_empty() {
            let want = self.top as u32 + self.width;
            let bucket = &mut self.buckets[self.top];
            if let Bucket::Scan(b) = bucket {
                b.retain(|&u| key[u as usize] == want);
                if b.len() > Self::SCAN_LIMIT {
                    let heap = b.drain(..).map(Reverse).collect();
                    *bucket = Bucket::Heap(heap);
                }
            }
            let found = match bucket {
                Bucket::Scan(b) => {
                    let lowest = b.iter().enumerate().min_by_key(|(_, u)| **u);
                    let at = lowest.map(|(i, _)| i);
                    at.map(|i| b.swap_remove(i))
                }
                Bucket::Heap(h) => loop {
                    match h.pop() {
                        Some(Reverse(u)) if key[u as usize] != want => continue,
                        other => break other.map(|Reverse(u)| u),
                    }
                },
            };
            if let Some(u) = found {
                return u as usize;
            }
            if self.top == 0 {
                break;
            }
            self.top -= 1;
        }
        // no column has a coloured neighbour: the next of saturation 0
        while key[self.order[self.cursor] as usize] >= self.width {
            self.cursor += 1;
        }
        self.order[self.cursor] as usize
    }
}

/// The coloured assembly of the Jacobian of a model into a fixed compressed-column
/// pattern: the DSATUR colouring of the pattern and, per colour, the entries its JVP fills.
pub struct ColouredJacobian {
    /// The columns of each colour.
    classes: Vec<Vec<usize>>,
    /// The (value index, row) pairs that colour k fills are `scatter[starts[k]..starts[k + 1]]`
    /// (32-bit: 19 MB on the 128 x 256 grid).
    starts: Vec<usize>,
    scatter: Vec<(u32, u32)>,
    /// The number of stored entries of the pattern.
    nonzeros: usize,
    /// The seed and the JVP, reused from one assembly to the next.
    scratch: RefCell<(Vec<f64>, Vec<f64>)>,
}

impl ColouredJacobian {
    /// The assembly into the n x n pattern of `col_ptr`, `row_idx` (compressed columns),
    /// coloured by [`dsatur`]. The entries in `fixed_row`, if given, are never written:
    /// the caller keeps its own values there (the Newton finish's constraint row).
    pub fn new(col_ptr: &[usize], row_idx: &[usize], fixed_row: Option<usize>) -> Self {
        Self::with_classes(
            col_ptr,
            row_idx,
            fixed_row,
            &dsatur_columns(col_ptr, row_idx),
        )
    }

    /// [`ColouredJacobian::new`] with the colour classes given: columns of one class share
    /// no row of the pattern (as [`dsatur_columns`] colours them; checked in debug builds).
    pub fn with_classes(
        col_ptr: &[usize],
        row_idx: &[usize],
        fixed_row: Option<usize>,
        classes: &[Vec<usize>],
    ) -> Self {
        let n = col_ptr.len() - 1;
        assert!(
            u32::try_from(row_idx.len()).is_ok(),
            "more entries than 32-bit indices hold"
        );
        debug_assert!(
            classes.iter().all(|cols| {
                let mut rows: Vec<usize> = cols
                    .iter()
                    .flat_map(|&c| row_idx[col_ptr[c]..col_ptr[c + 1]].iter().copied())
                    .collect();
                let all = rows.len();
                rows.sort_unstable();
                rows.dedup();
                rows.len() == all
            }),
            "colour classes whose columns share a row"
        );
        let classes = classes.to_vec();
        let mut starts = vec![0];
        let mut scatter = Vec::with_capacity(row_idx.len());
        for cols in &classes {
            for &c in cols {
                scatter.extend(
                    (col_ptr[c]..col_ptr[c + 1])
                        .filter(|&p| Some(row_idx[p]) != fixed_row)
                        .map(|p| (p as u32, row_idx[p] as u32)),
                );
            }
            starts.push(scatter.len());
        }
        Self {
            classes,
            starts,
            scatter,
            nonzeros: row_idx.len(),
            scratch: RefCell::new((vec![0.0; n], vec![0.0; n])),
        }
    }

    /// The number of colours: JVPs per assembly.
    pub fn colours(&self) -> usize {
        self.classes.len()
    }

    /// Write the Jacobian of `model` at `x` into `values`, the values of the pattern this
    /// assembly was made for (the entries of its fixed row left as they are).
    ///
    /// When the run has the machine (more than one thread in the current rayon pool, and
    /// not inside [`serial_jacobians`]) the colours' JVPs run in parallel, in contiguous
    /// runs of colours, each with its own seed and JVP; the values are the same to the bit
    /// as one thread's (each JVP is computed alone).
    pub fn assemble(&self, model: &Model, x: &[f64], values: &mut [f64]) {
        assert_eq!(values.len(), self.nonzeros, "values of another pattern");
        if !parallel_assembly() || self.classes.len() < 2 {
            let mut scratch = self.scratch.borrow_mut();
            let (seed, out) = &mut *scratch;
            for k in 0..self.classes.len() {
                seed_colour(&self.classes[k], model, x, seed, out);
                for &(p, r) in &self.scatter[self.starts[k]..self.starts[k + 1]] {
                    values[p as usize] = out[r as usize];
                }
            }
            return;
        }
        let n = x.len();
        let colours: Vec<usize> = (0..self.classes.len()).collect();
        // two runs per thread, for balance
        let run = colours.len().div_ceil(2 * rayon::current_num_threads());
        let (classes, starts, scatter) = (&self.classes, &self.starts, &self.scatter);
        let parts: Vec<Vec<f64>> = colours
            .par_chunks(run)
            .map(|ks| {
                let (mut seed, mut out) = (vec![0.0; n], vec![0.0; n]);
                let (first, last) = (ks[0], ks[ks.len() - 1]);
                let mut filled = Vec::with_capacity(starts[last + 1] - starts[first]);
                for &k in ks {
                    seed_colour(&classes[k], model, x, &mut seed, &mut out);
                    filled.extend(
                        scatter[starts[k]..starts[k + 1]]
                            .iter()
                            .map(|&(_, r)| out[r as usize]),
                    );
                }
                filled
            })
            .collect();
        // the runs are contiguous and in order, so their values follow the scatter's order
        for (&(p, _), &v) in self.scatter.iter().zip(parts.iter().flatten()) {
            values[p as usize] = v;
        }
    }
}

thread_local! {
    /// Whether this thread's assemblies stay on it ([`serial_jacobians`]).
    static SERIAL: Cell<bool> = const { Cell::new(false) };
}

/// Whether this thread's Jacobian work may spread over the rayon pool: more than one
/// thread in it, and not inside [`serial_jacobians`].
pub fn parallel_assembly() -> bool {
    rayon::current_num_threads() > 1 && !SERIAL.with(Cell::get)
}

/// Run `f` with every Jacobian assembly on the calling thread: for runs that share the
/// machine (a sweep's points, a convergence study's grids, one per thread), where a
/// parallel assembly would only take cores from the other runs, and where a rayon worker
/// waiting on its assembly's other half could pick up a whole other run meanwhile.
pub fn serial_jacobians<R>(f: impl FnOnce() -> R) -> R {
    /// Restores the thread's setting, also when `f` panics (a sweep worker goes on).
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            SERIAL.with(|s| s.set(self.0));
        }
    }
    let _restore = Restore(SERIAL.with(|s| s.replace(true)));
    f()
}

/// The JVP along the columns `cols` seeded together, into `out` (`seed` zero on entry and
/// on return).
fn seed_colour(cols: &[usize], model: &Model, x: &[f64], seed: &mut [f64], out: &mut [f64]) {
    for &c in cols {
        seed[c] = 1.0;
    }
    jvp(model, x, seed, out);
    for &c in cols {
        seed[c] = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::case::Case;
    use crate::run::model_of;
    use diffsol::jacobian::coloring::nonzeros2graph;
    use diffsol::jacobian::greedy_coloring::color_graph_greedy;

    /// The stencil's pattern of the paper's Fig. 9 case on an nr x nz grid.
    fn paper_pattern(nr: usize, nz: usize) -> (Vec<(usize, usize)>, usize) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper-vb1.14.toml");
        let sets = [
            format!("grid.nr={nr}"),
            format!("grid.nz={nz}"),
            // an odd grid has no half-as-fine one to estimate the error on
            "run.error_estimate=false".into(),
        ];
        let model = model_of(&Case::load(&path, &sets).expect("case"));
        (model.sparsity().to_vec(), model.grid.unknowns())
    }

    /// Every column in exactly one class, in increasing order within it, and no row with
    /// non-zeros in two columns of a class.
    fn assert_valid(classes: &[Vec<usize>], pattern: &[(usize, usize)], n: usize) {
        let mut class_of = vec![usize::MAX; n];
        for (k, cols) in classes.iter().enumerate() {
            assert!(cols.windows(2).all(|w| w[0] < w[1]), "class {k} not sorted");
            for &c in cols {
                assert_eq!(class_of[c], usize::MAX, "column {c} in two classes");
                class_of[c] = k;
            }
        }
        assert!(
            class_of.iter().all(|&k| k != usize::MAX),
            "a column without class"
        );
        // per row, the column of each class met so far
        let mut owner = vec![usize::MAX; n * classes.len()];
        for &(r, c) in pattern {
            let slot = &mut owner[r * classes.len() + class_of[c]];
            assert!(
                *slot == usize::MAX || *slot == c,
                "row {r} has columns {} and {c} of class {}",
                *slot,
                class_of[c]
            );
            *slot = c;
        }
    }

    /// DSATUR's colouring of the real stencil pattern is valid, and it needs fewer colours
    /// than diffsol's greedy colouring on the paper's grid (30 for 35) and no more on a
    /// small one; the most non-zeros of a row bound it below.
    #[test]
    fn dsatur_colours_the_stencil_validly_and_with_fewer_colours_than_greedy() {
        for (nr, nz, expected) in [(10, 36, 30), (11, 12, 30)] {
            let (pattern, n) = paper_pattern(nr, nz);
            let classes = dsatur(&pattern, n);
            assert_valid(&classes, &pattern, n);
            let greedy = color_graph_greedy(&nonzeros2graph(&pattern, n))
                .into_iter()
                .max()
                .unwrap_or(0);
            let mut per_row = vec![0; n];
            for &(r, _) in &pattern {
                per_row[r] += 1;
            }
            let widest = per_row.into_iter().max().unwrap_or(0);
            let k = classes.len();
            assert!(k <= greedy, "{nr} x {nz}: {k} colours, greedy {greedy}");
            assert!(k >= widest, "{nr} x {nz}: {k} colours, a row of {widest}");
            assert_eq!(
                k, expected,
                "{nr} x {nz}: greedy {greedy}, widest row {widest}"
            );
            if (nr, nz) == (10, 36) {
                assert!(k < greedy, "{k} colours, greedy {greedy}");
            }
        }
    }

    /// The checker above catches an invalid colouring: two columns sharing a row in one
    /// class, and a column left out.
    #[test]
    fn an_invalid_colouring_is_caught() {
        let pattern = [(0, 0), (0, 1), (1, 1), (1, 2), (2, 2)];
        let classes = dsatur(&pattern, 3);
        assert_valid(&classes, &pattern, 3);
        assert_eq!(classes, vec![vec![1], vec![0, 2]]);
        let merged = std::panic::catch_unwind(|| assert_valid(&[vec![0, 1, 2]], &pattern, 3));
        assert!(merged.is_err());
        let missing = std::panic::catch_unwind(|| assert_valid(&[vec![1], vec![0]], &pattern, 3));
        assert!(missing.is_err());
    }

    /// DSATUR as its definition reads, slowly: every step scans every uncoloured column
    /// for the highest (saturation, degree, lowest index), from the rows each time.
    fn textbook_dsatur(pattern: &[(usize, usize)], n: usize) -> Vec<Vec<usize>> {
        let mut by_row = vec![Vec::new(); n];
        for &(r, c) in pattern {
            by_row[r].push(c);
        }
        let mut adjacent = vec![std::collections::BTreeSet::new(); n];
        for cols in &by_row {
            for &a in cols {
                adjacent[a].extend(cols.iter().copied().filter(|&b| b != a));
            }
        }
        let mut colour: Vec<Option<usize>> = vec![None; n];
        let mut classes: Vec<Vec<usize>> = Vec::new();
        for _ in 0..n {
            let near = |v: usize, colour: &[Option<usize>]| -> std::collections::BTreeSet<usize> {
                adjacent[v].iter().filter_map(|&w| colour[w]).collect()
            };
            let v = (0..n)
                .filter(|&v| colour[v].is_none())
                .max_by_key(|&v| (near(v, &colour).len(), adjacent[v].len(), Reverse(v)))
                .expect("an uncoloured column");
            let taken = near(v, &colour);
            let c = (0..).find(|c| !taken.contains(c)).expect("a colour");
            colour[v] = Some(c);
            if c == classes.len() {
                classes.push(Vec::new());
            }
            classes[c].push(v);
        }
        for class in &mut classes {
            class.sort_unstable();
        }
        classes
    }

    /// The fast DSATUR picks exactly what the textbook one picks: on the 11 x 12 stencil
    /// pattern; on a star (a hub column with 200 leaf columns, paired up by a shared
    /// row: the 200 tie once the hub is coloured, so their bucket becomes a heap, which
    /// then holds stale entries as the partners of coloured leaves move up) beside a second
    /// component and an empty column, from an unordered pattern with a repeated entry; and
    /// on a dense row of 70 columns, which needs 70 colours (two words of the bitsets).
    #[test]
    fn dsatur_makes_the_textbook_choices() {
        let (pattern, n) = paper_pattern(11, 12);
        assert_eq!(dsatur(&pattern, n), textbook_dsatur(&pattern, n));
        let m = 200;
        let mut star: Vec<(usize, usize)> = (1..=m).flat_map(|i| [(i, i), (i, 0)]).collect();
        star.extend((1..=m).step_by(2).map(|i| (i, i + 1)));
        star.reverse();
        star.extend([(3, 0), (m + 1, m + 1), (m + 2, m + 1), (m + 2, m + 2)]);
        let n = m + 4;
        let classes = dsatur(&star, n);
        assert_valid(&classes, &star, n);
        assert_eq!(classes, textbook_dsatur(&star, n));
        assert_eq!(classes.len(), 3);
        // a dense row: more colours than one word of the bitsets holds
        let dense: Vec<(usize, usize)> = (0..70).map(|c| (0, c)).collect();
        let classes = dsatur(&dense, 70);
        assert_eq!(classes.len(), 70);
        assert_eq!(classes, textbook_dsatur(&dense, 70));
    }

    /// The coloured assembly is the Jacobian column by column (one JVP per unit vector), and
    /// is the same to the bit on one thread and on three (the colours' runs in parallel).
    #[test]
    fn the_assembly_is_the_columnwise_jacobian_on_any_number_of_threads() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper-vb1.14.toml");
        let sets = [
            "grid.nr=5".to_string(),
            "grid.nz=7".into(),
            "run.error_estimate=false".into(),
        ];
        let model = model_of(&Case::load(&path, &sets).expect("case"));
        let n = model.grid.unknowns();
        let x = crate::discretization::jacobian::probe_state(&model);
        let mut pattern = model.sparsity().to_vec();
        pattern.sort_unstable_by_key(|&(r, c)| (c, r));
        let (col_ptr, row_idx) = compress_columns(n, &pattern);
        let assembled = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let mut values = vec![f64::NAN; row_idx.len()];
            pool.install(|| {
                ColouredJacobian::new(&col_ptr, &row_idx, None).assemble(&model, &x, &mut values)
            });
            values
        };
        let (one, three) = (assembled(1), assembled(3));
        assert_eq!(one, three, "one thread and three");
        let (mut e, mut column) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            e[c] = 1.0;
            jvp(&model, &x, &e, &mut column);
            e[c] = 0.0;
            for p in col_ptr[c]..col_ptr[c + 1] {
                let want = column[row_idx[p]];
                assert!(
                    (three[p] - want).abs() <= 1e-12 * want.abs().max(1e-300),
                    "entry ({}, {c}): {} against {want}",
                    row_idx[p],
                    three[p]
                );
            }
        }
    }

    /// Inside `serial_jacobians` this thread's Jacobian work stays on it, and the setting
    /// is restored on the way out, also when the run inside panics.
    #[test]
    fn serial_jacobians_holds_inside_and_is_restored_after_a_panic() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("pool");
        pool.install(|| {
            assert!(parallel_assembly());
            assert!(!serial_jacobians(parallel_assembly));
            assert!(parallel_assembly());
            let panicked = std::panic::catch_unwind(|| serial_jacobians(|| panic!("a run fails")));
            assert!(panicked.is_err());
            assert!(parallel_assembly(), "restored after the panic");
        });
    }
}
