//! The subjects this worker holds: a study's jobs name their subject by SHA-256, and the
//! worker fetches its bytes from the coordinator once (`WorkerHub.GetSubject`), checks their
//! hash, and keeps them for the study's other jobs.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use mfprc_proto::convert::subject_reference;
use mfprc_proto::{WorkerHubClient, pb};
use mfprc_runs::{EncodedSubject, SubjectId};

/// Subjects kept (a worker serves a few studies at once; each subject is at most 4 MiB).
pub const SUBJECTS_KEPT: usize = 4;

/// The last [`SUBJECTS_KEPT`] subjects fetched, oldest first; shared by a worker's sessions,
/// so a reconnect does not fetch again.
#[derive(Debug, Default)]
pub struct SubjectCache {
    kept: Mutex<VecDeque<Arc<EncodedSubject>>>,
}

impl SubjectCache {
    fn get(&self, id: &SubjectId) -> Option<Arc<EncodedSubject>> {
        let kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.iter().find(|s| s.id == *id).cloned()
    }

    fn insert(&self, subject: Arc<EncodedSubject>) {
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        if kept.iter().any(|s| s.id == subject.id) {
            return;
        }
        if kept.len() == SUBJECTS_KEPT {
            kept.pop_front();
        }
        kept.push_back(subject);
    }

    /// The subject `job` names by reference (`Ok(None)` when it names none): from the cache,
    /// or fetched and checked. `fetched` is called once per fetch. An error says why the job
    /// cannot be run (it is reported unsupported, bounded by the coordinator's attempts).
    pub async fn resolve(
        &self,
        job: &pb::Job,
        client: &WorkerHubClient,
        worker_id: &str,
        fetched: impl FnOnce(),
    ) -> Result<Option<Arc<EncodedSubject>>, String> {
        let Some(id) = subject_reference(job).map_err(|e| e.to_string())? else {
            return Ok(None);
        };
        if let Some(subject) = self.get(&id) {
            return Ok(Some(subject));
        }
        let bytes = client
            .clone()
            .get_subject(pb::GetSubjectRequest {
                worker_id: worker_id.to_string(),
                subject_sha256: id.0.to_vec(),
            })
            .await
            .map_err(|s| format!("fetching the subject {}: {}", id.to_hex(), s.message()))?
            .into_inner()
            .subject;
        let subject = Arc::new(EncodedSubject::new(bytes));
        if subject.id != id {
            return Err(format!(
                "the coordinator answered other bytes for the subject {}",
                id.to_hex()
            ));
        }
        fetched();
        self.insert(subject.clone());
        Ok(Some(subject))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_last_few_subjects() {
        let cache = SubjectCache::default();
        let subjects: Vec<_> = (0..=SUBJECTS_KEPT as u8)
            .map(|i| Arc::new(EncodedSubject::new(vec![i; 10])))
            .collect();
        for s in &subjects {
            cache.insert(s.clone());
            cache.insert(s.clone());
        }
        assert!(cache.get(&subjects[0].id).is_none(), "the oldest went");
        for s in &subjects[1..] {
            assert_eq!(cache.get(&s.id).as_deref(), Some(&**s));
        }
    }
}
