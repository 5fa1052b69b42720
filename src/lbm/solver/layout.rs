//! Where a population lives between two steps ([`Layout`]): the one rule the kernels and
//! the boundary passes share.

use crate::lbm::grid::Grid;
use crate::lbm::lattice::OPP;

/// Where the populations are stored between two steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Layout {
    /// AA pattern, next step even: f_i(x) in slot i of x.
    AaNextEven,
    /// AA pattern, next step odd: f_i(x) in slot ī of x − c_i.
    AaNextOdd,
    /// Two-lattice pull: f_i(x) in slot i of x − c_i.
    Pull,
}

impl Layout {
    /// Flat storage index of the incoming population f_i at node `cell` (pre-collision).
    #[inline]
    pub fn incoming(self, grid: &Grid, cell: usize, i: usize) -> usize {
        let n = grid.len;
        match self {
            Layout::AaNextEven => i * n + cell,
            Layout::AaNextOdd => OPP[i] * n + (cell as isize - grid.offset(i)) as usize,
            Layout::Pull => i * n + (cell as isize - grid.offset(i)) as usize,
        }
    }

    /// Flat storage index of the post-collision population f*_i that left `cell` in the
    /// last step (valid only after a step).
    #[inline]
    pub fn outgoing(self, grid: &Grid, cell: usize, i: usize) -> usize {
        let n = grid.len;
        match self {
            // The last step was odd: written to the neighbour, slot i.
            Layout::AaNextEven => i * n + (cell as isize + grid.offset(i)) as usize,
            // The last step was even: written in place, opposite slot.
            Layout::AaNextOdd => OPP[i] * n + cell,
            Layout::Pull => i * n + cell,
        }
    }
}
