//! The cell grid of a heat map: cell edges from cell centres, and block averaging of large
//! grids down to a drawable number of cells.

/// Cell edges around cell centres `c` (half-way between centres, half a cell outside).
fn cell_edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - (c[1] - c[0]) / 2.0);
    e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
    e
}

/// Block-averaged grid.
pub(crate) struct Grid {
    /// Columns.
    pub(crate) nx: usize,
    /// Rows.
    pub(crate) nz: usize,
    /// Column edges, `nx + 1`.
    pub(crate) ex: Vec<f64>,
    /// Row edges, `nz + 1`.
    pub(crate) ez: Vec<f64>,
    /// Block means, row-major (`nz` rows of `nx`).
    pub(crate) values: Vec<f64>,
    /// Input cells per block, (x, z): (1, 1) when nothing was averaged.
    pub(crate) block: (usize, usize),
}

/// Cells per block so that `n` cells become at most `max` blocks.
fn block_factor(n: usize, max: usize) -> usize {
    n.div_ceil(max).max(1)
}

/// The grid of `values` (cell centres `x`, `z`), block-averaged down to at most `max_cells`
/// cells per side.
pub(crate) fn downsample(x: &[f64], z: &[f64], values: &[f64], max_cells: usize) -> Grid {
    let (nx, nz) = (x.len(), z.len());
    let (ex_full, ez_full) = (cell_edges(x), cell_edges(z));
    let (fx, fz) = (block_factor(nx, max_cells), block_factor(nz, max_cells));
    if fx == 1 && fz == 1 {
        return Grid {
            nx,
            nz,
            ex: ex_full,
            ez: ez_full,
            values: values.to_vec(),
            block: (1, 1),
        };
    }
    let (mx, mz) = (nx.div_ceil(fx), nz.div_ceil(fz));
    let mut sum = vec![0.0f64; mx * mz];
    let mut count = vec![0u32; mx * mz];
    for (k, row) in values.chunks_exact(nx).enumerate() {
        let base = (k / fz) * mx;
        for (i, &v) in row.iter().enumerate() {
            sum[base + i / fx] += v;
            count[base + i / fx] += 1;
        }
    }
    for (s, &c) in sum.iter_mut().zip(&count) {
        *s /= c as f64;
    }
    let ex = (0..=mx).map(|i| ex_full[(i * fx).min(nx)]).collect();
    let ez = (0..=mz).map(|k| ez_full[(k * fz).min(nz)]).collect();
    Grid {
        nx: mx,
        nz: mz,
        ex,
        ez,
        values: sum,
        block: (fx, fz),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsample_averages_blocks() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let z = [0.0, 1.0];
        let v = [1.0, 3.0, 5.0, 7.0, 3.0, 5.0, 7.0, 9.0];
        let g = downsample(&x, &z, &v, 2);
        assert_eq!((g.nx, g.nz), (2, 2));
        assert_eq!(g.values, vec![2.0, 6.0, 4.0, 8.0]);
        assert_eq!(g.block, (2, 1));
        assert_eq!(g.ex, vec![-0.5, 1.5, 3.5]);
        let g = downsample(&x, &z, &v, 1);
        assert_eq!((g.nx, g.nz), (1, 1));
        assert_eq!(g.values, vec![5.0]);
    }

    #[test]
    fn cell_edges_lie_half_way() {
        assert_eq!(cell_edges(&[0.0, 1.0, 3.0]), [-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(cell_edges(&[2.0]), [1.5, 2.5]);
        assert_eq!(block_factor(1001, 400), 3);
        assert_eq!(block_factor(10, 400), 1);
    }
}
