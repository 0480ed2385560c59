//! The analyses of the Jacobian's pattern that the solvers of one run share across threads:
//! the symbolic LU (the column order and the supernodes) and the colouring of the columns.
//!
//! The march and the Newton solve alongside it ([`crate::solver::march::Alongside`]) start
//! together on the same pattern, and each used to analyse it on its own: on the Fig. 9
//! case the COLAMD order was about 6 ms of CPU (the band order that replaced it on narrow
//! grids, [`crate::solver::ordering::band`], well under 1 ms) and the DSATUR colouring about
//! 2 ms, twice, on a machine whose two cores the march, the solve and the writer already
//! share. Here
//! each analysis is made once, by whichever solver asks first; the other waits for it. A
//! pattern other than the one analysed gets its own analysis, not kept.

use crate::discretization::colouring::dsatur_columns;
use crate::solver::ordering::ColumnOrder;
use crate::solver::sparse_lu::SymbolicLu;
use faer::sparse::FaerError;
use faer::sparse::SymbolicSparseColMatRef;
use std::sync::{Arc, Mutex};

/// One analysis and the pattern (compressed columns) it is of.
type Slot<T> = Mutex<Option<(Vec<usize>, Vec<usize>, Arc<T>)>>;

/// The analyses of one pattern, in one column order, made once for a run's solvers.
pub struct SharedAnalyses {
    order: ColumnOrder,
    symbolic: Slot<SymbolicLu>,
    colours: Slot<Vec<Vec<usize>>>,
}

impl SharedAnalyses {
    /// Analyses in the column order `order` (every solver that takes them orders so).
    pub fn new(order: ColumnOrder) -> Self {
        SharedAnalyses {
            order,
            symbolic: Mutex::new(None),
            colours: Mutex::new(None),
        }
    }

    /// The column order of the symbolic LU.
    pub fn order(&self) -> &ColumnOrder {
        &self.order
    }

    /// The symbolic LU of `a` in this order, and whether it was analysed by this call.
    pub fn symbolic_lu(
        &self,
        a: SymbolicSparseColMatRef<'_, usize>,
    ) -> Result<(Arc<SymbolicLu>, bool), FaerError> {
        kept(&self.symbolic, a.col_ptr(), a.row_idx(), || {
            self.order.symbolic_lu(a)
        })
    }

    /// The DSATUR colour classes of the columns of the pattern `col_ptr`, `row_idx`.
    pub fn colours(&self, col_ptr: &[usize], row_idx: &[usize]) -> Arc<Vec<Vec<usize>>> {
        let made = kept(&self.colours, col_ptr, row_idx, || {
            Ok::<_, std::convert::Infallible>(dsatur_columns(col_ptr, row_idx))
        });
        match made {
            Ok((c, _)) => c,
            Err(e) => match e {},
        }
    }
}

/// The analysis in `slot` if it is of the pattern `col_ptr`, `row_idx`; else `make`'s,
/// kept in `slot` when it was empty. The slot stays locked while `make` runs, so that a
/// second caller waits for the analysis rather than making it again. The flag: made here.
fn kept<T, E>(
    slot: &Slot<T>,
    col_ptr: &[usize],
    row_idx: &[usize],
    make: impl FnOnce() -> Result<T, E>,
) -> Result<(Arc<T>, bool), E> {
    // a poisoned slot (a panic while another caller analysed) holds nothing to reuse
    let mut held = slot.lock().unwrap_or_else(|e| e.into_inner());
    match &*held {
        Some((c, r, value)) if c == col_ptr && r == row_idx => Ok((value.clone(), false)),
        Some(_) => Ok((Arc::new(make()?), true)),
        None => {
            let value = Arc::new(make()?);
            *held = Some((col_ptr.to_vec(), row_idx.to_vec(), value.clone()));
            Ok((value, true))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first caller's analysis is the second's, for the same pattern only; an error
    /// keeps nothing.
    #[test]
    fn an_analysis_is_made_once_per_pattern() {
        let slot: Slot<usize> = Mutex::new(None);
        let (a, made) = kept(&slot, &[0, 1], &[0], || Ok::<_, ()>(1)).unwrap();
        assert!(made);
        let (b, made) = kept(&slot, &[0, 1], &[0], || Ok::<_, ()>(2)).unwrap();
        assert!(!made);
        assert!(Arc::ptr_eq(&a, &b));
        // another pattern: analysed, not kept
        let (c, made) = kept(&slot, &[0, 1], &[1], || Ok::<_, ()>(3)).unwrap();
        assert!(made && *c == 3);
        let (d, _) = kept(&slot, &[0, 1], &[0], || Ok::<_, ()>(4)).unwrap();
        assert_eq!(*d, 1);
        let empty: Slot<usize> = Mutex::new(None);
        assert!(kept(&empty, &[0, 1], &[0], || Err::<usize, _>("no")).is_err());
        assert!(empty.lock().unwrap().is_none());
    }
}
