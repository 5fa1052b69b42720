//! The lattice as stored: `nx × ny` interior nodes surrounded by one ring of ghost nodes,
//! row-major with x fastest. Ghost nodes carry walls, periodic images and the outer side
//! of open (pressure/velocity) boundaries, so every interior node has all eight neighbours
//! in memory and the kernels need no index wrapping.

use super::lattice::C;

/// Index arithmetic of the haloed grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grid {
    /// Interior nodes along x.
    pub nx: usize,
    /// Interior nodes along y.
    pub ny: usize,
    /// Row stride, nx + 2.
    pub stride: usize,
    /// Nodes stored, (nx + 2)(ny + 2).
    pub len: usize,
}

impl Grid {
    pub fn new(nx: usize, ny: usize) -> Self {
        let stride = nx + 2;
        Grid {
            nx,
            ny,
            stride,
            len: stride * (ny + 2),
        }
    }

    /// Flat index of node (x, y); x ∈ [−1, nx], y ∈ [−1, ny].
    #[inline]
    pub fn idx(&self, x: isize, y: isize) -> usize {
        ((y + 1) as usize) * self.stride + (x + 1) as usize
    }

    /// Node coordinates of a flat index.
    #[inline]
    pub fn coords(&self, idx: usize) -> (isize, isize) {
        (
            (idx % self.stride) as isize - 1,
            (idx / self.stride) as isize - 1,
        )
    }

    /// Flat offset of the neighbour in direction i.
    #[inline]
    pub fn offset(&self, i: usize) -> isize {
        C[i][0] as isize + C[i][1] as isize * self.stride as isize
    }

    /// Offsets of all nine directions.
    pub fn offsets(&self) -> [isize; 9] {
        std::array::from_fn(|i| self.offset(i))
    }

    /// Whether (x, y) is an interior node.
    #[inline]
    pub fn is_interior(&self, x: isize, y: isize) -> bool {
        x >= 0 && y >= 0 && (x as usize) < self.nx && (y as usize) < self.ny
    }

    /// Number of interior nodes.
    pub fn interior_len(&self) -> usize {
        self.nx * self.ny
    }
}
