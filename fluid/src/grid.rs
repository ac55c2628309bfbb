//! Uniform staggered (MAC) grid: sizes, spacing, memory layout and where each component lives.

/// One of the four staggered fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// x-velocity, m/s, on the x-faces of the cells.
    U,
    /// y-velocity, m/s, on the y-faces of the cells.
    V,
    /// z-velocity, m/s, on the z-faces of the cells.
    W,
    /// Pressure, Pa, at the cell centres.
    P,
}

/// Uniform staggered grid of `nx * ny * nz` cells covering `[0, Lx] x [0, Ly] x [0, Lz]`.
///
/// # Memory layout
/// Every field (`u`, `v`, `w`, `p`) is one flat `Vec<f64>` of `nx * ny * nz` values, with
/// `x` fastest and `z` slowest: value `(i, j, k)` is at `i + nx * (j + ny * k)`
/// (C order of an array shaped `[nz][ny][nx]`). See [`Grid::index`].
///
/// # Where each component lives (MAC staggering)
/// Value `(i, j, k)` of a component sits at `origin + (i dx, j dy, k dz)` with
/// [`Grid::origin`]:
/// - `u`: `(0, dy/2, dz/2)`, the x-face on the low-x side of cell `(i, j, k)`;
/// - `v`: `(dx/2, 0, dz/2)`, the y-face on the low-y side; with walls, `v(i, 0, k)` is the wall
///   `y = 0` and always 0; the top wall `y = Ly` (also `v = 0`) is not stored;
/// - `w`: `(dx/2, dy/2, 0)`, the z-face on the low-z side;
/// - `p`: `(dx/2, dy/2, dz/2)`, the cell centre.
///
/// x and z are periodic (face `nx` is face `0`), so each direction stores exactly `n` values.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Number of cells `[nx, ny, nz]`.
    pub cells: [usize; 3],
    /// Domain lengths `[Lx, Ly, Lz]`, m.
    pub size: [f64; 3],
    /// Cell sizes `[dx, dy, dz] = size / cells`, m.
    pub spacing: [f64; 3],
}

impl Grid {
    /// Grid of `cells` cells over a box of lengths `size` (m).
    pub fn new(size: [f64; 3], cells: [usize; 3]) -> Self {
        let spacing = [
            size[0] / cells[0] as f64,
            size[1] / cells[1] as f64,
            size[2] / cells[2] as f64,
        ];
        Self {
            cells,
            size,
            spacing,
        }
    }

    /// Number of values of one field, `nx * ny * nz`.
    pub fn len(&self) -> usize {
        self.cells[0] * self.cells[1] * self.cells[2]
    }

    /// Always false (a grid has at least one cell); present for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of value `(i, j, k)`: `i + nx * (j + ny * k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.cells[0] * (j + self.cells[1] * k)
    }

    /// Offset (m) of value `(0, 0, 0)` of `component` from the domain corner `(0, 0, 0)`.
    pub fn origin(&self, component: Component) -> [f64; 3] {
        let [dx, dy, dz] = self.spacing;
        match component {
            Component::U => [0.0, 0.5 * dy, 0.5 * dz],
            Component::V => [0.5 * dx, 0.0, 0.5 * dz],
            Component::W => [0.5 * dx, 0.5 * dy, 0.0],
            Component::P => [0.5 * dx, 0.5 * dy, 0.5 * dz],
        }
    }

    /// Position (m) of value `(i, j, k)` of `component`.
    pub fn position(&self, component: Component, i: usize, j: usize, k: usize) -> [f64; 3] {
        let o = self.origin(component);
        [
            o[0] + i as f64 * self.spacing[0],
            o[1] + j as f64 * self.spacing[1],
            o[2] + k as f64 * self.spacing[2],
        ]
    }

    /// Cell volume `dx dy dz`, m^3.
    pub fn cell_volume(&self) -> f64 {
        self.spacing[0] * self.spacing[1] * self.spacing[2]
    }

    /// y-coordinate (m) of the cell centres, `(j + 1/2) dy`, one per `j` (allocates).
    pub fn cell_centres_y(&self) -> Vec<f64> {
        (0..self.cells[1])
            .map(|j| (j as f64 + 0.5) * self.spacing[1])
            .collect()
    }
}
