//! The phenotype of the genetic algorithm: the 16 Lissajous parameters of the target pair
//! (paper Eqs. targetA/targetB, Appendix B bounds), its validation and its gene-vector form.
//!
//! Gene order (what [`Phenotype::to_genes`], [`Phenotype::from_genes`] and
//! [`PhenotypeBounds::gene_bounds`] use), grouped by kind so that one bound covers a block:
//!
//! | genes | parameters |
//! | --- | --- |
//! | 0..4 | `a_1 .. a_4` (amplitudes) |
//! | 4..8 | `omega_1 .. omega_4` (angular frequencies, rad/s) |
//! | 8..12 | `phi_1 .. phi_4` (phases, rad) |
//! | 12..16 | `b_1 .. b_4` (offsets, centres of oscillation) |
//!
//! Channels 1 and 2 form `d_A`, channels 3 and 4 form `d_B`.

use std::f64::consts::PI;
use std::fmt;

use serde::{Deserialize, Serialize};

/// Number of genes (phenotype parameters): 4 kinds x 4 channels.
pub const GENE_COUNT: usize = 16;

/// The kind of a phenotype parameter; displayed with the paper's symbol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GeneKind {
    /// `a_i`: amplitude of the sinusoid.
    Amplitude,
    /// `omega_i`: angular frequency in rad/s.
    AngularFrequency,
    /// `phi_i`: phase in rad.
    Phase,
    /// `b_i`: offset (centre of oscillation).
    Offset,
}

impl GeneKind {
    /// The four kinds in gene order.
    pub const ALL: [GeneKind; 4] = [
        GeneKind::Amplitude,
        GeneKind::AngularFrequency,
        GeneKind::Phase,
        GeneKind::Offset,
    ];

    /// The paper's symbol: `a`, `omega`, `phi` or `b`.
    pub fn symbol(self) -> &'static str {
        match self {
            GeneKind::Amplitude => "a",
            GeneKind::AngularFrequency => "omega",
            GeneKind::Phase => "phi",
            GeneKind::Offset => "b",
        }
    }
}

/// One named phenotype parameter, e.g. `omega_3`; `channel` is the paper's 1-based `i` and must
/// be in `1..=4` ([`Gene::from_index`] only makes such genes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Gene {
    /// Which parameter family.
    pub kind: GeneKind,
    /// The paper's channel index `i`, 1..=4.
    pub channel: usize,
}

impl Gene {
    /// The gene at position `index` (0..16) of the gene vector, or `None` past the end.
    pub fn from_index(index: usize) -> Option<Gene> {
        (index < GENE_COUNT).then(|| Gene {
            kind: GeneKind::ALL[index / 4],
            channel: index % 4 + 1,
        })
    }

    /// Position of this gene in the gene vector: `4 * kind + (channel - 1)` (meaningful for
    /// `channel` in `1..=4`).
    pub fn index(self) -> usize {
        let kind = GeneKind::ALL
            .iter()
            .position(|k| *k == self.kind)
            .unwrap_or(0);
        4 * kind + self.channel.saturating_sub(1)
    }
}

impl fmt::Display for Gene {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}_{}", self.kind.symbol(), self.channel)
    }
}

/// Why a phenotype (or a gene vector) was rejected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PhenotypeError {
    /// A parameter is NaN or infinite.
    #[error("{gene} is not finite")]
    NotFinite {
        /// The offending parameter.
        gene: Gene,
    },
    /// A parameter lies outside its closed interval.
    #[error("{gene} = {value} is outside [{}, {}]", FourDigits(*.low), FourDigits(*.high))]
    OutOfBounds {
        /// The offending parameter.
        gene: Gene,
        /// Its value.
        value: f64,
        /// Lower bound (inclusive).
        low: f64,
        /// Upper bound (inclusive).
        high: f64,
    },
    /// A gene slice of the wrong length.
    #[error("gene vector has {0} values, expected 16")]
    WrongLength(usize),
}

/// Displays a bound with 4 significant digits and no trailing zeros (`6.283`, `125.7`, `0.01`),
/// so error messages stay readable for bounds like `2 pi`.
struct FourDigits(f64);

impl fmt::Display for FourDigits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let magnitude = x.abs().log10().floor() as i32;
        let decimals = (3 - magnitude).max(0) as usize;
        let text = format!("{x:.decimals$}");
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.')
        } else {
            &text
        };
        f.write_str(text)
    }
}

/// A closed interval `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interval {
    /// Smallest allowed value.
    pub low: f64,
    /// Largest allowed value.
    pub high: f64,
}

impl Interval {
    /// `[low, high]`.
    pub const fn new(low: f64, high: f64) -> Self {
        Interval { low, high }
    }

    /// `low <= x <= high` (false for NaN).
    pub fn contains(&self, x: f64) -> bool {
        self.low <= x && x <= self.high
    }
}

/// Sampling and validity ranges of the phenotype parameters.
///
/// `Default` is the paper's Appendix B: `a in [0.01, 0.3]`, `omega in [2 pi, 40 pi]` (1 to 20 Hz),
/// `phi in [0, 2 pi]`, `b in [0.4, 1.0]`, the same for all four channels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhenotypeBounds {
    /// Range of the amplitudes `a_i`.
    pub a: Interval,
    /// Range of the angular frequencies `omega_i` (rad/s).
    pub omega: Interval,
    /// Range of the phases `phi_i` (rad).
    pub phi: Interval,
    /// Range of the offsets `b_i`.
    pub b: Interval,
}

impl Default for PhenotypeBounds {
    fn default() -> Self {
        PhenotypeBounds {
            a: Interval::new(0.01, 0.3),
            omega: Interval::new(2.0 * PI, 40.0 * PI),
            phi: Interval::new(0.0, 2.0 * PI),
            b: Interval::new(0.4, 1.0),
        }
    }
}

impl PhenotypeBounds {
    /// The interval of one parameter kind.
    pub fn interval(&self, kind: GeneKind) -> Interval {
        match kind {
            GeneKind::Amplitude => self.a,
            GeneKind::AngularFrequency => self.omega,
            GeneKind::Phase => self.phi,
            GeneKind::Offset => self.b,
        }
    }

    /// Lower and upper bounds per gene, in gene order (see the module docs), for the optimiser.
    pub fn gene_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (0..GENE_COUNT)
            .filter_map(Gene::from_index)
            .map(|g| {
                let iv = self.interval(g.kind);
                (iv.low, iv.high)
            })
            .unzip()
    }
}

/// The 16 Lissajous parameters of one phenotype: `d_A` uses channels 1, 2 (array indices 0, 1),
/// `d_B` channels 3, 4 (indices 2, 3); `d_i(t) = a_i sin(omega_i t + phi_i) + b_i` with `t` in
/// seconds. Serialised as `{"a": [..], "omega": [..], "phi": [..], "b": [..]}` like the
/// reference's `PHENOTYPE` dict.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phenotype {
    /// Amplitudes `a_1..a_4`.
    pub a: [f64; 4],
    /// Angular frequencies `omega_1..omega_4` in rad/s.
    pub omega: [f64; 4],
    /// Phases `phi_1..phi_4` in rad.
    pub phi: [f64; 4],
    /// Offsets `b_1..b_4`.
    pub b: [f64; 4],
}

impl Phenotype {
    /// The paper's Table 1 phenotype (Generation 73), the one the reference results use (named
    /// `table2` for the results folder and subject name it has always had).
    pub fn table2() -> Self {
        Phenotype {
            a: [0.2563, 0.2264, 0.2626, 0.01001],
            omega: [42.73, 45.24, 48.82, 103.7],
            phi: [0.4945, 4.214, 3.666, 0.01529],
            b: [0.4467, 0.6040, 0.9200, 0.7480],
        }
    }

    /// The value of one named parameter.
    ///
    /// # Panics
    ///
    /// If `gene.channel` is not in `1..=4`.
    pub fn get(&self, gene: Gene) -> f64 {
        let i = gene.channel - 1;
        match gene.kind {
            GeneKind::Amplitude => self.a[i],
            GeneKind::AngularFrequency => self.omega[i],
            GeneKind::Phase => self.phi[i],
            GeneKind::Offset => self.b[i],
        }
    }

    /// Gene vector in the documented order `a1..a4, omega1..4, phi1..4, b1..4`.
    pub fn to_genes(&self) -> [f64; GENE_COUNT] {
        let mut genes = [0.0; GENE_COUNT];
        for (block, values) in [self.a, self.omega, self.phi, self.b].iter().enumerate() {
            genes[4 * block..4 * block + 4].copy_from_slice(values);
        }
        genes
    }

    /// Inverse of [`Phenotype::to_genes`]; does not validate.
    pub fn from_genes(genes: &[f64; GENE_COUNT]) -> Self {
        let block = |k: usize| -> [f64; 4] {
            [
                genes[4 * k],
                genes[4 * k + 1],
                genes[4 * k + 2],
                genes[4 * k + 3],
            ]
        };
        Phenotype {
            a: block(0),
            omega: block(1),
            phi: block(2),
            b: block(3),
        }
    }

    /// [`Phenotype::from_genes`] for a slice (e.g. an optimiser's `Vec<f64>`).
    pub fn try_from_gene_slice(genes: &[f64]) -> Result<Self, PhenotypeError> {
        let genes: &[f64; GENE_COUNT] = genes
            .try_into()
            .map_err(|_| PhenotypeError::WrongLength(genes.len()))?;
        Ok(Self::from_genes(genes))
    }

    /// Checks every parameter is finite and inside `bounds` (closed intervals), reporting the
    /// first offending one in gene order.
    pub fn validate(&self, bounds: &PhenotypeBounds) -> Result<(), PhenotypeError> {
        for gene in (0..GENE_COUNT).filter_map(Gene::from_index) {
            let value = self.get(gene);
            if !value.is_finite() {
                return Err(PhenotypeError::NotFinite { gene });
            }
            let iv = bounds.interval(gene.kind);
            if !iv.contains(value) {
                return Err(PhenotypeError::OutOfBounds {
                    gene,
                    value,
                    low: iv.low,
                    high: iv.high,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_is_within_default_bounds() {
        Phenotype::table2()
            .validate(&PhenotypeBounds::default())
            .unwrap();
    }

    #[test]
    fn out_of_bounds_error_names_the_field() {
        let mut p = Phenotype::table2();
        p.omega[2] = 200.0;
        let err = p.validate(&PhenotypeBounds::default()).unwrap_err();
        assert_eq!(err.to_string(), "omega_3 = 200 is outside [6.283, 125.7]");
        assert!(matches!(err, PhenotypeError::OutOfBounds { gene, .. } if gene.index() == 6));
    }

    #[test]
    fn other_fields_are_named_too() {
        let bounds = PhenotypeBounds::default();
        let mut p = Phenotype::table2();
        p.a[0] = f64::NAN;
        assert_eq!(
            p.validate(&bounds).unwrap_err().to_string(),
            "a_1 is not finite"
        );
        let mut p = Phenotype::table2();
        p.b[3] = 0.25;
        assert_eq!(
            p.validate(&bounds).unwrap_err().to_string(),
            "b_4 = 0.25 is outside [0.4, 1]"
        );
        let mut p = Phenotype::table2();
        p.phi[1] = -0.5;
        assert_eq!(
            p.validate(&bounds).unwrap_err().to_string(),
            "phi_2 = -0.5 is outside [0, 6.283]"
        );
        let mut p = Phenotype::table2();
        p.a[2] = f64::INFINITY;
        assert_eq!(
            p.validate(&bounds).unwrap_err().to_string(),
            "a_3 is not finite"
        );
        let mut p = Phenotype::table2();
        p.a[1] = 0.5;
        assert_eq!(
            p.validate(&bounds).unwrap_err().to_string(),
            "a_2 = 0.5 is outside [0.01, 0.3]"
        );
    }

    #[test]
    fn bounds_are_inclusive() {
        let bounds = PhenotypeBounds::default();
        let (low, high) = bounds.gene_bounds();
        Phenotype::try_from_gene_slice(&low)
            .unwrap()
            .validate(&bounds)
            .unwrap();
        Phenotype::try_from_gene_slice(&high)
            .unwrap()
            .validate(&bounds)
            .unwrap();
    }

    #[test]
    fn gene_order_and_bounds() {
        let p = Phenotype::table2();
        let g = p.to_genes();
        assert_eq!(g[0], 0.2563);
        assert_eq!(g[7], 103.7);
        assert_eq!(g[11], 0.01529);
        assert_eq!(g[15], 0.7480);
        assert_eq!(Phenotype::from_genes(&g), p);
        let (low, high) = PhenotypeBounds::default().gene_bounds();
        assert_eq!(low.len(), GENE_COUNT);
        assert_eq!(high.len(), GENE_COUNT);
        assert_eq!((low[0], high[3]), (0.01, 0.3));
        assert_eq!((low[4], high[7]), (2.0 * PI, 40.0 * PI));
        assert_eq!((low[8], high[11]), (0.0, 2.0 * PI));
        assert_eq!((low[12], high[15]), (0.4, 1.0));
        for i in 0..GENE_COUNT {
            assert_eq!(Gene::from_index(i).unwrap().index(), i);
        }
        assert_eq!(Gene::from_index(16), None);
        assert_eq!(Gene::from_index(13).unwrap().to_string(), "b_2");
    }

    #[test]
    fn wrong_length_gene_slice() {
        assert_eq!(
            Phenotype::try_from_gene_slice(&[0.0; 15])
                .unwrap_err()
                .to_string(),
            "gene vector has 15 values, expected 16"
        );
    }

    #[test]
    fn serde_round_trip_uses_paper_symbols() {
        let p = Phenotype::table2();
        let json = serde_json::to_string(&p).unwrap();
        assert!(json.starts_with("{\"a\":[0.2563,"));
        assert!(json.contains("\"omega\":[42.73,45.24,48.82,103.7]"));
        assert_eq!(serde_json::from_str::<Phenotype>(&json).unwrap(), p);
    }

    proptest::proptest! {
        #[test]
        fn genes_round_trip(genes in proptest::array::uniform16(-1e3f64..1e3)) {
            proptest::prop_assert_eq!(Phenotype::from_genes(&genes).to_genes(), genes);
        }
    }
}
