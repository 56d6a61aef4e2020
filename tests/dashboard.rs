//! The coordinator's web dashboard (`mfprc-coordinator --http`): every HTTP endpoint with
//! and without the token, and the page in headless Chromium with a finished and a running
//! run: the run list, the objective curves and the front render from live data.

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
