//! A trained subject as it travels between processes: its bytes and their id, not decoded.

use mfprc_attractor::SubjectId;

/// A subject as it travels: its bytes and their id. Wrapping does not decode them (a worker
/// decodes each subject once per thread); `StudyRun::new` checks them at submission.
#[derive(Clone, PartialEq, Eq)]
pub struct EncodedSubject {
    /// `mfprc_attractor::Subject::encode`'s bytes.
    pub bytes: Vec<u8>,
    /// Their SHA-256.
    pub id: SubjectId,
}

impl std::fmt::Debug for EncodedSubject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "EncodedSubject({:?}, {} bytes)",
            self.id,
            self.bytes.len()
        )
    }
}

impl EncodedSubject {
    /// Wraps a subject's bytes (unchecked).
    pub fn new(bytes: Vec<u8>) -> EncodedSubject {
        EncodedSubject {
            id: SubjectId::of(&bytes),
            bytes,
        }
    }
}
