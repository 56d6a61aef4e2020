//! The protobuf targets of `tests/fuzz.rs`: every request of the coordinator's two services,
//! handled by an in-process driver on an in-memory store, and every answer a worker takes
//! from a coordinator (its jobs, converted, subject-checked and run where cheap).

use std::sync::Arc;

use mfprc_coordinator::core::Core;
use mfprc_coordinator::driver::Driver;
use mfprc_coordinator::service::{ClientService, WorkerService};
use mfprc_coordinator::{CoreConfig, Store};
use mfprc_proto::convert::{job_from_pb, subject_reference};
use mfprc_proto::pb;
use mfprc_proto::pb::coordinator_server::Coordinator as _;
use mfprc_proto::pb::worker_hub_server::WorkerHub as _;
use mfprc_runs::{EncodedSubject, Job};
use prost::Message;
use tonic::{Code, Request};

use super::*;

/// A coordinator's services on a driver thread and an in-memory store, with one registered
/// worker holding a lease of one running run, so requests can name real ids.
struct InProcess {
    _driver: Driver,
    client: ClientService,
    hub: WorkerService,
    worker_id: String,
    run_id: u64,
    leases: Vec<u64>,
}

impl InProcess {
    async fn start() -> InProcess {
        let config = CoreConfig {
            lease_timeout: Duration::from_secs(10),
            heartbeat_interval: Duration::from_secs(2),
            max_attempts: 3,
            result_cache: true,
            cache_entries: 64,
        };
        let store = Store::open_in_memory().expect("an in-memory store");
        let (driver, handle) = Driver::start(Core::new(config, 1), store);
        let (client, hub) = (
            ClientService::new(handle.clone()),
            WorkerService::new(handle),
        );
        let worker_id = hub
            .register(Request::new(pb::RegisterRequest {
                name: "fuzz".into(),
                capacity: 4,
                version: String::new(),
                evaluator_id: mfprc_runs::EVALUATOR_ID.into(),
            }))
            .await
            .expect("registers")
            .into_inner()
            .worker_id;
        let run_id = client
            .submit_run(Request::new(pb::SubmitRunRequest {
                spec_toml: test_problem_seed(),
                ..Default::default()
            }))
            .await
            .expect("the seed is valid")
            .into_inner()
            .run
            .expect("a run")
            .run_id;
        let leases = hub
            .acquire_work(Request::new(pb::AcquireWorkRequest {
                worker_id: worker_id.clone(),
                max_jobs: 2,
                wait_ms: 0,
            }))
            .await
            .expect("leases")
            .into_inner()
            .items
            .iter()
            .map(|i| i.lease_id)
            .collect();
        InProcess {
            _driver: driver,
            client,
            hub,
            worker_id,
            run_id,
            leases,
        }
    }
}

/// An id a request names: the harness's own, a small one, or any.
#[derive(Clone, Debug)]
enum Id {
    Known,
    Small(u64),
    Any(u64),
}

fn id() -> impl Strategy<Value = Id> {
    prop_oneof![
        2 => Just(Id::Known),
        1 => (0u64..4).prop_map(Id::Small),
        1 => any::<u64>().prop_map(Id::Any),
    ]
}

#[derive(Clone, Debug)]
enum WorkerName {
    Known,
    Text(String),
}

fn worker_name() -> impl Strategy<Value = WorkerName> {
    prop_oneof![
        3 => Just(WorkerName::Known),
        1 => any::<String>().prop_map(WorkerName::Text),
    ]
}

/// One request to either service, with the ids it names still to be resolved.
#[derive(Clone, Debug)]
enum Call {
    Submit(String, Vec<u8>, String),
    GetRun(Id),
    ListRuns,
    Watch(Id),
    Cancel(Id),
    Results(Id, bool),
    Delete(Id),
    Register(pb::RegisterRequest),
    Acquire(WorkerName, u32, u32),
    Heartbeat(WorkerName, Vec<Id>),
    Report(WorkerName, Id, Option<pb::JobResult>),
    Release(WorkerName, Vec<Id>),
    Deregister(WorkerName),
    GetSubject(WorkerName, Vec<u8>),
    /// Bytes decoded as the n-th request type (what a peer could send on the wire).
    Raw(u8, Vec<u8>),
}

fn job_result() -> impl Strategy<Value = pb::JobResult> {
    (
        prop::collection::vec(any::<f64>(), 0..6),
        any::<String>(),
        any::<f64>(),
        any::<String>(),
        any::<bool>(),
    )
        .prop_map(
            |(objectives, failure, duration_s, diagnostics_json, unsupported)| pb::JobResult {
                objectives,
                failure,
                duration_s,
                diagnostics_json,
                unsupported,
            },
        )
}

fn call(subject: Vec<u8>) -> impl Strategy<Value = Call> {
    let subject_id = SubjectId::of(&subject);
    let mut seeds = evolution_seeds();
    seeds.extend(study_seeds(&subject_id));
    let subjects = prop_oneof![
        2 => Just(Vec::new()),
        2 => Just(subject.clone()),
        1 => bytes_input(subject.clone()),
    ];
    let capacity = prop_oneof![
        any::<u32>(),
        prop::sample::select(vec![0u32, 1, 4096, 4097, u32::MAX])
    ];
    let evaluator = prop_oneof![
        3 => Just(mfprc_runs::EVALUATOR_ID.to_string()),
        1 => any::<String>(),
    ];
    let register = (any::<String>(), capacity, any::<String>(), evaluator).prop_map(
        |(name, capacity, version, evaluator_id)| pb::RegisterRequest {
            name,
            capacity,
            version,
            evaluator_id,
        },
    );
    let sha = prop_oneof![
        2 => Just(subject_id.0.to_vec()),
        1 => prop::collection::vec(any::<u8>(), 0..40),
    ];
    let wait = prop_oneof![3 => Just(0u32), 1 => any::<u32>()];
    prop_oneof![
        4 => (text_input(seeds), subjects, prop_oneof![Just(String::new()), any::<String>()])
            .prop_map(|(t, s, k)| Call::Submit(t, s, k)),
        1 => id().prop_map(Call::GetRun),
        1 => Just(Call::ListRuns),
        1 => id().prop_map(Call::Watch),
        1 => id().prop_map(Call::Cancel),
        1 => (id(), any::<bool>()).prop_map(|(i, e)| Call::Results(i, e)),
        1 => id().prop_map(Call::Delete),
        1 => register.prop_map(Call::Register),
        1 => (worker_name(), any::<u32>(), wait).prop_map(|(w, m, t)| Call::Acquire(w, m, t)),
        1 => (worker_name(), prop::collection::vec(id(), 0..8)).prop_map(|(w, l)| Call::Heartbeat(w, l)),
        2 => (worker_name(), id(), prop::option::of(job_result())).prop_map(|(w, l, r)| Call::Report(w, l, r)),
        1 => (worker_name(), prop::collection::vec(id(), 0..8)).prop_map(|(w, l)| Call::Release(w, l)),
        1 => worker_name().prop_map(Call::Deregister),
        1 => (worker_name(), sha).prop_map(|(w, s)| Call::GetSubject(w, s)),
        2 => (0u8..14, prop::collection::vec(any::<u8>(), 0..128)).prop_map(|(k, b)| Call::Raw(k, b)),
    ]
}

/// Statuses a request may end with: a refusal, never an internal error or a panic's.
fn refused_cleanly(s: &tonic::Status) -> bool {
    !matches!(s.code(), Code::Internal | Code::Unknown)
}

impl InProcess {
    fn run_id(&self, id: &Id) -> u64 {
        match id {
            Id::Known => self.run_id,
            Id::Small(n) | Id::Any(n) => *n,
        }
    }

    fn lease(&self, id: &Id) -> u64 {
        match id {
            Id::Known => self.leases.first().copied().unwrap_or(1),
            Id::Small(n) | Id::Any(n) => *n,
        }
    }

    fn worker(&self, w: &WorkerName) -> String {
        match w {
            WorkerName::Known => self.worker_id.clone(),
            WorkerName::Text(t) => t.clone(),
        }
    }

    /// Sends one request: `Ok(true)` answered, `Ok(false)` refused with a proper status;
    /// `Err` names a status that should not happen.
    async fn send(&self, call: Call) -> Result<bool, String> {
        macro_rules! check {
            ($e:expr) => {
                match $e.await {
                    Ok(_) => Ok(true),
                    Err(s) if refused_cleanly(&s) => Ok(false),
                    Err(s) => Err(format!("{:?}: {}", s.code(), s.message())),
                }
            };
        }
        let (c, h) = (&self.client, &self.hub);
        match call {
            Call::Submit(spec_toml, subject, request_id) => {
                check!(c.submit_run(Request::new(pb::SubmitRunRequest {
                    spec_toml,
                    subject,
                    request_id,
                })))
            }
            Call::GetRun(i) => check!(c.get_run(Request::new(pb::GetRunRequest {
                run_id: self.run_id(&i)
            }))),
            Call::ListRuns => check!(c.list_runs(Request::new(pb::ListRunsRequest {}))),
            Call::Watch(i) => {
                let r = c
                    .watch_run(Request::new(pb::WatchRunRequest {
                        run_id: self.run_id(&i),
                    }))
                    .await;
                match r {
                    Ok(stream) => {
                        // The snapshot comes first, at once.
                        let mut stream = stream.into_inner();
                        let first = tokio::time::timeout(
                            Duration::from_secs(5),
                            tokio_stream::StreamExt::next(&mut stream),
                        )
                        .await;
                        match first {
                            Ok(Some(Ok(_))) => Ok(true),
                            other => Err(format!("no snapshot: {other:?}")),
                        }
                    }
                    Err(s) if refused_cleanly(&s) => Ok(false),
                    Err(s) => Err(format!("{:?}: {}", s.code(), s.message())),
                }
            }
            Call::Cancel(i) => check!(c.cancel_run(Request::new(pb::CancelRunRequest {
                run_id: self.run_id(&i)
            }))),
            Call::Results(i, include_evaluations) => {
                check!(c.get_results(Request::new(pb::GetResultsRequest {
                    run_id: self.run_id(&i),
                    include_evaluations
                })))
            }
            Call::Delete(i) => check!(c.delete_run(Request::new(pb::DeleteRunRequest {
                run_id: self.run_id(&i)
            }))),
            Call::Register(r) => check!(h.register(Request::new(r))),
            Call::Acquire(w, max_jobs, wait_ms) => {
                let request = pb::AcquireWorkRequest {
                    worker_id: self.worker(&w),
                    max_jobs,
                    wait_ms,
                };
                // A long poll may wait for work (at most 30 s): stop listening after a moment.
                let poll = h.acquire_work(Request::new(request));
                match tokio::time::timeout(Duration::from_millis(50), poll).await {
                    Err(_) if wait_ms > 0 => Ok(true),
                    Err(_) => Err("an acquire without a wait did not answer".into()),
                    Ok(Ok(_)) => Ok(true),
                    Ok(Err(s)) if refused_cleanly(&s) => Ok(false),
                    Ok(Err(s)) => Err(format!("{:?}: {}", s.code(), s.message())),
                }
            }
            Call::Heartbeat(w, leases) => check!(h.heartbeat(Request::new(pb::HeartbeatRequest {
                worker_id: self.worker(&w),
                lease_ids: leases.iter().map(|l| self.lease(l)).collect(),
            }))),
            Call::Report(w, l, result) => {
                check!(h.report_result(Request::new(pb::ReportResultRequest {
                    worker_id: self.worker(&w),
                    lease_id: self.lease(&l),
                    result,
                })))
            }
            Call::Release(w, leases) => {
                check!(h.release_work(Request::new(pb::ReleaseWorkRequest {
                    worker_id: self.worker(&w),
                    lease_ids: leases.iter().map(|l| self.lease(l)).collect(),
                })))
            }
            Call::Deregister(w) => check!(h.deregister(Request::new(pb::DeregisterRequest {
                worker_id: self.worker(&w)
            }))),
            Call::GetSubject(w, subject_sha256) => {
                check!(h.get_subject(Request::new(pb::GetSubjectRequest {
                    worker_id: self.worker(&w),
                    subject_sha256,
                })))
            }
            Call::Raw(kind, bytes) => match decode_request(kind, &bytes) {
                Some(call) => Box::pin(self.send(call)).await,
                None => Ok(false),
            },
        }
    }
}

/// Bytes as the `kind`-th request message, when they decode as one.
fn decode_request(kind: u8, b: &[u8]) -> Option<Call> {
    let any = |n: u64| Id::Any(n);
    let worker = |w: String| WorkerName::Text(w);
    Some(match kind {
        0 => {
            let r = pb::SubmitRunRequest::decode(b).ok()?;
            Call::Submit(r.spec_toml, r.subject, r.request_id)
        }
        1 => Call::GetRun(any(pb::GetRunRequest::decode(b).ok()?.run_id)),
        2 => {
            pb::ListRunsRequest::decode(b).ok()?;
            Call::ListRuns
        }
        3 => Call::Watch(any(pb::WatchRunRequest::decode(b).ok()?.run_id)),
        4 => Call::Cancel(any(pb::CancelRunRequest::decode(b).ok()?.run_id)),
        5 => {
            let r = pb::GetResultsRequest::decode(b).ok()?;
            Call::Results(any(r.run_id), r.include_evaluations)
        }
        6 => Call::Delete(any(pb::DeleteRunRequest::decode(b).ok()?.run_id)),
        7 => Call::Register(pb::RegisterRequest::decode(b).ok()?),
        8 => {
            let r = pb::AcquireWorkRequest::decode(b).ok()?;
            Call::Acquire(worker(r.worker_id), r.max_jobs, r.wait_ms)
        }
        9 => {
            let r = pb::HeartbeatRequest::decode(b).ok()?;
            Call::Heartbeat(
                worker(r.worker_id),
                r.lease_ids.into_iter().map(any).collect(),
            )
        }
        10 => {
            let r = pb::ReportResultRequest::decode(b).ok()?;
            Call::Report(worker(r.worker_id), any(r.lease_id), r.result)
        }
        11 => {
            let r = pb::ReleaseWorkRequest::decode(b).ok()?;
            Call::Release(
                worker(r.worker_id),
                r.lease_ids.into_iter().map(any).collect(),
            )
        }
        12 => Call::Deregister(worker(pb::DeregisterRequest::decode(b).ok()?.worker_id)),
        _ => {
            let r = pb::GetSubjectRequest::decode(b).ok()?;
            Call::GetSubject(worker(r.worker_id), r.subject_sha256)
        }
    })
}

/// A fresh coordinator every this many cases, so state grown by earlier cases stays small.
const CASES_PER_COORDINATOR: u32 = 2000;

pub fn coordinator_requests(subject: &[u8]) {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .expect("a runtime");
    let mut harness = rt.block_on(InProcess::start());
    let mut n = 0u32;
    let (mut answered, mut refused, mut runs) = (0u64, 0u64, 0u64);
    fuzz("coordinator requests", call(subject.to_vec()), |call| {
        n += 1;
        if n.is_multiple_of(CASES_PER_COORDINATOR) {
            harness = rt.block_on(InProcess::start());
        }
        let submit = matches!(call, Call::Submit(..));
        let outcome = rt.block_on(async {
            tokio::time::timeout(CASE_TIME_BOUND, harness.send(call.clone())).await
        });
        match outcome {
            Ok(Ok(true)) => {
                answered += 1;
                runs += u64::from(submit);
            }
            Ok(Ok(false)) => refused += 1,
            Ok(Err(e)) => panic!("{call:?} was answered {e}"),
            Err(_) => panic!("{call:?} hung"),
        }
    });
    eprintln!("coordinator requests: {answered} answered ({runs} runs started), {refused} refused");
    // The coordinator still answers.
    rt.block_on(async {
        let runs = harness
            .client
            .list_runs(Request::new(pb::ListRunsRequest {}))
            .await
            .expect("lists runs")
            .into_inner()
            .runs;
        assert!(!runs.is_empty());
    });
}

/// A job as a coordinator could send it, of any kind and content.
fn job(subject: Vec<u8>) -> impl Strategy<Value = pb::Job> {
    let real = SubjectId::of(&subject);
    let config = serde_json::to_string(&EvalConfig::quick(100)).expect("a config");
    let spec = serde_json::to_string(&mfprc_attractor::ClosedLoopSpec::default()).expect("a spec");
    let genes = prop::collection::vec(any::<f64>(), 0..40);
    let problem = prop_oneof![
        prop::sample::select(vec!["zdt1", "zdt4", "zdt6", "dtlz1", "dtlz2", "dtlz7"])
            .prop_map(String::from),
        any::<String>(),
    ];
    let n_obj = prop_oneof![
        0u32..6,
        prop::sample::select(vec![100u32, 1 << 20, u32::MAX])
    ];
    let json = |seed: String| {
        prop_oneof![
            3 => Just(seed.clone()),
            3 => (Just(seed), prop::collection::vec((any::<usize>(), any::<char>()), 1..4)).prop_map(
                |(s, edits)| {
                    let mut c: Vec<char> = s.chars().collect();
                    for (at, ch) in edits {
                        let i = at % c.len().max(1);
                        if i < c.len() {
                            c[i] = ch;
                        }
                    }
                    c.into_iter().collect::<String>()
                }
            ),
            1 => any::<String>(),
        ]
    };
    let sha = prop_oneof![
        2 => Just(Vec::new()),
        2 => Just(real.0.to_vec()),
        1 => prop::collection::vec(any::<u8>(), 0..40),
    ];
    let bytes = prop_oneof![
        2 => Just(Vec::new()),
        1 => Just(subject.clone()),
        1 => bytes_input(subject),
    ];
    let kind = prop_oneof![
        (problem, n_obj, genes.clone(), 0u32..3).prop_map(|(problem, n_obj, genes, cost_ms)| {
            pb::job::Kind::TestProblem(pb::TestProblemEvaluation {
                problem,
                n_obj,
                genes,
                cost_ms,
            })
        }),
        (genes, json(config)).prop_map(|(genes, eval_config_json)| {
            pb::job::Kind::Mfprc(pb::MfprcEvaluation {
                genes,
                eval_config_json,
            })
        }),
        (bytes, json(spec), sha).prop_map(|(subject, spec_json, subject_sha256)| {
            pb::job::Kind::ClosedLoop(pb::ClosedLoopJob {
                subject,
                spec_json,
                subject_sha256,
            })
        }),
    ];
    prop::option::of(kind).prop_map(|kind| pb::Job { kind })
}

/// What a worker can be answered, structured or as raw bytes of one of the answer types.
#[derive(Clone, Debug)]
enum Answer {
    Work(pb::AcquireWorkResponse),
    Raw(u8, Vec<u8>),
}

/// Whether the worker's `execute` of `job` returns without physics (a job refused before it
/// simulates): a test problem always; a closed loop or an evaluation whose payload does
/// not parse, does not validate, or whose subject does not decode. A job that would simulate
/// is a valid job, whose cost is its spec's (validated by the coordinator); it is not run.
fn cheap(job: &Job) -> bool {
    match job {
        Job::TestProblem { .. } => true,
        Job::Mfprc { genes, config_json } => {
            match serde_json::from_str::<EvalConfig>(config_json) {
                Err(_) => true,
                Ok(config) => config.plan.is_none() && genes.len() != mfprc_reservoir::GENE_COUNT,
            }
        }
        Job::ClosedLoop { subject, spec_json } => {
            match serde_json::from_str::<mfprc_attractor::ClosedLoopSpec>(spec_json) {
                Err(_) => true,
                Ok(spec) => spec.validate().is_err() || Subject::decode(&subject.bytes).is_err(),
            }
        }
    }
}

pub fn worker_answers(subject: &[u8]) {
    let real = Arc::new(EncodedSubject::new(subject.to_vec()));
    let item = (
        any::<u64>(),
        any::<u64>(),
        any::<u64>(),
        prop::option::of(job(subject.to_vec())),
    )
        .prop_map(|(lease_id, run_id, candidate_id, job)| pb::WorkItem {
            lease_id,
            run_id,
            candidate_id,
            job,
        });
    let answers = prop_oneof![
        4 => prop::collection::vec(item, 0..4).prop_map(|items| Answer::Work(pb::AcquireWorkResponse { items })),
        1 => (0u8..5, prop::collection::vec(any::<u8>(), 0..128)).prop_map(|(k, b)| Answer::Raw(k, b)),
    ];
    let (mut ran, mut skipped) = (0u64, 0u64);
    fuzz("worker answers", answers, |answer| {
        let work = match answer {
            Answer::Work(w) => w,
            Answer::Raw(kind, b) => {
                // The answers besides work are plain fields the daemon clamps or compares
                // (intervals, revoked ids, `accepted`); decoding is their whole handling.
                let _ = match kind {
                    0 => pb::RegisterResponse::decode(&*b).map(drop),
                    1 => pb::HeartbeatResponse::decode(&*b).map(drop),
                    2 => pb::ReportResultResponse::decode(&*b).map(drop),
                    3 => pb::GetSubjectResponse::decode(&*b).map(drop),
                    _ => match pb::AcquireWorkResponse::decode(&*b) {
                        Ok(w) => {
                            run_items(w, &real, &mut ran, &mut skipped);
                            return;
                        }
                        Err(_) => return,
                    },
                };
                return;
            }
        };
        run_items(work, &real, &mut ran, &mut skipped);
    });
    eprintln!("worker answers: {ran} jobs run, {skipped} valid ones that would simulate not run");
}

/// What the daemon does with leased items (`daemon.rs` `start_job`): resolve a subject
/// named by reference (this worker holds only `real`; any other reference is a failed fetch),
/// convert, execute.
fn run_items(
    work: pb::AcquireWorkResponse,
    real: &Arc<EncodedSubject>,
    ran: &mut u64,
    skipped: &mut u64,
) {
    for item in work.items {
        let Some(job) = item.job else { continue };
        let subject = match subject_reference(&job) {
            Ok(Some(id)) if id == real.id => Some(real.clone()),
            Ok(Some(_)) | Err(_) => continue,
            Ok(None) => None,
        };
        let Ok(job) = job_from_pb(job, subject) else {
            continue;
        };
        if cheap(&job) {
            let result = mfprc_worker::execute(&job);
            assert!(
                result.unsupported || result.failure.is_some() || !result.objectives.is_empty(),
                "{job:?} gave nothing"
            );
            *ran += 1;
        } else {
            *skipped += 1;
        }
    }
}
