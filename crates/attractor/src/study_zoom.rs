//! The zoom rule of the basin maps (paper Fig. 11): where the next, finer level of a `basin`
//! study looks.

/// The black-box rule of the zoomed basin maps: the `size x size` block of grid cells (the
/// next level's region, `size = ceil(grid / factor)`) holding the most class changes between
/// 4-neighbours, ties broken by the lowest `(row, column)`. `classes[q_index][p_index]`.
/// Returns `(p range, q range)` of the block's points, or None when nothing changes.
pub fn zoom_box(
    classes: &[Vec<i64>],
    ps: &[f64],
    qs: &[f64],
    factor: usize,
) -> Option<([f64; 2], [f64; 2])> {
    let rows = classes.len();
    let cols = classes.first()?.len();
    if rows < 2 || cols < 2 || factor < 2 {
        return None;
    }
    let size = rows.min(cols).div_ceil(factor).max(2);
    let mut best: Option<(usize, usize, usize)> = None;
    for r in 0..=rows - size {
        for c in 0..=cols - size {
            let mut n = 0;
            for rr in r..r + size {
                for cc in c..c + size {
                    // Count only changes inside the block.
                    if cc + 1 < c + size && classes[rr][cc] != classes[rr][cc + 1] {
                        n += 1;
                    }
                    if rr + 1 < r + size && classes[rr][cc] != classes[rr + 1][cc] {
                        n += 1;
                    }
                }
            }
            if n > 0 && best.is_none_or(|(b, _, _)| n > b) {
                best = Some((n, r, c));
            }
        }
    }
    let (_, r, c) = best?;
    Some(([ps[c], ps[c + size - 1]], [qs[r], qs[r + size - 1]]))
}
