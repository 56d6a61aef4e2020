//! The result cache: evaluation outcomes by cache key, bounded to a number of entries and
//! evicting the least recently used (a lookup or an insert counts as a use).
//!
//! Eviction never changes a result, only whether an identical phenotype is evaluated again:
//! evaluations are deterministic, so a re-evaluated candidate gets the same outcome.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use mfprc_nsga2::Outcome;
use mfprc_runs::{CacheKey, EvaluationRecord};

#[derive(Clone, Debug)]
pub(crate) struct Cached {
    pub(crate) outcome: Outcome,
    pub(crate) failure: Option<String>,
    /// The evaluation's diagnostics, so that a cached answer shows what the evaluation showed.
    pub(crate) diagnostics: Arc<str>,
}

impl Cached {
    pub(crate) fn of(record: &EvaluationRecord) -> Cached {
        Cached {
            outcome: record.outcome.clone(),
            failure: record.failure.clone(),
            diagnostics: Arc::from(record.diagnostics_json.as_str()),
        }
    }
}

#[derive(Debug)]
pub(crate) struct ResultCache {
    capacity: usize,
    entries: HashMap<CacheKey, (Cached, u64)>,
    /// Use stamp -> key, oldest first.
    order: BTreeMap<u64, CacheKey>,
    clock: u64,
    /// Stamps of rows loaded at start-up count down from [`WARM_BASE`]: below any live use.
    warm: u64,
}

const WARM_BASE: u64 = 1 << 62;

impl ResultCache {
    /// A cache of at most `capacity` entries (0: caches nothing).
    pub(crate) fn new(capacity: usize) -> ResultCache {
        ResultCache {
            capacity,
            entries: HashMap::new(),
            order: BTreeMap::new(),
            clock: WARM_BASE,
            warm: WARM_BASE,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.entries.len()
    }

    fn touch(&mut self, key: &CacheKey) {
        self.clock += 1;
        if let Some((_, stamp)) = self.entries.get_mut(key) {
            self.order.remove(stamp);
            *stamp = self.clock;
            self.order.insert(self.clock, *key);
        }
    }

    /// The entry for `key` (marking it used).
    pub(crate) fn get(&mut self, key: &CacheKey) -> Option<Cached> {
        if !self.entries.contains_key(key) {
            return None;
        }
        self.touch(key);
        self.entries.get(key).map(|(c, _)| c.clone())
    }

    /// Inserts or replaces `key`, evicting the least recently used entry when full.
    pub(crate) fn insert(&mut self, key: CacheKey, value: Cached) {
        if self.capacity == 0 {
            return;
        }
        if let Some((slot, _)) = self.entries.get_mut(&key) {
            *slot = value;
            self.touch(&key);
            return;
        }
        while self.entries.len() >= self.capacity {
            let Some((_, oldest)) = self.order.pop_first() else {
                break;
            };
            self.entries.remove(&oldest);
        }
        self.clock += 1;
        self.entries.insert(key, (value, self.clock));
        self.order.insert(self.clock, key);
    }

    /// Inserts `key` only if it is absent (warming the cache at start-up, newest first).
    pub(crate) fn insert_if_absent(&mut self, key: CacheKey, value: impl FnOnce() -> Cached) {
        if self.entries.len() < self.capacity && !self.entries.contains_key(&key) {
            // Older rows come later at start-up: they rank as less recently used.
            self.warm -= 1;
            let stamp = self.warm;
            self.entries.insert(key, (value(), stamp));
            self.order.insert(stamp, key);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mfprc_nsga2::Outcome;
    use std::sync::Arc;

    fn cached(x: f64) -> Cached {
        Cached {
            outcome: Outcome::Objectives(vec![x]),
            failure: None,
            diagnostics: Arc::from(""),
        }
    }

    #[test]
    fn evicts_the_least_recently_used() {
        let mut c = ResultCache::new(2);
        let (a, b, d) = (CacheKey([1; 32]), CacheKey([2; 32]), CacheKey([3; 32]));
        c.insert(a, cached(1.0));
        c.insert(b, cached(2.0));
        assert!(c.get(&a).is_some(), "a is now the most recent");
        c.insert(d, cached(3.0));
        assert_eq!(c.len(), 2);
        assert!(c.get(&b).is_none(), "b was the least recently used");
        assert!(c.get(&a).is_some() && c.get(&d).is_some());
    }

    #[test]
    fn warm_up_keeps_the_newest_rows_and_ranks_them_below_live_uses() {
        let mut c = ResultCache::new(2);
        let keys: Vec<CacheKey> = (0..3).map(|i| CacheKey([i; 32])).collect();
        for (i, k) in keys.iter().enumerate() {
            c.insert_if_absent(*k, || cached(i as f64));
        }
        assert_eq!(c.len(), 2, "the third (oldest) row does not fit");
        assert!(c.get(&keys[2]).is_none());
        c.insert(CacheKey([9; 32]), cached(9.0));
        assert!(c.get(&keys[1]).is_none(), "the older warm row goes first");
        assert!(c.get(&keys[0]).is_some());
    }
}
