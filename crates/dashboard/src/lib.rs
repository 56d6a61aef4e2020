//! The coordinator's read-only web dashboard (`mfprc-coordinator --http ADDR`): runs and
//! studies with their state and progress, live over server-sent events, objective curves and
//! hypervolume per generation, the Pareto front with each candidate's genes, and study maps;
//! an evolution's figures as `mfprc export` draws them (SVG, from `mfprc-figures`).
//!
//! It has no data of its own: every answer comes from the coordinator's gRPC client service
//! (`ClientService`), called in process, so the page shows exactly what `mfprc runs` /
//! `mfprc show` / `mfprc export` would. With a token configured every route but the login
//! form needs it (an `Authorization: Bearer` header, or the `mfprc_token` cookie the login
//! form sets); without it `/api/*` answers 401 and `/` the login form with 401.

mod https;

use std::net::SocketAddr;
use std::time::Duration;

use axum::Router;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::get;
use futures_util::stream::{self, Stream};
use mfprc_coordinator::Handle;
use mfprc_coordinator::service::ClientService;
use mfprc_proto::client::token_matches;
use mfprc_proto::pb;
use mfprc_proto::pb::coordinator_server::Coordinator as _;
use serde_json::{Value, json};
use tokio::task::JoinHandle;

const PAGE: &str = include_str!("../assets/dashboard.html");
const LOGIN: &str = include_str!("../assets/login.html");
/// The figures of an evolution, as `mfprc export` names them.
const EVOLUTION_FIGURES: [&str; 4] = ["objectives", "hypervolume", "front", "genes"];
/// Name of the cookie the login form sets.
pub const COOKIE: &str = "mfprc_token";
/// How often the event stream looks for changes.
const EVENT_POLL: Duration = Duration::from_millis(1000);
/// Longest life of one event stream, s; the browser's `EventSource` reconnects by itself.
/// `?max_s=N` shortens it (a headless browser's virtual time only runs on while no request
/// is pending, so the browser tests ask for 1 s).
const EVENT_STREAM_MAX_S: u64 = 300;

#[derive(Clone, Debug)]
struct AppState {
    service: ClientService,
    /// The driver's handle, for the workers (not part of the client gRPC API).
    handle: Handle,
    token: Option<String>,
    /// Candidate replays run the evaluation here: one at a time.
    replays: std::sync::Arc<tokio::sync::Semaphore>,
}

/// A running dashboard; dropping it stops it.
#[derive(Debug)]
pub struct Dashboard {
    local_addr: SocketAddr,
    task: JoinHandle<()>,
}

impl Dashboard {
    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }
}

impl Drop for Dashboard {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// Binds `addr` and serves the dashboard of the coordinator whose driver `handle` is, behind
/// `token` when there is one; over HTTPS with `tls` (a certificate chain and its key, PEM:
/// the coordinator's own), else over plain HTTP.
pub async fn serve(
    addr: SocketAddr,
    handle: Handle,
    token: Option<String>,
    tls: Option<(&std::path::Path, &std::path::Path)>,
) -> std::io::Result<Dashboard> {
    // The certificate is read before binding, so a bad one is an error at start.
    let acceptor = tls
        .map(|(cert, key)| https::acceptor(cert, key))
        .transpose()?;
    let listener = tokio::net::TcpListener::bind(addr).await?;
    let local_addr = listener.local_addr()?;
    let app = router(AppState {
        service: ClientService::new(handle.clone()),
        handle,
        token,
        replays: std::sync::Arc::new(tokio::sync::Semaphore::new(1)),
    });
    let task = match acceptor {
        Some(acceptor) => {
            tracing::info!(addr = %local_addr, "dashboard listening (https)");
            tokio::spawn(https::serve(listener, acceptor, app))
        }
        None => {
            tracing::info!(addr = %local_addr, "dashboard listening (http)");
            tokio::spawn(async move {
                if let Err(e) = axum::serve(listener, app).await {
                    tracing::error!(error = %e, "dashboard stopped");
                }
            })
        }
    };
    Ok(Dashboard { local_addr, task })
}

fn router(state: AppState) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/login", get(login))
        .route("/api/runs", get(runs))
        .route("/api/runs/{id}", get(run))
        .route(
            "/api/runs/{id}/candidates/{candidate}/replay",
            get(candidate_replay),
        )
        .route(
            "/api/runs/{id}/candidates/{candidate}/channels",
            get(candidate_channels),
        )
        .route("/api/runs/{id}/figures/{figure}", get(evolution_figure))
        .route("/api/workers", get(workers))
        .route("/api/events", get(events))
        .with_state(state)
}

/// Whether the request carries the token (or none is needed).
fn authorised(token: Option<&str>, headers: &HeaderMap) -> bool {
    let Some(token) = token else {
        return true;
    };
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    if bearer.is_some_and(|b| token_matches(b, token)) {
        return true;
    }
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|kv| kv.trim().split_once('='))
        .any(|(k, v)| k == COOKIE && token_matches(v, token))
}

fn unauthorised() -> Response {
    (
        StatusCode::UNAUTHORIZED,
        [(header::WWW_AUTHENTICATE, "Bearer")],
        axum::Json(json!({"error": "missing or wrong token"})),
    )
        .into_response()
}

#[derive(serde::Deserialize)]
struct TokenQuery {
    token: Option<String>,
}

fn token_cookie(token: &str) -> (header::HeaderName, String) {
    (
        header::SET_COOKIE,
        format!("{COOKIE}={token}; HttpOnly; SameSite=Strict; Path=/"),
    )
}

/// The page; `/?token=T` (as Jupyter does) also signs in, so a link or a headless browser
/// can open it in one request. The page drops the token from its address.
async fn page(
    State(state): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<TokenQuery>,
) -> Response {
    if authorised(state.token.as_deref(), &headers) {
        return Html(PAGE).into_response();
    }
    match (&state.token, &q.token) {
        (Some(t), Some(given)) if token_matches(given, t) => {
            ([token_cookie(given)], Html(PAGE)).into_response()
        }
        _ => (StatusCode::UNAUTHORIZED, Html(LOGIN)).into_response(),
    }
}

/// The login form's target: sets the cookie when the token is right.
async fn login(State(state): State<AppState>, Query(q): Query<TokenQuery>) -> Response {
    let given = q.token.unwrap_or_default();
    match &state.token {
        Some(t) if !token_matches(&given, t) => {
            (StatusCode::UNAUTHORIZED, Html(LOGIN)).into_response()
        }
        _ => ([token_cookie(&given)], Redirect::to("/")).into_response(),
    }
}

fn state_name(state: i32) -> &'static str {
    match pb::RunState::try_from(state) {
        Ok(pb::RunState::Running) => "running",
        Ok(pb::RunState::Finished) => "finished",
        Ok(pb::RunState::Cancelled) => "cancelled",
        Ok(pb::RunState::Failed) => "failed",
        _ => "unknown",
    }
}

/// `kind` and, for a study, its `[study]` table (as JSON) from the run's spec.
fn spec_info(spec_toml: &str) -> (String, Value) {
    let Ok(table) = spec_toml.parse::<toml::Table>() else {
        return ("unknown".into(), Value::Null);
    };
    match table.get("study") {
        Some(study) => (
            "study".into(),
            serde_json::to_value(study).unwrap_or(Value::Null),
        ),
        None => ("evolution".into(), Value::Null),
    }
}

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The hypervolume reference point of an evolution (its own or the default), in the
/// objectives' own directions; null for a study or a spec without one.
fn reference_point(spec_toml: &str) -> Value {
    match mfprc_runs::RunSpec::from_toml_str(spec_toml) {
        Ok(spec) => spec
            .engine_config()
            .reference_point
            .map_or(Value::Null, |r| {
                json!(r.into_iter().map(finite).collect::<Vec<_>>())
            }),
        Err(_) => Value::Null,
    }
}

/// What an evolution evaluates: `mfprc` (also when `[evaluation]` names no kind) or the test
/// problem's kind.
fn evaluation_kind(spec_toml: &str) -> String {
    spec_toml
        .parse::<toml::Table>()
        .ok()
        .and_then(|t| {
            t.get("evaluation")
                .and_then(|e| e.get("kind"))
                .and_then(|k| k.as_str().map(str::to_string))
        })
        .unwrap_or_else(|| "mfprc".into())
}

fn run_json(run: &pb::Run, history: bool) -> Value {
    let (kind, study) = spec_info(&run.spec_toml);
    let mut v = json!({
        "run_id": run.run_id,
        "name": run.name,
        "state": state_name(run.state),
        "kind": kind,
        "generation": run.generation,
        "generations": run.generations,
        "population_size": run.population_size,
        "evaluations": run.evaluations,
        "evaluations_total": run.evaluations_total,
        "cache_hits": run.cache_hits,
        "created_unix_ms": run.created_unix_ms,
        "finished_unix_ms": run.finished_unix_ms,
        "error": run.error,
        "objective_names": run.objective_names,
        "evaluation": evaluation_kind(&run.spec_toml),
    });
    if history {
        v["reference_point"] = reference_point(&run.spec_toml);
        v["study"] = study;
        v["spec_toml"] = json!(run.spec_toml);
        v["history"] = run
            .history
            .iter()
            .map(|g| {
                json!({
                    "generation": g.generation,
                    "evaluations": g.evaluations,
                    "failed": g.failed,
                    "front_size": g.front_size,
                    "hypervolume": g.hypervolume.map(finite),
                    "objectives": g.objectives.iter().map(|o| json!({
                        "min": finite(o.min), "mean": finite(o.mean),
                        "max": finite(o.max), "std": finite(o.std),
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
    }
    v
}

async fn list_runs(service: &ClientService) -> Result<Vec<pb::Run>, tonic::Status> {
    Ok(service
        .list_runs(tonic::Request::new(pb::ListRunsRequest {}))
        .await?
        .into_inner()
        .runs)
}

fn status_response(e: &tonic::Status) -> Response {
    let code = match e.code() {
        tonic::Code::NotFound => StatusCode::NOT_FOUND,
        tonic::Code::InvalidArgument => StatusCode::BAD_REQUEST,
        _ => StatusCode::SERVICE_UNAVAILABLE,
    };
    json_error(code, e.message().to_string())
}

/// The registered workers: leases held, results accepted, throughput, last heard from.
async fn worker_list(handle: &Handle) -> Result<Vec<Value>, String> {
    let stats = handle.stats().await.map_err(|e| e.to_string())?;
    Ok(stats
        .worker_views
        .iter()
        .map(|w| {
            json!({
                "id": w.id,
                "name": w.name,
                "capacity": w.capacity,
                "leases": w.leases,
                "accepted": w.accepted,
                "per_minute": if w.registered_s_ago > 0.0 {
                    finite(60.0 * w.accepted as f64 / w.registered_s_ago)
                } else {
                    Value::Null
                },
                "seen_s_ago": finite(w.seen_s_ago),
            })
        })
        .collect())
}

async fn workers(State(state): State<AppState>, headers: HeaderMap) -> Response {
    if !authorised(state.token.as_deref(), &headers) {
        return unauthorised();
    }
    match worker_list(&state.handle).await {
        Ok(w) => axum::Json(json!({ "workers": w })).into_response(),
        Err(e) => (
            StatusCode::SERVICE_UNAVAILABLE,
            axum::Json(json!({ "error": e })),
        )
            .into_response(),
    }
}

async fn runs(State(state): State<AppState>, headers: HeaderMap) -> Response {
    if !authorised(state.token.as_deref(), &headers) {
        return unauthorised();
    }
    match list_runs(&state.service).await {
        Ok(runs) => axum::Json(json!({
            "runs": runs.iter().map(|r| run_json(r, false)).collect::<Vec<_>>()
        }))
        .into_response(),
        Err(e) => status_response(&e),
    }
}

/// Most evaluations a study detail carries (class codes for the maps).
const MAX_STUDY_CELLS: usize = 100_000;

async fn run(State(state): State<AppState>, headers: HeaderMap, Path(id): Path<u64>) -> Response {
    if !authorised(state.token.as_deref(), &headers) {
        return unauthorised();
    }
    let summary = match state
        .service
        .get_run(tonic::Request::new(pb::GetRunRequest { run_id: id }))
        .await
    {
        Ok(r) => r.into_inner(),
        Err(e) => return status_response(&e),
    };
    let is_study = spec_info(&summary.spec_toml).0 == "study";
    let results = match run_results(&state, id, is_study).await {
        Ok(r) => r,
        Err(response) => return response,
    };
    let front: Vec<Value> = results
        .pareto_front
        .iter()
        .map(|i| {
            json!({
                "candidate_id": i.candidate_id,
                "genes": i.genes.iter().copied().map(finite).collect::<Vec<_>>(),
                "objectives": i.objectives.iter().copied().map(finite).collect::<Vec<_>>(),
                "rank": i.rank,
            })
        })
        .collect();
    let mut jobs: Vec<(u64, Value)> = results
        .evaluations
        .iter()
        .take(MAX_STUDY_CELLS)
        .map(|e| {
            // The bottom faces of a closed loop's result, for the face maps.
            let faces = serde_json::from_str::<Value>(&e.diagnostics_json).unwrap_or(Value::Null);
            (
                e.candidate_id,
                json!({
                    "job": e.candidate_id,
                    "objectives": e.objectives.iter().copied().map(finite).collect::<Vec<_>>(),
                    "failed": e.failed,
                    "initial_face": faces.get("initial_bottom_face").cloned().unwrap_or(Value::Null),
                    "final_face": faces.get("final_bottom_face").cloned().unwrap_or(Value::Null),
                }),
            )
        })
        .collect();
    jobs.sort_by_key(|(id, _)| *id);
    let mut v = run_json(&summary, true);
    v["front"] = json!(front);
    v["jobs"] = json!(jobs.into_iter().map(|(_, j)| j).collect::<Vec<_>>());
    axum::Json(v).into_response()
}

#[derive(serde::Deserialize)]
struct EventsQuery {
    max_s: Option<u64>,
}

/// Run `id`'s results from the coordinator (with every evaluation if asked), or the response
/// that says why not.
async fn run_results(
    state: &AppState,
    id: u64,
    include_evaluations: bool,
) -> Result<pb::RunResults, Response> {
    state
        .service
        .get_results(tonic::Request::new(pb::GetResultsRequest {
            run_id: id,
            include_evaluations,
        }))
        .await
        .map(tonic::Response::into_inner)
        .map_err(|e| status_response(&e))
}

/// `{"error": message}` with `code`: how every route answers what it cannot do.
fn json_error(code: StatusCode, message: String) -> Response {
    (code, axum::Json(json!({"error": message}))).into_response()
}

fn bad_request(message: String) -> Response {
    json_error(StatusCode::BAD_REQUEST, message)
}

/// One of an evolution's figures (`objectives`, `hypervolume`, `front`, `genes`) as SVG, drawn
/// by `mfprc-figures` from the run's results: the same figures `mfprc export` writes.
async fn evolution_figure(
    State(state): State<AppState>,
    headers: HeaderMap,
    Path((id, figure)): Path<(u64, String)>,
) -> Response {
    if !authorised(state.token.as_deref(), &headers) {
        return unauthorised();
    }
    let stem = figure.strip_suffix(".svg").unwrap_or(&figure).to_string();
    if !EVOLUTION_FIGURES.contains(&stem.as_str()) {
        return json_error(
            StatusCode::NOT_FOUND,
            format!(
                "no figure `{figure}`; an evolution has {}",
                EVOLUTION_FIGURES.join(", ")
            ),
        );
    }
    let results = match run_results(&state, id, true).await {
        Ok(r) => r,
        Err(response) => return response,
    };
    let domain = match mfprc_runs::RunResults::try_from(&results) {
        Ok(r) => r,
        Err(e) => return json_error(StatusCode::SERVICE_UNAVAILABLE, e.to_string()),
    };
    if domain.summary.is_study() {
        return json_error(
            StatusCode::NOT_FOUND,
            format!("run {id} is a study; its figures are written by `mfprc study`"),
        );
    }
    let drawn = tokio::task::spawn_blocking(move || {
        mfprc_figures::run_evolution_figure_svg(&stem, &domain)
    })
    .await;
    match drawn {
        Ok(Ok(Some(svg))) => ([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response(),
        Ok(Ok(None)) => json_error(
            StatusCode::NOT_FOUND,
            format!("run {id} has no {figure} figure (yet)"),
        ),
        Ok(Err(e)) => json_error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
        Err(e) => json_error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
    }
}

/// A candidate of an MF-PRC run evaluated again here with the run's own config, as a 3D
/// replay page (`mfprc reproduce --from RUN:ID --replay`, in the browser). The evaluation is
/// deterministic, so the replay shows the loops the stored objectives came from. One runs at
/// a time: a request while one runs is refused (429), not queued, so no client can pile up
/// evaluations on the coordinator.
async fn candidate_replay(
    State(state): State<AppState>,
    headers: HeaderMap,
    Path((id, candidate)): Path<(u64, u64)>,
) -> Response {
    if !authorised(state.token.as_deref(), &headers) {
        return unauthorised();
    }
    let Ok(_permit) = state.replays.clone().try_acquire_owned() else {
        return json_error(
            StatusCode::TOO_MANY_REQUESTS,
            "a replay is running (one at a time): try again when it has ended".to_string(),
        );
    };
    let results = match run_results(&state, id, false).await {
        Ok(r) => r,
        Err(response) => return response,
    };
    let Some(individual) = results
        .pareto_front
        .iter()
        .chain(&results.population)
        .find(|i| i.candidate_id == candidate)
    else {
        return json_error(
            StatusCode::NOT_FOUND,
            format!("run {id} has no candidate {candidate} in its front or population"),
        );
    };
    let spec_toml = results.run.map(|r| r.spec_toml).unwrap_or_default();
    let spec = match mfprc_runs::RunSpec::from_toml_str(&spec_toml) {
        Ok(s) => s,
        Err(e) => return bad_request(format!("run {id}'s spec: {e}")),
    };
    let mfprc_runs::EvaluationSpec::Mfprc(config) = spec.evaluation else {
        return bad_request(format!(
            "run {id} evolves a test problem: there is no robot to replay"
        ));
    };
    if config.plan.is_some() {
        return bad_request(format!(
            "run {id} evolves a training plan: its replays are not available yet \
             (`mfprc reproduce --from DIR:{candidate}` runs the plan; docs/plans.md)"
        ));
    }
    let phenotype = match mfprc_reservoir::Phenotype::try_from_gene_slice(&individual.genes) {
        Ok(p) => p,
        Err(e) => return bad_request(format!("candidate {candidate}'s genes: {e}")),
    };
    let title = format!("run {id}, candidate {candidate}: {}", spec.name);
    let page = tokio::task::spawn_blocking(move || {
        let model = config
            .body_model()
            .map_err(|e| format!("the run's robot: {e}"))?;
        let robot = mfprc_replay::ReplayRobot::for_body(&model)
            .map_err(|e| format!("the run's robot: {e}"))?;
        let mut recorder = mfprc_replay::EvaluationReplay::new(
            robot,
            mfprc_replay::ReplayConfig::default(),
            &phenotype,
            config.open_loop_steps,
        );
        // One replay at a time: A and B side by side when the machine has a second core.
        let parallel = std::thread::available_parallelism().is_ok_and(|n| n.get() >= 2);
        mfprc_reservoir::Evaluator::new()
            .with_parallel_targets(parallel)
            .evaluate(&phenotype, &config, &mut recorder);
        Ok::<_, String>(recorder.finish().to_html(&title))
    })
    .await;
    match page {
        Ok(Ok(html)) => Html(html).into_response(),
        Ok(Err(e)) => bad_request(e),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, format!("replay: {e}")).into_response(),
    }
}

/// A candidate's closed loops with each output channel judged alone, from its stored
/// evaluation (`mfprc_reservoir::JudgedLoop`: the paper's and the strict class, `E_1`,
/// `E_2`, each channel's range against its target's). It reads the run's stored evaluations,
/// so it is asked for when a candidate is clicked, not with every refresh.
async fn candidate_channels(
    State(state): State<AppState>,
    headers: HeaderMap,
    Path((id, candidate)): Path<(u64, u64)>,
) -> Response {
    if !authorised(state.token.as_deref(), &headers) {
        return unauthorised();
    }
    let results = match run_results(&state, id, true).await {
        Ok(r) => r,
        Err(response) => return response,
    };
    let Some(evaluation) = results
        .evaluations
        .iter()
        .find(|e| e.candidate_id == candidate)
    else {
        return json_error(
            StatusCode::NOT_FOUND,
            format!("run {id} has no evaluation of candidate {candidate}"),
        );
    };
    let text = &evaluation.diagnostics_json;
    let loops = if let Ok(e) = serde_json::from_str::<mfprc_reservoir::Evaluation>(text) {
        e.judged_loops()
    } else if let Ok(e) = serde_json::from_str::<mfprc_reservoir::plan::PlanEvaluation>(text) {
        e.judged_loops()
    } else {
        return bad_request(format!(
            "candidate {candidate} of run {id} has no closed loops to judge (a test problem, \
             or a failed evaluation)"
        ));
    };
    axum::Json(json!({"candidate_id": candidate, "loops": loops})).into_response()
}

/// `runs` events: the run list whenever it changes (checked every second), for at most
/// `max_s` seconds.
async fn events(
    State(state): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<EventsQuery>,
) -> Response {
    if !authorised(state.token.as_deref(), &headers) {
        return unauthorised();
    }
    let life = Duration::from_secs(
        q.max_s
            .unwrap_or(EVENT_STREAM_MAX_S)
            .clamp(1, EVENT_STREAM_MAX_S),
    );
    let end = tokio::time::Instant::now() + life;
    Sse::new(run_events(state.service, state.handle, end))
        .keep_alive(KeepAlive::default())
        .into_response()
}

fn run_events(
    service: ClientService,
    handle: Handle,
    end: tokio::time::Instant,
) -> impl Stream<Item = Result<Event, std::convert::Infallible>> {
    stream::unfold(
        ((service, handle), None::<String>, true),
        move |((service, handle), last, first)| async move {
            loop {
                if tokio::time::Instant::now() >= end {
                    return None;
                }
                if !first {
                    tokio::time::sleep(EVENT_POLL).await;
                }
                let text = match (list_runs(&service).await, worker_list(&handle).await) {
                    (Ok(runs), Ok(workers)) => json!({
                        "runs": runs.iter().map(|r| run_json(r, false)).collect::<Vec<_>>(),
                        "workers": workers,
                    })
                    .to_string(),
                    (Err(e), _) => json!({"error": e.message()}).to_string(),
                    (_, Err(e)) => json!({"error": e}).to_string(),
                };
                if last.as_deref() != Some(text.as_str()) {
                    let event = Event::default().event("runs").data(text.clone());
                    return Some((Ok(event), ((service, handle), Some(text), false)));
                }
                if first {
                    return Some((
                        Ok(Event::default().comment("unchanged")),
                        ((service, handle), last, false),
                    ));
                }
            }
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_read_from_the_header_or_the_cookie() {
        let mut h = HeaderMap::new();
        assert!(authorised(None, &h));
        assert!(!authorised(Some("s3cret"), &h));
        h.insert(header::AUTHORIZATION, "Bearer s3cret".parse().unwrap());
        assert!(authorised(Some("s3cret"), &h));
        assert!(!authorised(Some("s3cre"), &h));
        let mut h = HeaderMap::new();
        h.insert(header::COOKIE, "a=b; mfprc_token=s3cret".parse().unwrap());
        assert!(authorised(Some("s3cret"), &h));
        h.insert(header::COOKIE, "mfprc_token=wrong".parse().unwrap());
        assert!(!authorised(Some("s3cret"), &h));
    }

    #[tokio::test]
    async fn a_replay_while_one_runs_is_refused_not_queued() {
        use axum::body::Body;
        use axum::http::Request;
        use tower::ServiceExt;
        let config = mfprc_coordinator::CoreConfig {
            lease_timeout: Duration::from_secs(10),
            heartbeat_interval: Duration::from_secs(2),
            max_attempts: 3,
            result_cache: false,
            cache_entries: 0,
        };
        let (driver, handle) = mfprc_coordinator::driver::Driver::start(
            mfprc_coordinator::core::Core::new(config, 1),
            mfprc_coordinator::Store::open_in_memory().unwrap(),
        );
        let state = AppState {
            service: ClientService::new(handle.clone()),
            handle,
            token: None,
            replays: std::sync::Arc::new(tokio::sync::Semaphore::new(1)),
        };
        let app = router(state.clone());
        let replay = || {
            Request::get("/api/runs/1/candidates/0/replay")
                .body(Body::empty())
                .unwrap()
        };
        // A replay is running: the next request is refused at once.
        let running = state.replays.clone().try_acquire_owned().unwrap();
        let r = app.clone().oneshot(replay()).await.unwrap();
        assert_eq!(r.status(), StatusCode::TOO_MANY_REQUESTS);
        // Once it has ended, the request goes on (to the unknown run, here).
        drop(running);
        let r = app.oneshot(replay()).await.unwrap();
        assert_eq!(r.status(), StatusCode::NOT_FOUND);
        assert_eq!(
            state.replays.available_permits(),
            1,
            "the permit is given back"
        );
        driver.stop().unwrap();
    }

    #[test]
    fn spec_kind_and_study_table() {
        let (kind, study) = spec_info("name = \"x\"\n[study]\nkind = \"basin\"\ngrid = 3\n");
        assert_eq!(kind, "study");
        assert_eq!(study["grid"], 3);
        assert_eq!(spec_info("name = \"x\"\n[evolution]\n").0, "evolution");
    }
}
