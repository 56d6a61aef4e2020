//! Where a shock search's pushes sent the loop, numbered as a catalogue: the source is #1 and
//! the destinations follow in ray order (a copy of the subject's catalogue gives its numbers
//! instead: each loop joins the entry it was filed in). What `mfprc study shock` writes to
//! `shock.csv`, `shock-attractors.csv`, `shock.json` and its figure.

use crate::catalog::Catalog;
use crate::shock::ShockSearch;

/// One attractor the pushes reached.
#[derive(Clone, Debug, PartialEq)]
pub struct ShockDestinationEntry {
    /// Its catalogue name (`diverged` for loops that diverged).
    pub label: String,
    /// `class_code` of its first loop (6 when that loop has no result).
    pub class_code: i64,
}

/// The numbered destinations of a search.
#[derive(Clone, Debug)]
pub struct ShockDestinations {
    /// The catalogue the loops were filed in (the subject's copy, or the search's own).
    pub catalog: Catalog,
    /// The source attractor's catalogue name.
    pub source_name: String,
    /// Each destination, in the order first reached.
    pub destinations: Vec<ShockDestinationEntry>,
    /// Each ray's destination (an index into `destinations`; None: it never left).
    pub ray_destination: Vec<Option<usize>>,
}

impl ShockSearch {
    /// Files the source and every ray's destination into `catalog` (None: a catalogue of this
    /// search alone) and numbers the destinations; `class_code(level, job)` is the class code
    /// of a level's loop (None: no result). None when the search recorded no level.
    pub fn number_destinations(
        &self,
        catalog: Option<Catalog>,
        class_code: impl Fn(usize, u64) -> Option<i64>,
    ) -> Option<ShockDestinations> {
        let mut catalog = catalog.unwrap_or_else(|| Catalog::new(self.tolerance));
        let source_id = catalog.add("level-0", 0, self.source.as_ref()?);
        let source_name = catalog
            .entry(source_id)
            .map(|e| e.name())
            .unwrap_or_default();
        let mut destinations: Vec<ShockDestinationEntry> = Vec::new();
        let mut ray_destination = Vec::with_capacity(self.brackets.len());
        for b in &self.brackets {
            let Some((level, job)) = b.destination_job else {
                ray_destination.push(None);
                continue;
            };
            let label = match &b.destination {
                Some(f) => {
                    let id = catalog.add(&format!("level-{level}"), job, f);
                    catalog.entry(id).map(|e| e.name()).unwrap_or_default()
                }
                None => "diverged".to_string(),
            };
            let k = match destinations.iter().position(|d| d.label == label) {
                Some(k) => k,
                None => {
                    destinations.push(ShockDestinationEntry {
                        label,
                        class_code: class_code(level, job).unwrap_or(6),
                    });
                    destinations.len() - 1
                }
            };
            ray_destination.push(Some(k));
        }
        Some(ShockDestinations {
            catalog,
            source_name,
            destinations,
            ray_destination,
        })
    }
}
