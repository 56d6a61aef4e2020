//! The genome of a plan: its free targets' genes, grouped by kind like the phenotype's, their
//! bounds, and the targets (or the targets by name) a genome stands for.

use std::collections::BTreeMap;

use super::format::{PlanError, TargetGenes, TrainingPlan};
use crate::phenotype::{GeneKind, PhenotypeBounds};
use crate::target::Target;

impl TrainingPlan {
    /// Targets whose genes come from the genome, as positions.
    pub fn free_targets(&self) -> Vec<usize> {
        (0..self.targets.len())
            .filter(|&k| self.targets[k].fixed.is_none())
            .collect()
    }

    /// Length of the genome: 8 genes per free target.
    pub fn gene_count(&self) -> usize {
        8 * self.free_targets().len()
    }

    /// Gene bounds for the optimiser. The genome is grouped by kind like the phenotype's
    /// (`a` of every free channel, then `omega`, `phi`, `b`), channels in free-target order,
    /// so the paper's plan has exactly the phenotype's 16 genes in their order.
    pub fn gene_bounds(&self, bounds: &PhenotypeBounds) -> (Vec<f64>, Vec<f64>) {
        let channels = 2 * self.free_targets().len();
        GeneKind::ALL
            .iter()
            .flat_map(|&kind| {
                let iv = bounds.interval(kind);
                std::iter::repeat_n((iv.low, iv.high), channels)
            })
            .unzip()
    }

    /// The K target signals for `genes` (the free targets' genes, [`TrainingPlan::gene_bounds`]
    /// order). Free genes must be finite and within `bounds`; the error names the target,
    /// the parameter and the channel.
    pub fn targets_for(
        &self,
        genes: &[f64],
        bounds: &PhenotypeBounds,
    ) -> Result<Vec<Target>, PlanError> {
        let free = self.free_targets();
        let channels = 2 * free.len();
        if genes.len() != 4 * channels {
            return Err(PlanError::new(
                "genes",
                format!(
                    "has {} values; the plan's {} free targets need {}",
                    genes.len(),
                    free.len(),
                    4 * channels
                ),
            ));
        }
        let mut targets: Vec<Option<Target>> = self
            .targets
            .iter()
            .map(|t| t.fixed.map(|g| g.target()))
            .collect();
        for (j, &k) in free.iter().enumerate() {
            let mut g = TargetGenes {
                a: [0.0; 2],
                omega: [0.0; 2],
                phi: [0.0; 2],
                b: [0.0; 2],
            };
            for (block, kind) in GeneKind::ALL.iter().enumerate() {
                let iv = bounds.interval(*kind);
                let values = match kind {
                    GeneKind::Amplitude => &mut g.a,
                    GeneKind::AngularFrequency => &mut g.omega,
                    GeneKind::Phase => &mut g.phi,
                    GeneKind::Offset => &mut g.b,
                };
                for (c, value) in values.iter_mut().enumerate() {
                    let x = genes[block * channels + 2 * j + c];
                    if !iv.contains(x) {
                        return Err(PlanError::new(
                            format!("targets[{k}].{}[{c}]", kind.symbol()),
                            format!(
                                "of target {} = {x} is outside [{:.4}, {:.4}]",
                                self.targets[k].name, iv.low, iv.high
                            ),
                        ));
                    }
                    *value = x;
                }
            }
            targets[k] = Some(g.target());
        }
        Ok(targets
            .into_iter()
            .map(|t| t.expect("every target fixed or free"))
            .collect())
    }

    /// The genome of targets given as genes, in [`TrainingPlan::gene_bounds`] order (the
    /// inverse of [`TrainingPlan::targets_for`] on the free targets).
    pub fn genome_of(&self, free_genes: &[TargetGenes]) -> Vec<f64> {
        let channels = 2 * free_genes.len();
        let mut genome = vec![0.0; 4 * channels];
        for (block, kind) in GeneKind::ALL.iter().enumerate() {
            for (j, g) in free_genes.iter().enumerate() {
                let values = g.kind(*kind);
                genome[block * channels + 2 * j] = values[0];
                genome[block * channels + 2 * j + 1] = values[1];
            }
        }
        genome
    }

    /// The free targets' genes by target name (what a phenotype file of a plan holds), or
    /// None when `genes` is not the plan's genome length.
    pub fn named_genes(&self, genes: &[f64]) -> Option<BTreeMap<String, TargetGenes>> {
        let free = self.free_targets();
        let channels = 2 * free.len();
        (genes.len() == 4 * channels).then(|| {
            free.iter()
                .enumerate()
                .map(|(j, &k)| {
                    let pair = |block: usize| {
                        [
                            genes[block * channels + 2 * j],
                            genes[block * channels + 2 * j + 1],
                        ]
                    };
                    let g = TargetGenes {
                        a: pair(0),
                        omega: pair(1),
                        phi: pair(2),
                        b: pair(3),
                    };
                    (self.targets[k].name.clone(), g)
                })
                .collect()
        })
    }

    /// The genome of free targets given by name ([`TrainingPlan::named_genes`]'s inverse):
    /// every free target must be named, and nothing else.
    pub fn genome_from_named(
        &self,
        named: &BTreeMap<String, TargetGenes>,
    ) -> Result<Vec<f64>, PlanError> {
        if let Some(extra) = named.keys().find(|n| {
            self.target_index(n)
                .is_none_or(|k| self.targets[k].fixed.is_some())
        }) {
            return Err(PlanError::new(
                extra.clone(),
                "is not a free target of the plan",
            ));
        }
        let genes = self
            .free_targets()
            .iter()
            .map(|&k| {
                let name = &self.targets[k].name;
                named.get(name).copied().ok_or_else(|| {
                    PlanError::new(
                        name.clone(),
                        "is a free target of the plan and has no genes",
                    )
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(self.genome_of(&genes))
    }
}
