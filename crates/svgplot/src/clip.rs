//! Clipping of lines to the plotting area (Liang–Barsky): plotters would clamp points outside
//! it onto its edge, which bends lines.

/// Splits a polyline into the runs that lie inside the rectangle
/// `(xmin, xmax, ymin, ymax)`, clipping the segments that cross its edge.
pub(crate) fn clip_polyline(pts: &[(f64, f64)], r: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let flush = |cur: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if cur.len() >= 2 {
            runs.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some([ax, ay, bx, by]) => {
                if cur.last() != Some(&(ax, ay)) {
                    flush(&mut cur, &mut runs);
                    cur.push((ax, ay));
                }
                cur.push((bx, by));
                if (bx, by) != w[1] {
                    flush(&mut cur, &mut runs);
                }
            }
            None => flush(&mut cur, &mut runs),
        }
    }
    flush(&mut cur, &mut runs);
    runs
}

/// Clips the segment to the rectangle (Liang–Barsky).
pub(crate) fn clip_segment(
    p0: (f64, f64),
    p1: (f64, f64),
    r: (f64, f64, f64, f64),
) -> Option<[f64; 4]> {
    let (xmin, xmax, ymin, ymax) = r;
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, p0.0 - xmin),
        (dx, xmax - p0.0),
        (-dy, p0.1 - ymin),
        (dy, ymax - p0.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    // Unclipped ends are returned exactly, so that consecutive segments of
    // a polyline join up.
    let a = if t0 == 0.0 {
        p0
    } else {
        (p0.0 + t0 * dx, p0.1 + t0 * dy)
    };
    let b = if t1 == 1.0 {
        p1
    } else {
        (p0.0 + t1 * dx, p0.1 + t1 * dy)
    };
    Some([a.0, a.1, b.0, b.1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_leaving_a_fixed_range_are_clipped_not_clamped() {
        let runs = clip_polyline(
            &[(-1.0, 0.5), (0.5, 0.5), (1.0, 2.0), (1.5, 0.5)],
            (0.0, 2.0, 0.0, 1.0),
        );
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0][0], (0.0, 0.5));
        assert_eq!(runs[0][1], (0.5, 0.5));
        assert!((runs[0][2].1 - 1.0).abs() < 1e-12);
        assert!((runs[1][0].1 - 1.0).abs() < 1e-12);
        assert_eq!(runs[1][1], (1.5, 0.5));
    }

    #[test]
    fn rays_are_clipped_to_the_map() {
        let r = (0.0, 10.0, 0.0, 5.0);
        let seg = clip_segment((5.0, 0.0), (25.0, 10.0), r).unwrap();
        assert!((seg[2] - 10.0).abs() < 1e-12 && (seg[3] - 2.5).abs() < 1e-12);
        assert!(clip_segment((20.0, 0.0), (30.0, 5.0), r).is_none());
    }

    #[test]
    fn segments_inside_are_kept_exactly_and_outside_dropped() {
        let r = (0.0, 1.0, 0.0, 1.0);
        assert_eq!(
            clip_segment((0.1, 0.2), (0.3, 0.9), r),
            Some([0.1, 0.2, 0.3, 0.9])
        );
        assert_eq!(clip_segment((-1.0, 2.0), (-0.5, 3.0), r), None);
        assert_eq!(
            clip_segment((0.0, 0.0), (0.0, 1.0), r),
            Some([0.0, 0.0, 0.0, 1.0]),
            "along an edge is inside"
        );
        let [ax, ay, bx, by] = clip_segment((0.5, -1.0), (0.5, 2.0), r).unwrap();
        assert_eq!((ax, bx), (0.5, 0.5));
        assert!(ay.abs() < 1e-12 && (by - 1.0).abs() < 1e-12);
    }

    #[test]
    fn polylines_inside_stay_whole_and_outside_vanish() {
        let r = (0.0, 10.0, 0.0, 10.0);
        let pts = [(1.0, 1.0), (2.0, 5.0), (9.0, 9.0)];
        assert_eq!(clip_polyline(&pts, r), vec![pts.to_vec()]);
        assert!(clip_polyline(&[(11.0, 1.0), (12.0, 5.0)], r).is_empty());
        assert!(clip_polyline(&[(1.0, 1.0)], r).is_empty());
    }
}
