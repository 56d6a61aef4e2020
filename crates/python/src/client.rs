//! `mfprc.Client`: the project's gRPC API from Python through the CLI's own client code
//! (`mfprc_client::connect`, `watch_events`, the export writers), so a Python user gets the
//! same token and TLS handling, the same reconnecting watch, the same files and the same
//! messages as `mfprc submit / watch / export`. One tokio runtime per client; every call
//! blocks with the GIL released and Ctrl-C cancels it.

use std::future::Future;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use mfprc_client::connect::{ConnectArgs, fetch_results, runtime};
use mfprc_client::exit::status_error;
use mfprc_client::watch_events::{RunEvents, WatchItem};
use mfprc_nsga2::GenerationStats;
use mfprc_proto::{CoordinatorClient, pb};
use mfprc_runs::RunSummary;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tokio::runtime::Runtime;

use crate::errors::{OrPyErr, py_error};
use crate::interrupt::interruptible;
use crate::json::to_py;

/// Runs `future` on `rt` with the GIL released; Ctrl-C drops it and raises.
fn block_on<F>(py: Python<'_>, rt: &Runtime, future: F) -> PyResult<F::Output>
where
    F: Future + Send,
    F::Output: Send,
{
    let out = interruptible(py, |stop| {
        rt.block_on(async {
            tokio::select! {
                out = future => Some(out),
                () = async {
                    while !stop.stopped() {
                        tokio::time::sleep(Duration::from_millis(20)).await;
                    }
                } => None,
            }
        })
    })?;
    // `interruptible` raised if the stop flag was set, so the future finished.
    Ok(out.expect("a future is dropped only when interrupted"))
}

/// A coordinator connection (`mfprc.Client` wraps it).
#[pyclass(module = "mfprc._native", name = "Client", frozen)]
#[derive(Debug)]
pub struct PyClient {
    runtime: Arc<Runtime>,
    client: CoordinatorClient,
    connect: ConnectArgs,
}

/// A run's summary as a dict.
fn summary<'py>(py: Python<'py>, s: &RunSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("run_id", s.run_id)?;
    d.set_item("name", &s.name)?;
    d.set_item("kind", if s.is_study() { "study" } else { "evolution" })?;
    d.set_item("state", s.state.as_str())?;
    d.set_item("generation", s.generation)?;
    d.set_item("generations", s.generations)?;
    d.set_item("population_size", s.population_size)?;
    d.set_item("evaluations", s.evaluations)?;
    d.set_item("evaluations_total", s.evaluations_total)?;
    d.set_item("cache_hits", s.cache_hits)?;
    d.set_item("created_unix_ms", s.created_unix_ms)?;
    d.set_item("finished_unix_ms", s.finished_unix_ms)?;
    d.set_item("error", &s.error)?;
    d.set_item("objective_names", &s.objective_names)?;
    d.set_item("history", to_py(py, &s.history)?)?;
    d.set_item("population_digest", &s.population_digest)?;
    d.set_item("spec_toml", &s.spec_toml)?;
    Ok(d)
}

fn run_summary<'py>(py: Python<'py>, run: &pb::Run) -> PyResult<Bound<'py, PyDict>> {
    summary(py, &RunSummary::try_from(run).or_py()?)
}

impl PyClient {
    /// One plain RPC on a fresh handle of the connection: its answer, or the status as the
    /// CLI words it.
    fn call<T, F, Fut>(&self, py: Python<'_>, rpc: F) -> PyResult<T>
    where
        F: FnOnce(CoordinatorClient) -> Fut,
        Fut: Future<Output = Result<tonic::Response<T>, tonic::Status>> + Send,
        T: Send,
    {
        block_on(py, &self.runtime, rpc(self.client.clone()))?
            .map(tonic::Response::into_inner)
            .map_err(|s| py_error(status_error(s)))
    }

    /// A run's results with every evaluation.
    fn fetch(&self, py: Python<'_>, run_id: u64) -> PyResult<mfprc_runs::RunResults> {
        let mut client = self.client.clone();
        block_on(py, &self.runtime, async move {
            fetch_results(&mut client, run_id, true).await
        })?
        .or_py()
    }
}

#[pymethods]
impl PyClient {
    #[new]
    #[pyo3(signature = (coordinator, token=None, token_file=None, tls_ca=None, tls_domain=None, tls_cert=None, tls_key=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        coordinator: String,
        token: Option<String>,
        token_file: Option<PathBuf>,
        tls_ca: Option<PathBuf>,
        tls_domain: Option<String>,
        tls_cert: Option<PathBuf>,
        tls_key: Option<PathBuf>,
    ) -> PyResult<Self> {
        if token.is_some() && token_file.is_some() {
            return Err(crate::errors::MfprcError::new_err(
                "give token or token_file, not both",
            ));
        }
        if (tls_cert.is_some() || tls_key.is_some() || tls_domain.is_some()) && tls_ca.is_none() {
            return Err(crate::errors::MfprcError::new_err(
                "tls_cert, tls_key and tls_domain need tls_ca",
            ));
        }
        if tls_cert.is_some() != tls_key.is_some() {
            return Err(crate::errors::MfprcError::new_err(
                "tls_cert and tls_key go together",
            ));
        }
        let connect = ConnectArgs {
            coordinator,
            token,
            tls_ca,
            tls_domain,
            tls_cert,
            tls_key,
            token_file,
        };
        let runtime = Arc::new(runtime().or_py()?);
        let client = block_on(py, &runtime, connect.client())?.or_py()?;
        Ok(PyClient {
            runtime,
            client,
            connect,
        })
    }

    /// The coordinator address this client talks to.
    #[getter]
    fn coordinator(&self) -> String {
        self.connect.coordinator.clone()
    }

    /// Submits a run spec (TOML text) and, for a study, its subject's bytes; answers the run id.
    #[pyo3(signature = (spec_toml, subject=None, idempotency_key=None))]
    fn submit(
        &self,
        py: Python<'_>,
        spec_toml: String,
        subject: Option<Vec<u8>>,
        idempotency_key: Option<String>,
    ) -> PyResult<u64> {
        let request = pb::SubmitRunRequest {
            spec_toml,
            subject: subject.unwrap_or_default(),
            request_id: idempotency_key.unwrap_or_else(mfprc_client::submit::new_request_id),
        };
        let mut client = self.client.clone();
        let run = block_on(py, &self.runtime, async move {
            mfprc_client::submit::submit(&mut client, request).await
        })?
        .or_py()?;
        Ok(run.run_id)
    }

    /// Every run the coordinator holds, as summaries.
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let runs = self
            .call(py, |mut c| async move {
                c.list_runs(pb::ListRunsRequest {}).await
            })?
            .runs;
        runs.iter().map(|r| run_summary(py, r)).collect()
    }

    /// One run's summary.
    fn show<'py>(&self, py: Python<'py>, run_id: u64) -> PyResult<Bound<'py, PyDict>> {
        let run = self.call(py, |mut c| async move {
            c.get_run(pb::GetRunRequest { run_id }).await
        })?;
        run_summary(py, &run)
    }

    /// A run's results as `mfprc show --json` prints them (with every evaluation).
    fn results<'py>(&self, py: Python<'py>, run_id: u64) -> PyResult<Bound<'py, PyAny>> {
        let results = self.fetch(py, run_id)?;
        to_py(py, &mfprc_reports::run_files::ResultsJson::new(&results))
    }

    /// Cancels a run; answers its summary.
    fn cancel<'py>(&self, py: Python<'py>, run_id: u64) -> PyResult<Bound<'py, PyDict>> {
        let run = self.call(py, |mut c| async move {
            c.cancel_run(pb::CancelRunRequest { run_id }).await
        })?;
        run_summary(py, &run)
    }

    /// Deletes a run and its results.
    fn delete(&self, py: Python<'_>, run_id: u64) -> PyResult<()> {
        self.call(py, |mut c| async move {
            c.delete_run(pb::DeleteRunRequest { run_id }).await
        })?;
        Ok(())
    }

    /// Writes a run's files into `out` as `mfprc export` does; answers whether it was a study.
    fn export(&self, py: Python<'_>, run_id: u64, out: PathBuf) -> PyResult<bool> {
        let results = self.fetch(py, run_id)?;
        let study = results.summary.is_study();
        py.detach(|| {
            if study {
                mfprc_reports::files::write_study_files(&results, &out, None).map(|_| ())
            } else {
                mfprc_reports::run_files::write_results(&results, &out, None)
            }
        })
        .or_py()?;
        Ok(study)
    }

    /// The coordinator's grpc.health.v1 status (`SERVING`, ...), of `service` or the server.
    #[pyo3(signature = (service=String::new()))]
    fn health(&self, py: Python<'_>, service: String) -> PyResult<String> {
        let connect = self.connect.clone();
        let status = block_on(py, &self.runtime, async move {
            mfprc_client::submit::health(&connect, service).await
        })?
        .or_py()?;
        Ok(status.as_str_name().to_string())
    }

    /// Follows a run: an iterator of its events, reconnecting for up to `reconnect_for`
    /// seconds when the coordinator is lost.
    #[pyo3(signature = (run_id, reconnect_for=300.0))]
    fn watch(&self, run_id: u64, reconnect_for: f64) -> PyResult<RunWatch> {
        if !(reconnect_for.is_finite() && reconnect_for >= 0.0) {
            return Err(crate::errors::MfprcError::new_err(format!(
                "reconnect_for must be a number of seconds, 0 or more; got {reconnect_for}"
            )));
        }
        Ok(RunWatch {
            runtime: self.runtime.clone(),
            events: RunEvents::new(
                self.client.clone(),
                run_id,
                Duration::from_secs_f64(reconnect_for),
            ),
            end: None,
        })
    }
}

/// The events of one watched run (`Client.watch`).
#[pyclass(module = "mfprc._native", name = "RunWatch")]
#[derive(Debug)]
pub struct RunWatch {
    runtime: Arc<Runtime>,
    events: RunEvents,
    end: Option<RunSummary>,
}

#[pymethods]
impl RunWatch {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let events = &mut self.events;
        let item = block_on(py, &self.runtime, events.next())?.or_py()?;
        let Some(item) = item else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        match item {
            WatchItem::Event(pb::run_event::Event::Snapshot(run)) => {
                d.set_item("kind", "snapshot")?;
                d.set_item("run", run_summary(py, &run)?)?;
            }
            WatchItem::Event(pb::run_event::Event::Progress(p)) => {
                d.set_item("kind", "progress")?;
                d.set_item("generation", p.generation)?;
                d.set_item("done", p.done)?;
                d.set_item("total", p.total)?;
            }
            WatchItem::Event(pb::run_event::Event::GenerationCompleted(stats)) => {
                d.set_item("kind", "generation")?;
                d.set_item("stats", to_py(py, &GenerationStats::from(&stats))?)?;
            }
            WatchItem::Event(pb::run_event::Event::Ended(run)) => {
                let s = RunSummary::try_from(&run).or_py()?;
                d.set_item("kind", "ended")?;
                d.set_item("run", summary(py, &s)?)?;
                self.end = Some(s);
            }
            WatchItem::Lost { why, reconnect_for } => {
                d.set_item("kind", "lost")?;
                d.set_item("why", why)?;
                d.set_item("reconnect_for_s", reconnect_for.as_secs_f64())?;
            }
            WatchItem::Reconnected { after } => {
                d.set_item("kind", "reconnected")?;
                d.set_item("after_s", after.as_secs_f64())?;
            }
        }
        Ok(Some(d))
    }

    /// Raises the CLI's error for how the run ended (failed, cancelled), after its end was
    /// yielded; nothing if it finished.
    fn check_end(&self) -> PyResult<()> {
        match &self.end {
            Some(end) => mfprc_client::submit::ended_ok(end).or_py(),
            None => Err(crate::errors::MfprcError::new_err(
                "the watch has not seen the run's end yet",
            )),
        }
    }
}
