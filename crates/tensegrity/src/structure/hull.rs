//! A structure's faces: the triangles of its nodes' convex hull, the faces it can rest on.
//! A hull facet with more than three nodes on its plane (a prism's square end) is split into a
//! fan from its smallest node, in the facet's cyclic order, so every face is a node triple as
//! the six-bar's are. Faces are sorted node triples in lexicographic order; face label `k` is
//! the `k`-th (1-based), which is the six-bar's labelling (`crate::topology::FACES`, tested).

use crate::relaxation::{cross, dot, norm, sub};

/// The hull's triangles, sorted (module docs); empty if the points are all on one plane.
pub fn hull_faces(points: &[[f64; 3]]) -> Vec<[usize; 3]> {
    let n = points.len();
    if !points.iter().flatten().all(|v| v.is_finite()) {
        return Vec::new();
    }
    let scale = points
        .iter()
        .flat_map(|p| p.iter().map(|v| v.abs()))
        .fold(0.0f64, f64::max)
        .max(1e-12);
    let eps = 1e-9 * scale;
    let mut facets: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let normal = cross(sub(points[j], points[i]), sub(points[k], points[i]));
                let length = norm(normal);
                if length < eps * scale {
                    continue;
                }
                let unit = normal.map(|v| v / length);
                let side = |m: usize| dot(unit, sub(points[m], points[i]));
                let (mut above, mut below) = (false, false);
                for m in 0..n {
                    let s = side(m);
                    above |= s > eps;
                    below |= s < -eps;
                }
                if above && below {
                    continue;
                }
                let on: Vec<usize> = (0..n).filter(|&m| side(m).abs() <= eps).collect();
                // At least the triple itself, unless rounding at extreme scales lost it.
                if on.len() >= 3 && !facets.contains(&on) {
                    facets.push(on);
                }
            }
        }
    }
    let mut faces: Vec<[usize; 3]> = Vec::new();
    for facet in &facets {
        let ring = cyclic_order(points, facet);
        let first = ring
            .iter()
            .position(|&v| v == *facet.iter().min().expect("a facet has nodes"))
            .expect("the smallest node is on the ring");
        let ring: Vec<usize> = ring[first..]
            .iter()
            .chain(&ring[..first])
            .copied()
            .collect();
        for w in 1..ring.len() - 1 {
            let mut t = [ring[0], ring[w], ring[w + 1]];
            t.sort_unstable();
            faces.push(t);
        }
    }
    faces.sort_unstable();
    faces.dedup();
    faces
}

/// A planar facet's nodes in order around its centroid.
fn cyclic_order(points: &[[f64; 3]], facet: &[usize]) -> Vec<usize> {
    if facet.len() == 3 {
        return facet.to_vec();
    }
    let mut centre = [0.0; 3];
    for &v in facet {
        for a in 0..3 {
            centre[a] += points[v][a] / facet.len() as f64;
        }
    }
    let u = sub(points[facet[0]], centre);
    let normal = cross(u, sub(points[facet[1]], centre));
    let w = cross(normal, u);
    let mut by_angle: Vec<(f64, usize)> = facet
        .iter()
        .map(|&v| {
            let d = sub(points[v], centre);
            (dot(d, w).atan2(dot(d, u)), v)
        })
        .collect();
    by_angle.sort_by(|a, b| a.0.total_cmp(&b.0));
    by_angle.into_iter().map(|(_, v)| v).collect()
}

/// `points` turned so that `face` (three of them on the hull) lies at the bottom, its outward
/// normal pointing down (-z), and lifted so the face is at z = 0: how the structure rests on
/// it.
pub fn resting_on(points: &[[f64; 3]], face: [usize; 3]) -> Vec<[f64; 3]> {
    resting_on_impl(points, face)
}

/// The bottom face (1-based label of `faces`) of touch `counts` per node: Appendix D's rule,
/// the face of the three most often touching nodes, when they are one; otherwise (a body
/// lying on a hull facet of more than three nodes, whose touching nodes tie) the face whose
/// three nodes touched most in sum, the lowest label of a tie. None when nothing touched.
pub fn bottom_face(faces: &[[usize; 3]], counts: &[u32]) -> Option<usize> {
    let top = crate::sensors::most_touching(counts)?;
    if let Some(k) = faces.iter().position(|&f| f == top) {
        return Some(k + 1);
    }
    let touched = |f: &[usize; 3]| -> Option<u64> {
        let c = f.map(|n| counts.get(n).copied().unwrap_or(0));
        c.iter()
            .all(|&c| c > 0)
            .then(|| c.iter().map(|&c| u64::from(c)).sum())
    };
    let mut best: Option<(u64, usize)> = None;
    for (k, f) in faces.iter().enumerate() {
        if let Some(sum) = touched(f)
            && best.is_none_or(|(b, _)| sum > b)
        {
            best = Some((sum, k + 1));
        }
    }
    best.map(|(_, label)| label)
}

fn resting_on_impl(points: &[[f64; 3]], face: [usize; 3]) -> Vec<[f64; 3]> {
    let [a, b, c] = face.map(|v| points[v]);
    let mut normal = cross(sub(b, a), sub(c, a));
    let centroid = {
        let mut m = [0.0; 3];
        for p in points {
            for k in 0..3 {
                m[k] += p[k] / points.len() as f64;
            }
        }
        m
    };
    // Outward: away from the centroid of all the points.
    if dot(normal, sub(a, centroid)) < 0.0 {
        normal = normal.map(|v| -v);
    }
    let rot = crate::equilibrium::rotation_between(normal, [0.0, 0.0, -1.0]);
    let turned: Vec<[f64; 3]> = points
        .iter()
        .map(|p| [0, 1, 2].map(|r| rot[r][0] * p[0] + rot[r][1] * p[1] + rot[r][2] * p[2]))
        .collect();
    let floor = turned.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    turned
        .into_iter()
        .map(|p| [p[0], p[1], p[2] - floor])
        .collect()
}
