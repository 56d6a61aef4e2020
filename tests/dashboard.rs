//! The coordinator's web dashboard (`mfprc-coordinator --http`): every HTTP endpoint with
//! and without the token, and the page in headless Chromium with a finished and a running
//! run: the run list, the objective curves and the front render from live data; with TLS
//! configured, HTTPS with the coordinator's certificate, 401 on every route without the
//! token, and the token in no log line.

mod support;

use std::io::{Read, Write};
use std::time::Duration;

use support::browser::*;
use support::*;

const TOKEN: &str = "dash-token-1";

/// A GET over a fresh connection: (status, head, body).
fn get(addr: &str, path: &str, headers: &[(&str, &str)]) -> (u16, String, String) {
    let mut stream = std::net::TcpStream::connect(addr).expect("the dashboard accepts");
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut request = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n");
    for (k, v) in headers {
        request.push_str(&format!("{k}: {v}\r\n"));
    }
    request.push_str("\r\n");
    stream.write_all(request.as_bytes()).unwrap();
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).unwrap();
    let text = String::from_utf8_lossy(&raw).into_owned();
    let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, head.to_string(), body.to_string())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_dashboard_shows_runs_behind_the_token() {
    let scratch = Scratch::new("dashboard");
    let opts = CoordinatorOptions {
        token: Some(TOKEN.into()),
        http: true,
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let http = c.http.clone().expect("the dashboard address");
    let _w = start_worker(&scratch, &c.addr, Some(TOKEN), 2, "w");
    let mut client = client(&c.addr, Some(TOKEN)).await;
    let finished = submit(&mut client, &test_problem_spec("zdt1", 8, 4, 1, 1)).await;
    wait_finished(&c.addr, Some(TOKEN), finished).await;
    // A run that stays running for the whole test.
    let running = submit(&mut client, &test_problem_spec("zdt2", 8, 100_000, 2, 200)).await;

    // Without the token: 401 everywhere but the login form.
    for path in [
        "/api/runs",
        &format!("/api/runs/{finished}"),
        "/api/events?max_s=1",
    ] {
        let (status, _, _) = get(&http, path, &[]);
        assert_eq!(status, 401, "{path} without the token");
        let (status, _, _) = get(&http, path, &[("Authorization", "Bearer wrong")]);
        assert_eq!(status, 401, "{path} with a wrong token");
    }
    let (status, _, body) = get(&http, "/", &[]);
    assert_eq!(status, 401);
    assert!(body.contains("action=\"/login\""), "the login form: {body}");
    let (status, _, _) = get(&http, "/login?token=wrong", &[]);
    assert_eq!(status, 401);
    let (status, head, _) = get(&http, &format!("/login?token={TOKEN}"), &[]);
    assert_eq!(status, 303, "{head}");
    assert!(
        head.to_ascii_lowercase()
            .contains(&format!("set-cookie: mfprc_token={TOKEN}"))
    );

    // With it, by header or by cookie.
    let bearer = format!("Bearer {TOKEN}");
    let auth = [("Authorization", bearer.as_str())];
    let (status, _, body) = get(&http, "/api/runs", &auth);
    assert_eq!(status, 200, "{body}");
    let runs: serde_json::Value = serde_json::from_str(&body).unwrap();
    let runs = runs["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0]["state"], "finished");
    assert_eq!(runs[1]["state"], "running");
    let cookie = format!("mfprc_token={TOKEN}");
    let (status, _, body) = get(
        &http,
        &format!("/api/runs/{finished}"),
        &[("Cookie", &cookie)],
    );
    assert_eq!(status, 200, "{body}");
    let run: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(
        run["history"].as_array().unwrap().len(),
        5,
        "generations 0..=4"
    );
    assert!(!run["front"].as_array().unwrap().is_empty());
    assert_eq!(
        run["front"][0]["genes"].as_array().unwrap().len(),
        30,
        "zdt1's 30 genes"
    );
    assert_eq!(
        run["reference_point"],
        serde_json::json!([1.1, 1.1]),
        "zdt1's standard reference point, for the hypervolume chart"
    );
    // The evolution's figures, drawn by mfprc-figures as `mfprc export` draws them.
    for figure in ["objectives", "hypervolume", "front", "genes"] {
        let path = format!("/api/runs/{finished}/figures/{figure}.svg");
        let (status, head, body) = get(&http, &path, &auth);
        assert_eq!(status, 200, "{path}: {body}");
        assert!(head.contains("image/svg+xml"), "{head}");
        assert!(
            body.starts_with("<svg") && body.contains("</svg>"),
            "{path}"
        );
        let (status, _, _) = get(&http, &path, &[]);
        assert_eq!(status, 401, "{path} without the token");
    }
    let (status, _, body) = get(&http, &format!("/api/runs/{finished}/figures/x.svg"), &auth);
    assert_eq!(status, 404, "{body}");
    assert!(
        body.contains("objectives, hypervolume, front, genes"),
        "{body}"
    );
    let (status, _, _) = get(&http, "/api/runs/999", &auth);
    assert_eq!(status, 404);
    let (status, _, _) = get(&http, "/api/workers", &[]);
    assert_eq!(status, 401);
    let (status, _, body) = get(&http, "/api/workers", &auth);
    assert_eq!(status, 200, "{body}");
    let workers: serde_json::Value = serde_json::from_str(&body).unwrap();
    let w = &workers["workers"][0];
    assert_eq!(w["capacity"].as_u64(), Some(2), "{w}");
    // 40 evaluations, less those the result cache answered.
    assert!(
        w["accepted"].as_u64().unwrap() >= 20,
        "the finished run's results: {w}"
    );
    assert!(w["leases"].as_u64().unwrap() <= 2);
    let member = run["front"][0]["candidate_id"].as_u64().unwrap();
    let (status, _, body) = get(
        &http,
        &format!("/api/runs/{finished}/candidates/{member}/replay"),
        &auth,
    );
    assert_eq!(status, 400, "a test problem has no robot: {body}");
    let (status, _, _) = get(
        &http,
        &format!("/api/runs/{finished}/candidates/99999/replay"),
        &auth,
    );
    assert_eq!(status, 404);
    let (status, head, body) = get(&http, "/api/events?max_s=1", &auth);
    assert_eq!(status, 200);
    assert!(head.contains("text/event-stream"), "{head}");
    assert!(
        body.contains("event: runs") && body.contains("\"running\""),
        "{body}"
    );
    let (status, _, body) = get(&http, "/", &auth);
    assert_eq!(status, 200);
    assert!(body.contains("EventSource"));

    // In a real browser: signed in by the address, the run list and the finished run's
    // curves and front render; the running run is listed as running.
    let url = format!("http://{http}/?token={TOKEN}#run={finished}&events_max_s=1");
    let (dom, stderr) = browse(&scratch, &url, 4000, &["--dump-dom"]);
    assert!(
        dom.contains("data-runs=\"2\""),
        "the run list:\n{dom}\n{stderr}"
    );
    assert!(
        dom.contains(&format!("data-detail=\"{finished}\"")),
        "{dom}"
    );
    assert!(
        dom.contains("state-running") && dom.contains("state-finished"),
        "{dom}"
    );
    assert!(
        dom.contains("id=\"curves\"") && dom.contains("class=\"candidate\""),
        "{dom}"
    );
    // Four generations of zdt1 do not reach the reference point (1.1, 1.1): the chart says
    // so instead of drawing a flat 0, and links the run's figures.
    assert!(
        dom.contains("id=\"hv-zero\"") && dom.contains("no front point dominates [1.1, 1.1] yet"),
        "{dom}"
    );
    assert!(dom.contains("/figures/objectives.svg"), "{dom}");
    assert!(
        dom.contains("data-workers=\"1\"") && dom.contains("class=\"worker\""),
        "{dom}"
    );
    assert_eq!(console_errors(&stderr), Vec::<&str>::new());
    let shot = scratch.path("dashboard.png");
    browse(
        &scratch,
        &url,
        4000,
        &[&format!("--screenshot={}", shot.display())],
    );
    let colours = distinct_colours(&shot);
    assert!(
        colours > 50,
        "a blank-looking screenshot: {colours} colours"
    );
    // The worker is free for the next run once the long one is cancelled.
    client
        .cancel_run(mfprc_proto::pb::CancelRunRequest { run_id: running })
        .await
        .expect("cancel");

    // A candidate of a (short) MF-PRC run replays from the page's link.
    let spec = "name = \"mfprc-dash\"\nseed = 5\n[evolution]\npopulation_size = 4\ngenerations = 1\n\
                [evaluation]\nkind = \"mfprc\"\nopen_loop_steps = 300\nclosed_loop_steps = 300\n";
    let mfprc = submit(&mut client, spec).await;
    wait_finished(&c.addr, Some(TOKEN), mfprc).await;
    let (_, _, body) = get(&http, &format!("/api/runs/{mfprc}"), &auth);
    let run: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(run["evaluation"], "mfprc");
    let candidate = run["front"][0]["candidate_id"].as_u64().unwrap();
    let (status, _, body) = get(
        &http,
        &format!("/api/runs/{mfprc}/candidates/{candidate}/replay"),
        &auth,
    );
    assert_eq!(status, 200);
    assert!(body.contains("closed loop B") && body.contains("id=\"segment-3\""));
    // Its closed loops with each output channel judged alone (the candidate view's lines).
    let (status, _, body) = get(
        &http,
        &format!("/api/runs/{mfprc}/candidates/{candidate}/channels"),
        &auth,
    );
    assert_eq!(status, 200, "{body}");
    let judged: serde_json::Value = serde_json::from_str(&body).unwrap();
    let loops = judged["loops"].as_array().unwrap();
    assert_eq!(loops.len(), 2, "{judged}");
    assert_eq!(loops[1]["name"], "B");
    for l in loops.iter().filter(|l| !l["error"].is_null()) {
        let channels = l["channels"].as_array().unwrap();
        assert_eq!(channels.len(), 2, "{l}");
        // Its own best shift is never worse than the mean's (but for rounding).
        let own = channels[0]["own_error"].as_f64().unwrap();
        assert!(own <= channels[0]["error"].as_f64().unwrap() + 1e-9, "{l}");
        assert!(channels[1]["target_range"].as_f64().unwrap() > 0.0, "{l}");
        assert!(l["strict_class"].is_string(), "{l}");
    }
    let (status, _, _) = get(
        &http,
        &format!("/api/runs/{mfprc}/candidates/99999/channels"),
        &auth,
    );
    assert_eq!(status, 404);
    // So does a candidate of a run on another body, drawn from its own topology.
    let spec = prism_run_spec("prism-dash", 5, 1);
    let prism = submit(&mut client, &spec).await;
    wait_finished(&c.addr, Some(TOKEN), prism).await;
    let (_, _, body) = get(&http, &format!("/api/runs/{prism}"), &auth);
    let run: serde_json::Value = serde_json::from_str(&body).unwrap();
    let candidate = run["front"][0]["candidate_id"].as_u64().unwrap();
    let (status, _, body) = get(
        &http,
        &format!("/api/runs/{prism}/candidates/{candidate}/replay"),
        &auth,
    );
    assert_eq!(status, 200, "{body}");
    assert!(body.contains("closed loop B") && body.contains("\"nodes\":6"));

    // A basin study: its class and bottom-face maps.
    let out = scratch.path("basin");
    let study = std::process::Command::new(MFPRC)
        .args(["study", "basin", "--grid", "2", "--drive-steps", "200"])
        .args([
            "--train-steps",
            "300",
            "--steps",
            "300",
            "--coordinator",
            &c.addr,
        ])
        .arg("--out")
        .arg(&out)
        .env("MFPRC_TOKEN", TOKEN)
        .output()
        .unwrap();
    assert!(
        study.status.success(),
        "{}",
        String::from_utf8_lossy(&study.stderr)
    );
    let (_, _, body) = get(&http, "/api/runs", &auth);
    let runs: serde_json::Value = serde_json::from_str(&body).unwrap();
    let basin = runs["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["kind"] == "study")
        .expect("the study run")["run_id"]
        .as_u64()
        .unwrap();
    let (_, _, body) = get(&http, &format!("/api/runs/{basin}"), &auth);
    let run: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(run["study"]["kind"], "basin");
    assert_eq!(run["jobs"].as_array().unwrap().len(), 4);
    assert!(
        run["jobs"][0]["initial_face"].as_u64().is_some(),
        "{}",
        run["jobs"][0]
    );
    let url = format!("http://{http}/?token={TOKEN}#run={basin}&events_max_s=1");
    let (dom, stderr) = browse(&scratch, &url, 4000, &["--dump-dom"]);
    assert!(
        dom.contains("id=\"maps\"") && dom.contains("bottom face at the start"),
        "{dom}"
    );
    assert_eq!(console_errors(&stderr), Vec::<&str>::new());
}

#[test]
fn evolve_serves_the_dashboard_of_its_embedded_coordinator() {
    use std::io::BufRead;
    let scratch = Scratch::new("dashboard-evolve");
    let spec = scratch.path("spec.toml");
    std::fs::write(&spec, test_problem_spec("zdt1", 8, 100_000, 3, 50)).unwrap();
    let mut child = Proc {
        child: std::process::Command::new(MFPRC)
            .args([
                "evolve",
                spec.to_str().unwrap(),
                "--http",
                "127.0.0.1:0",
                "--out",
            ])
            .arg(scratch.path("out"))
            .stderr(std::process::Stdio::piped())
            .stdout(std::process::Stdio::null())
            .spawn()
            .expect("mfprc evolve starts"),
        name: "evolve".into(),
    };
    // Read stderr to its end on a thread: a closed pipe would end the command.
    let stderr = child.child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            if line.starts_with("dashboard: http://") {
                let _ = tx.send(line);
            }
        }
    });
    let line = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("the dashboard address is printed");
    let (addr, token) = line
        .trim_start_matches("dashboard: http://")
        .split_once("/?token=")
        .unwrap();
    let (status, _, _) = get(addr, "/api/runs", &[]);
    assert_eq!(
        status, 401,
        "the embedded coordinator's token guards it too"
    );
    let bearer = format!("Bearer {token}");
    // The run is submitted right after the dashboard starts.
    let start = std::time::Instant::now();
    loop {
        let (status, _, body) = get(addr, "/api/runs", &[("Authorization", &bearer)]);
        assert_eq!(status, 200);
        if body.contains("\"running\"") {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no running run: {body}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill();
}

/// A GET over HTTPS, trusting only `ca`, through Python's `ssl` (the CI machine has python3):
/// (status, the start of the body); status 0 when no HTTP answer came.
fn https_get(url: &str, ca: &std::path::Path, token: Option<&str>) -> (u16, String) {
    const SCRIPT: &str = r#"
import ssl, sys, urllib.request, urllib.error
url, ca, token = sys.argv[1], sys.argv[2], sys.argv[3]
request = urllib.request.Request(url)
if token:
    request.add_header("Authorization", "Bearer " + token)
try:
    r = urllib.request.urlopen(request, context=ssl.create_default_context(cafile=ca), timeout=20)
    print(r.status)
    sys.stdout.write(r.read(4000).decode(errors="replace"))
except urllib.error.HTTPError as e:
    print(e.code)
except Exception as e:
    print(0)
    sys.stdout.write(str(e))
"#;
    let out = std::process::Command::new("python3")
        .args(["-c", SCRIPT, url])
        .arg(ca)
        .arg(token.unwrap_or(""))
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let (status, body) = text.split_once('\n').unwrap_or((&text, ""));
    (status.trim().parse().unwrap_or(0), body.to_string())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_tls_the_dashboard_serves_https_behind_the_token_and_logs_no_token() {
    let scratch = Scratch::new("dashboard-https");
    let pki = make_pki(&scratch);
    let opts = CoordinatorOptions {
        token: Some(TOKEN.into()),
        tls: Some(pki.clone()),
        http: true,
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let port = c
        .http
        .clone()
        .unwrap()
        .rsplit(':')
        .next()
        .unwrap()
        .to_string();
    let base = format!("https://localhost:{port}");
    let mut client = client_tls(&c.addr, Some(TOKEN), c.tls.as_ref().unwrap()).await;
    let run = submit(&mut client, &test_problem_spec("zdt1", 8, 1, 1, 0)).await;
    let _w = start_worker_with(
        &scratch,
        &c.addr,
        Some(TOKEN),
        2,
        "w",
        &["--tls-ca", pki.ca.to_str().unwrap()],
    );
    wait_finished_tls(&c.addr, Some(TOKEN), c.tls.as_ref(), run).await;
    // Every route: 401 without the token (the login form's page included), 200 with it.
    for path in [
        "/".to_string(),
        "/api/runs".into(),
        format!("/api/runs/{run}"),
        format!("/api/runs/{run}/figures/objectives.svg"),
        format!("/api/runs/{run}/candidates/0/replay"),
        "/api/workers".into(),
        "/api/events?max_s=1".into(),
    ] {
        let (status, body) = https_get(&format!("{base}{path}"), &pki.ca, None);
        assert_eq!(status, 401, "{path} without the token: {body}");
        let (status, body) = https_get(&format!("{base}{path}"), &pki.ca, Some("wrong"));
        assert_eq!(status, 401, "{path} with a wrong token: {body}");
    }
    let (status, body) = https_get(&format!("{base}/api/runs"), &pki.ca, Some(TOKEN));
    assert_eq!(status, 200, "{body}");
    assert!(body.contains("\"finished\""), "{body}");
    // Signing in by the address: the token travels in it, and is logged nowhere.
    let (status, body) = https_get(&format!("{base}/?token={TOKEN}"), &pki.ca, None);
    assert_eq!(status, 200, "{body}");
    // Plain HTTP on the HTTPS port gets no page.
    let (status, _, _) = get(&c.http.clone().unwrap(), "/api/runs", &[]);
    assert_ne!(status, 200);
    // A client that does not trust the CA gets nothing either.
    let other = make_pki(&Scratch::new("dashboard-other-ca"));
    let (status, body) = https_get(&format!("{base}/api/runs"), &other.ca, Some(TOKEN));
    assert_eq!(status, 0, "{body}");
    let log = std::fs::read_to_string(scratch.path("coordinator-a.log")).unwrap();
    assert!(log.contains("dashboard listening (https)"), "{log}");
    assert!(!log.contains(TOKEN), "the token is never logged");
}
