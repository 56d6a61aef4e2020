//! The fixed combinatorics of the six-bar robot: bars, nodes, cables, virtual edges and faces.
//!
//! Numbering (the same as the independent MuJoCo model docs/physics.md compares with): bar `b` spans
//! node `2b` (its +axis end) and node `2b + 1` (its -axis end). In the symmetric form with
//! strut length `l` and pair spacing `d`, bars 0 and 1 lie along z at x = +-d/2, bars 2 and 3
//! along x at y = +-d/2, bars 4 and 5 along y at z = +-d/2.
//!
//! The 24 cables are the node pairs at distance sqrt(3/8) l in Jessen's form (d = l/2), in
//! lexicographic order; they are also the order of the reservoir measurement r_1..r_24 and
//! r_25..r_48. The 6 virtual edges join the same ends of parallel bars. The 20 faces are the
//! triangles of the graph made of cables and virtual edges, in lexicographic order of their
//! sorted node triples; face label `k` (1..=20) is the `k`-th of them. 8 faces are all cable,
//! 12 contain one virtual edge. The unit tests recompute all of this from the geometry.

/// Number of rigid bars.
pub const BAR_COUNT: usize = 6;
/// Number of bar ends (nodes).
pub const NODE_COUNT: usize = 12;
/// Number of passive tendons (cables).
pub const CABLE_COUNT: usize = 24;
/// Dimension of the reservoir measurement: 24 cable lengths, then their 24 velocities.
pub const MEASUREMENT_DIM: usize = 2 * CABLE_COUNT;
/// Number of faces of the icosahedron.
pub const FACE_COUNT: usize = 20;

/// The passive cables as node pairs, in reservoir-measurement order.
pub const CABLES: [[usize; 2]; CABLE_COUNT] = [
    [0, 4],
    [0, 6],
    [0, 8],
    [0, 9],
    [1, 4],
    [1, 6],
    [1, 10],
    [1, 11],
    [2, 5],
    [2, 7],
    [2, 8],
    [2, 9],
    [3, 5],
    [3, 7],
    [3, 10],
    [3, 11],
    [4, 8],
    [4, 10],
    [5, 8],
    [5, 10],
    [6, 9],
    [6, 11],
    [7, 9],
    [7, 11],
];

/// Edges between the same ends of parallel bars; they carry no tendon.
pub const VIRTUAL_EDGES: [[usize; 2]; 6] = [[0, 2], [1, 3], [4, 6], [5, 7], [8, 10], [9, 11]];

/// The 20 faces as sorted node triples; `FACES[k - 1]` has label `k`.
pub const FACES: [[usize; 3]; FACE_COUNT] = [
    [0, 2, 8],
    [0, 2, 9],
    [0, 4, 6],
    [0, 4, 8],
    [0, 6, 9],
    [1, 3, 10],
    [1, 3, 11],
    [1, 4, 6],
    [1, 4, 10],
    [1, 6, 11],
    [2, 5, 7],
    [2, 5, 8],
    [2, 7, 9],
    [3, 5, 7],
    [3, 5, 10],
    [3, 7, 11],
    [4, 8, 10],
    [5, 8, 10],
    [6, 9, 11],
    [7, 9, 11],
];

/// The bar a node belongs to.
pub const fn bar_of_node(node: usize) -> usize {
    node / 2
}

/// Whether a face is bounded by three cables or contains a virtual edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaceKind {
    /// All three edges are cables.
    Cable,
    /// One edge joins the ends of two parallel bars.
    Virtual,
}

/// One of the 20 faces, identified by its label 1..=20.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Face(u8);

impl Face {
    /// The face with label `label` (1..=20), or `None`.
    pub fn from_label(label: u8) -> Option<Face> {
        (1..=FACE_COUNT as u8)
            .contains(&label)
            .then_some(Face(label))
    }

    /// The face whose corners are exactly these three nodes (any order), or `None`.
    pub fn from_nodes(nodes: [usize; 3]) -> Option<Face> {
        let mut sorted = nodes;
        sorted.sort_unstable();
        FACES
            .iter()
            .position(|f| *f == sorted)
            .map(|k| Face(k as u8 + 1))
    }

    /// All faces in label order.
    pub fn all() -> impl Iterator<Item = Face> {
        (1..=FACE_COUNT as u8).map(Face)
    }

    /// The label 1..=20.
    pub fn label(self) -> u8 {
        self.0
    }

    /// The sorted corner nodes.
    pub fn nodes(self) -> [usize; 3] {
        FACES[self.0 as usize - 1]
    }

    /// Cable face or virtual face.
    pub fn kind(self) -> FaceKind {
        let [a, b, c] = self.nodes();
        let is_virtual = |i: usize, j: usize| VIRTUAL_EDGES.contains(&[i.min(j), i.max(j)]);
        if is_virtual(a, b) || is_virtual(a, c) || is_virtual(b, c) {
            FaceKind::Virtual
        } else {
            FaceKind::Cable
        }
    }
}

impl std::fmt::Display for Face {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [a, b, c] = self.nodes();
        write!(f, "{} {{{a},{b},{c}}}", self.0)
    }
}

impl serde::Serialize for Face {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(self.0)
    }
}

impl<'de> serde::Deserialize<'de> for Face {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Face, D::Error> {
        let label = u8::deserialize(deserializer)?;
        Face::from_label(label)
            .ok_or_else(|| serde::de::Error::custom(format!("face label {label} is not in 1..=20")))
    }
}

/// Node positions of the symmetric form with strut length `l` and pair spacing `d`.
pub fn symmetric_nodes(l: f64, d: f64) -> [[f64; 3]; NODE_COUNT] {
    let (h, s) = (l / 2.0, d / 2.0);
    [
        [s, 0.0, h],
        [s, 0.0, -h],
        [-s, 0.0, h],
        [-s, 0.0, -h],
        [h, s, 0.0],
        [-h, s, 0.0],
        [h, -s, 0.0],
        [-h, -s, 0.0],
        [0.0, h, s],
        [0.0, -h, s],
        [0.0, h, -s],
        [0.0, -h, -s],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }

    fn pairs_at(x: &[[f64; 3]; NODE_COUNT], d: f64) -> Vec<[usize; 2]> {
        let mut out = Vec::new();
        for i in 0..NODE_COUNT {
            for j in i + 1..NODE_COUNT {
                if (dist(x[i], x[j]) - d).abs() < 1e-9 {
                    out.push([i, j]);
                }
            }
        }
        out
    }

    #[test]
    fn cables_virtual_edges_and_faces_follow_from_jessen_geometry() {
        let x = symmetric_nodes(1.0, 0.5);
        assert_eq!(pairs_at(&x, (3.0f64 / 8.0).sqrt()), CABLES.to_vec());
        assert_eq!(pairs_at(&x, 0.5), VIRTUAL_EDGES.to_vec());
        let mut edges: Vec<[usize; 2]> = CABLES.to_vec();
        edges.extend(VIRTUAL_EDGES);
        let adjacent = |i: usize, j: usize| edges.contains(&[i.min(j), i.max(j)]);
        let mut faces = Vec::new();
        for i in 0..NODE_COUNT {
            for j in i + 1..NODE_COUNT {
                for k in j + 1..NODE_COUNT {
                    if adjacent(i, j) && adjacent(i, k) && adjacent(j, k) {
                        faces.push([i, j, k]);
                    }
                }
            }
        }
        assert_eq!(faces, FACES.to_vec());
        let cable_faces = Face::all().filter(|f| f.kind() == FaceKind::Cable).count();
        assert_eq!(cable_faces, 8);
    }

    #[test]
    fn every_node_has_four_cables_to_the_other_bar_pairs() {
        for node in 0..NODE_COUNT {
            let partners: Vec<usize> = CABLES
                .iter()
                .filter_map(|&[a, b]| (a == node).then_some(b).or((b == node).then_some(a)))
                .collect();
            assert_eq!(partners.len(), 4, "node {node}");
            let pair = bar_of_node(node) / 2;
            assert!(partners.iter().all(|&p| bar_of_node(p) / 2 != pair));
        }
    }

    #[test]
    fn faces_round_trip_through_labels_and_nodes() {
        for face in Face::all() {
            let [a, b, c] = face.nodes();
            assert_eq!(Face::from_nodes([c, a, b]), Some(face));
            assert_eq!(Face::from_label(face.label()), Some(face));
        }
        assert_eq!(Face::from_label(0), None);
        assert_eq!(Face::from_label(21), None);
        assert_eq!(Face::from_nodes([0, 1, 2]), None);
        assert_eq!(Face::from_nodes([6, 9, 11]).map(Face::label), Some(19));
    }
}
