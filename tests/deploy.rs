//! Checks of the deployment files in `deploy/` against the binaries they start, without a
//! cluster, a container runtime or the network (docs/deploy.md).
//!
//! This file is over 800 lines because it is one test target with one set of helpers (the
//! binaries' `--help` flags, the YAML documents) for every kind of deployment file; split, each
//! part would rebuild and re-run the binaries' help for itself.
//!
//! * Kubernetes (`deploy/kubernetes`, every YAML document of every file): one image for every
//!   container, each container's flags are in its binary's `--help`, container ports are the
//!   ports of `--listen` / `--metrics-listen`, Services select a pod template and target its
//!   ports, the coordinator's probes are gRPC probes on the `--listen` port, the workers' probe
//!   is `/healthz` on the `--metrics-listen` port, `--token-file` points into the mounted
//!   Secret's key, the database is on the StatefulSet's claim, worker capacity follows the CPU
//!   limit, the security context, grace periods, the optional HPA, and the kustomization.
//! * systemd (`deploy/systemd`): `ExecStart` flags are in `--help`, `Type=notify` with a
//!   watchdog; where `systemd-analyze` exists, `security --offline=true` rates each unit at
//!   most 2.5 and `verify` is clean (on a copy whose `ExecStart` names the built binary, since
//!   `/usr/local/bin/...` does not exist here). Without `systemd-analyze` those two checks are
//!   skipped with a message.
//! * Slurm (`deploy/slurm/mfprc.sbatch`): `bash -n`, shellcheck where installed, and the flags
//!   given to the binaries. A command is found by a simple scan: on one logical line
//!   (backslash continuations joined, comment lines skipped), a word whose last path component
//!   is `mfprc-coordinator`, `mfprc-worker` or `mfprc` and that is invoked through a path
//!   (`"$MFPRC_BIN/mfprc-worker"`); every following `--flag` up to a shell operator (`|`,
//!   `;`, `&`, `&&`, `||`, a redirection) belongs to it. For `mfprc`, the first following
//!   plain word is the subcommand.
//! * Docker: `FROM` lines carry explicit version tags, a `cargo chef cook` step comes before
//!   the full source is copied, and compose.yml's commands use flags the binaries have.
//!
//! Every assertion message names the file and the field.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::Deserialize;
use serde_norway::Value;

const COORDINATOR: &str = env!("CARGO_BIN_EXE_mfprc-coordinator");
const WORKER: &str = env!("CARGO_BIN_EXE_mfprc-worker");
const MFPRC: &str = env!("CARGO_BIN_EXE_mfprc");

/// The highest `systemd-analyze security` exposure a unit may have.
const MAX_EXPOSURE: f64 = 2.5;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the repository root")
}

fn read(rel: &str) -> String {
    let path = root().join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{rel}: cannot read: {e}"))
}

/// Collects failures so one run reports all of them.
#[derive(Debug, Default)]
struct Problems(Vec<String>);

impl Problems {
    fn check(&mut self, ok: bool, msg: impl FnOnce() -> String) {
        if !ok {
            self.0.push(msg());
        }
    }

    fn push(&mut self, msg: String) {
        self.0.push(msg);
    }

    fn assert_none(self) {
        assert!(
            self.0.is_empty(),
            "{} problem(s):\n  {}",
            self.0.len(),
            self.0.join("\n  ")
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The binaries' flags

/// The path of one of the three binaries, by name.
fn binary(program: &str) -> Option<&'static str> {
    match program {
        "mfprc-coordinator" => Some(COORDINATOR),
        "mfprc-worker" => Some(WORKER),
        "mfprc" => Some(MFPRC),
        _ => None,
    }
}

/// Every `--flag` in `PROGRAM [SUBCOMMAND] --help`.
fn help_flags(program: &str, subcommand: Option<&str>) -> BTreeSet<String> {
    let exe = binary(program).unwrap_or_else(|| panic!("not an mfprc binary: {program}"));
    let mut cmd = Command::new(exe);
    if let Some(sub) = subcommand {
        cmd.arg(sub);
    }
    let out = cmd
        .arg("--help")
        .output()
        .unwrap_or_else(|e| panic!("running {program} --help: {e}"));
    assert!(
        out.status.success(),
        "`{program} {} --help` failed: {}",
        subcommand.unwrap_or(""),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let mut flags = BTreeSet::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i + 2 < bytes.len() {
        let starts_word = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'-');
        if starts_word
            && bytes[i] == b'-'
            && bytes[i + 1] == b'-'
            && bytes[i + 2].is_ascii_lowercase()
        {
            let mut j = i + 2;
            while j < bytes.len()
                && (bytes[j].is_ascii_lowercase() || bytes[j].is_ascii_digit() || bytes[j] == b'-')
            {
                j += 1;
            }
            flags.insert(text[i..j].trim_end_matches('-').to_string());
            i = j;
        } else {
            i += 1;
        }
    }
    flags
}

/// The `--flags` of an argument list (`--flag=value` counts as `--flag`).
fn flags_of(args: &[String]) -> Vec<String> {
    args.iter()
        .filter(|a| a.starts_with("--") && a.len() > 2)
        .map(|a| a.split('=').next().unwrap_or(a).to_string())
        .collect()
}

/// Checks that `program [subcommand]` knows every flag in `args`.
fn check_flags(
    p: &mut Problems,
    place: &str,
    program: &str,
    subcommand: Option<&str>,
    args: &[String],
) {
    let known = help_flags(program, subcommand);
    for flag in flags_of(args) {
        p.check(known.contains(&flag), || {
            format!(
                "{place}: {flag} is not in `{program}{}{} --help`",
                if subcommand.is_some() { " " } else { "" },
                subcommand.unwrap_or("")
            )
        });
    }
}

/// The value given to `flag` (`--flag VALUE` or `--flag=VALUE`).
fn arg_value(args: &[String], flag: &str) -> Option<String> {
    let prefix = format!("{flag}=");
    for (i, a) in args.iter().enumerate() {
        if a == flag {
            return args.get(i + 1).cloned();
        }
        if let Some(v) = a.strip_prefix(&prefix) {
            return Some(v.to_string());
        }
    }
    None
}

/// The port of `host:port`.
fn port_of(addr: &str) -> Option<u16> {
    addr.rsplit(':').next()?.parse().ok()
}

fn basename(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

// ---------------------------------------------------------------------------------------------
// Kubernetes

const KUBE: &str = "deploy/kubernetes";

#[derive(Debug)]
struct Doc {
    file: String,
    value: Value,
}

impl Doc {
    fn kind(&self) -> &str {
        self.value["kind"].as_str().unwrap_or("")
    }

    fn name(&self) -> &str {
        self.value["metadata"]["name"].as_str().unwrap_or("")
    }

    fn what(&self) -> String {
        format!("{}: {} {}", self.file, self.kind(), self.name())
    }
}

fn yaml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            yaml_files(&path, out);
        } else if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("yaml" | "yml")
        ) {
            out.push(path);
        }
    }
}

/// Every YAML document under deploy/kubernetes (multi-document files too).
fn kube_docs() -> Vec<Doc> {
    let root = root();
    let mut files = Vec::new();
    yaml_files(&root.join(KUBE), &mut files);
    assert!(!files.is_empty(), "{KUBE}: no YAML files");
    let mut docs = Vec::new();
    for path in files {
        let rel = path
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        for d in serde_norway::Deserializer::from_str(&text) {
            let value =
                Value::deserialize(d).unwrap_or_else(|e| panic!("{rel}: not valid YAML: {e}"));
            if value.is_null() {
                continue;
            }
            docs.push(Doc {
                file: rel.clone(),
                value,
            });
        }
    }
    docs
}

/// A container of a pod template.
#[derive(Debug)]
struct Container<'a> {
    doc: &'a Doc,
    /// The pod template (`metadata` + `spec`).
    template: &'a Value,
    c: &'a Value,
    program: String,
    args: Vec<String>,
}

impl Container<'_> {
    fn name(&self) -> &str {
        self.c["name"].as_str().unwrap_or("?")
    }

    fn place(&self, field: &str) -> String {
        format!("{}, containers[{}].{field}", self.doc.what(), self.name())
    }

    fn pod(&self) -> &Value {
        &self.template["spec"]
    }

    /// Container port numbers by name, and the list of numbers.
    fn ports(&self) -> (BTreeMap<String, u16>, Vec<u16>) {
        let mut named = BTreeMap::new();
        let mut numbers = Vec::new();
        for port in self.c["ports"].as_sequence().into_iter().flatten() {
            if let Some(n) = port["containerPort"].as_u64() {
                numbers.push(n as u16);
                if let Some(name) = port["name"].as_str() {
                    named.insert(name.to_string(), n as u16);
                }
            }
        }
        (named, numbers)
    }

    /// A port given as a number or a container port name.
    fn resolve_port(&self, v: &Value) -> Option<u16> {
        match v {
            Value::Number(n) => n.as_u64().map(|n| n as u16),
            Value::String(s) => self.ports().0.get(s).copied(),
            _ => None,
        }
    }
}

fn pod_template(doc: &Doc) -> Option<&Value> {
    let v = &doc.value;
    match doc.kind() {
        "Deployment" | "StatefulSet" | "DaemonSet" | "ReplicaSet" | "Job" => {
            Some(&v["spec"]["template"])
        }
        "CronJob" => Some(&v["spec"]["jobTemplate"]["spec"]["template"]),
        "Pod" => Some(v),
        _ => None,
    }
}

fn strings(v: &Value) -> Vec<String> {
    v.as_sequence()
        .into_iter()
        .flatten()
        .map(|x| match x {
            Value::String(s) => s.clone(),
            Value::Number(n) => n.to_string(),
            Value::Bool(b) => b.to_string(),
            other => serde_norway::to_string(other).unwrap().trim().to_string(),
        })
        .collect()
}

/// The image's ENTRYPOINT program (deploy/docker/Dockerfile), for containers without `command`.
fn image_entrypoint() -> String {
    let text = read("deploy/docker/Dockerfile");
    let json = text
        .lines()
        .rev()
        .find_map(|l| l.trim_start().strip_prefix("ENTRYPOINT"))
        .expect("deploy/docker/Dockerfile: no ENTRYPOINT")
        .trim();
    let words: Vec<String> = serde_json::from_str(json)
        .unwrap_or_else(|e| panic!("deploy/docker/Dockerfile: ENTRYPOINT is not a JSON list: {e}"));
    basename(&words[0]).to_string()
}

fn containers(docs: &[Doc]) -> Vec<Container<'_>> {
    let entry = image_entrypoint();
    let mut out = Vec::new();
    for doc in docs {
        let Some(template) = pod_template(doc) else {
            continue;
        };
        for key in ["initContainers", "containers"] {
            for c in template["spec"][key].as_sequence().into_iter().flatten() {
                let command = strings(&c["command"]);
                let (program, mut args) = match command.split_first() {
                    Some((p, rest)) => (basename(p).to_string(), rest.to_vec()),
                    None => (entry.clone(), Vec::new()),
                };
                args.extend(strings(&c["args"]));
                out.push(Container {
                    doc,
                    template,
                    c,
                    program,
                    args,
                });
            }
        }
    }
    out
}

fn by_program<'a>(cs: &'a [Container<'a>], program: &str) -> Vec<&'a Container<'a>> {
    let found: Vec<_> = cs.iter().filter(|c| c.program == program).collect();
    assert!(
        !found.is_empty(),
        "{KUBE}: no container runs {program} (spec.template.spec.containers[].command)"
    );
    found
}

#[test]
fn kubernetes_images_are_one_mfprc_image() {
    let docs = kube_docs();
    let cs = containers(&docs);
    let mut p = Problems::default();
    let images: BTreeSet<&str> = cs.iter().filter_map(|c| c.c["image"].as_str()).collect();
    for c in &cs {
        p.check(c.c["image"].as_str().is_some(), || {
            format!("{}: no image", c.place("image"))
        });
    }
    p.check(images.len() == 1, || {
        format!("{KUBE}: containers[].image differ: {images:?} (one image holds all binaries)")
    });
    let kustomization = docs
        .iter()
        .find(|d| d.kind() == "Kustomization")
        .expect("deploy/kubernetes/kustomization.yaml: kind Kustomization");
    let managed: BTreeSet<&str> = kustomization.value["images"]
        .as_sequence()
        .into_iter()
        .flatten()
        .filter_map(|i| i["name"].as_str())
        .collect();
    for image in &images {
        let name = image.split([':', '@']).next().unwrap_or(image);
        p.check(basename(name).starts_with("mfprc"), || {
            format!("{KUBE}: containers[].image {image} is not the mfprc image")
        });
        p.check(managed.contains(name), || {
            format!(
                "{}: images[].name has no entry for {name} (the placeholder the manifests use)",
                kustomization.file
            )
        });
    }
    p.assert_none();
}

#[test]
fn kubernetes_args_are_in_the_binaries_help() {
    let docs = kube_docs();
    let cs = containers(&docs);
    let mut p = Problems::default();
    for c in &cs {
        if binary(&c.program).is_none() {
            p.push(format!(
                "{}: {} is not mfprc-coordinator, mfprc-worker or mfprc",
                c.place("command"),
                c.program
            ));
            continue;
        }
        let (sub, args) = if c.program == "mfprc" {
            match c.args.split_first() {
                Some((s, rest)) => (Some(s.as_str()), rest.to_vec()),
                None => (None, Vec::new()),
            }
        } else {
            (None, c.args.clone())
        };
        check_flags(&mut p, &c.place("args"), &c.program, sub, &args);
    }
    by_program(&cs, "mfprc-coordinator");
    by_program(&cs, "mfprc-worker");
    p.assert_none();
}

/// Services of the manifests that select a pod template of `c`.
fn services_of<'a>(docs: &'a [Doc], c: &Container<'_>) -> Vec<&'a Doc> {
    let labels = &c.template["metadata"]["labels"];
    docs.iter()
        .filter(|d| d.kind() == "Service")
        .filter(|d| {
            let sel = d.value["spec"]["selector"].as_mapping();
            sel.is_some_and(|sel| !sel.is_empty() && sel.iter().all(|(k, v)| &labels[k] == v))
        })
        .collect()
}

#[test]
fn kubernetes_ports_services_and_probes_follow_the_args() {
    let docs = kube_docs();
    let cs = containers(&docs);
    let mut p = Problems::default();
    for c in cs
        .iter()
        .filter(|c| c.program == "mfprc-coordinator" || c.program == "mfprc-worker")
    {
        let listen = arg_value(&c.args, "--listen");
        let metrics = arg_value(&c.args, "--metrics-listen");
        let listen_port = listen.as_deref().and_then(port_of);
        let metrics_port = metrics.as_deref().and_then(port_of);
        let mut expected: BTreeSet<u16> = BTreeSet::new();
        expected.extend(listen_port);
        expected.extend(metrics_port);
        let (_, numbers) = c.ports();
        let actual: BTreeSet<u16> = numbers.iter().copied().collect();
        p.check(actual == expected, || {
            format!(
                "{}: containerPorts {actual:?} are not the ports of --listen {listen:?} / \
                 --metrics-listen {metrics:?}",
                c.place("ports")
            )
        });

        if c.program == "mfprc-coordinator" {
            p.check(listen_port.is_some(), || {
                format!("{}: no --listen HOST:PORT", c.place("args"))
            });
            p.check(metrics_port.is_some(), || {
                format!("{}: no --metrics-listen HOST:PORT", c.place("args"))
            });
            for probe in ["readinessProbe", "livenessProbe", "startupProbe"] {
                let v = &c.c[probe];
                if v.is_null() && probe == "startupProbe" {
                    continue;
                }
                let port = v["grpc"]["port"].as_u64().map(|n| n as u16);
                p.check(port.is_some() && port == listen_port, || {
                    format!(
                        "{}: not a grpc probe on the --listen port {listen_port:?} (grpc.port {port:?})",
                        c.place(probe)
                    )
                });
            }
            // The coordinator's Service exposes gRPC and metrics.
            let services = services_of(&docs, c);
            p.check(!services.is_empty(), || {
                format!(
                    "{}: no Service selects this pod template's labels",
                    c.place("")
                )
            });
            let mut targeted = BTreeSet::new();
            for s in &services {
                for port in s.value["spec"]["ports"].as_sequence().into_iter().flatten() {
                    let target = if port["targetPort"].is_null() {
                        &port["port"]
                    } else {
                        &port["targetPort"]
                    };
                    match c.resolve_port(target) {
                        Some(n) if actual.contains(&n) => {
                            targeted.insert(n);
                        }
                        other => p.push(format!(
                            "{}, spec.ports[{}].targetPort {target:?}: no such container port \
                             of {} (resolved {other:?})",
                            s.what(),
                            port["name"].as_str().unwrap_or("?"),
                            c.place("ports")
                        )),
                    }
                }
            }
            p.check(targeted == expected, || {
                format!(
                    "{}: spec.ports target {targeted:?}, not the --listen and --metrics-listen \
                     ports {expected:?}",
                    services
                        .first()
                        .map_or_else(|| format!("{KUBE}: Service"), |s| s.what())
                )
            });
        } else {
            p.check(metrics_port.is_some(), || {
                format!(
                    "{}: no --metrics-listen HOST:PORT (the liveness probe needs it)",
                    c.place("args")
                )
            });
            let probe = &c.c["livenessProbe"]["httpGet"];
            let path = probe["path"].as_str();
            let port = c.resolve_port(&probe["port"]);
            p.check(path == Some("/healthz"), || {
                format!(
                    "{}: path {path:?}, want /healthz",
                    c.place("livenessProbe.httpGet")
                )
            });
            p.check(port.is_some() && port == metrics_port, || {
                format!(
                    "{}: port {port:?} is not the --metrics-listen port {metrics_port:?}",
                    c.place("livenessProbe.httpGet")
                )
            });
        }
    }
    // Every Service selects some pod template.
    for s in docs.iter().filter(|d| d.kind() == "Service") {
        let selects = cs
            .iter()
            .any(|c| services_of(&docs, c).iter().any(|x| std::ptr::eq(*x, s)));
        p.check(selects, || {
            format!("{}: spec.selector matches no pod template", s.what())
        });
    }
    p.assert_none();
}

#[test]
fn kubernetes_token_file_is_the_mounted_secret_key() {
    let docs = kube_docs();
    let cs = containers(&docs);
    let mut p = Problems::default();
    for c in cs
        .iter()
        .filter(|c| c.program == "mfprc-coordinator" || c.program == "mfprc-worker")
    {
        p.check(arg_value(&c.args, "--token").is_none(), || {
            format!(
                "{}: --token puts the secret on the command line; use --token-file",
                c.place("args")
            )
        });
        let Some(file) = arg_value(&c.args, "--token-file") else {
            p.push(format!(
                "{}: no --token-file (the token comes from a Secret file)",
                c.place("args")
            ));
            continue;
        };
        let mount = c.c["volumeMounts"]
            .as_sequence()
            .into_iter()
            .flatten()
            .find_map(|m| {
                let path = m["mountPath"].as_str()?;
                if let Some(sub) = m["subPath"].as_str() {
                    return (file == path).then(|| (m, sub.to_string()));
                }
                let rest = file.strip_prefix(path.trim_end_matches('/'))?;
                let rest = rest.strip_prefix('/')?;
                Some((m, rest.to_string()))
            });
        let Some((mount, rel)) = mount else {
            p.push(format!(
                "{}: no volumeMount holds --token-file {file}",
                c.place("volumeMounts")
            ));
            continue;
        };
        let vol_name = mount["name"].as_str().unwrap_or("");
        let volume = c.pod()["volumes"]
            .as_sequence()
            .into_iter()
            .flatten()
            .find(|v| v["name"].as_str() == Some(vol_name));
        let Some(secret) = volume.map(|v| &v["secret"]).filter(|s| !s.is_null()) else {
            p.push(format!(
                "{}, spec.volumes[{vol_name}]: not a secret volume (it holds --token-file {file})",
                c.doc.what()
            ));
            continue;
        };
        let secret_name = secret["secretName"].as_str().unwrap_or("");
        let key = match secret["items"].as_sequence() {
            Some(items) => items
                .iter()
                .find(|i| i["path"].as_str() == Some(rel.as_str()))
                .and_then(|i| i["key"].as_str())
                .map(str::to_string),
            None => Some(rel.clone()),
        };
        let Some(key) = key else {
            p.push(format!(
                "{}, spec.volumes[{vol_name}].secret.items: no item has path {rel}",
                c.doc.what()
            ));
            continue;
        };
        let Some(doc) = docs
            .iter()
            .find(|d| d.kind() == "Secret" && d.name() == secret_name)
        else {
            p.push(format!(
                "{}, spec.volumes[{vol_name}].secret.secretName: no Secret {secret_name} in {KUBE}",
                c.doc.what()
            ));
            continue;
        };
        let in_data = !doc.value["data"][key.as_str()].is_null();
        let value = doc.value["stringData"][key.as_str()].as_str();
        p.check(in_data || value.is_some(), || {
            format!(
                "{}: stringData/data has no key {key} (--token-file {file} in {})",
                doc.what(),
                c.place("args")
            )
        });
        if let Some(v) = value {
            let looks_real = v.len() >= 32 && v.chars().all(|ch| ch.is_ascii_hexdigit());
            p.check(!looks_real, || {
                format!(
                    "{}: stringData.{key} looks like a real token; keep a placeholder in the repository",
                    doc.what()
                )
            });
        }
    }
    p.assert_none();
}

/// A CPU quantity ("2", "1500m") in millicores.
fn millicores(v: &Value) -> Option<u64> {
    let s = match v {
        Value::Number(n) => n.to_string(),
        Value::String(s) => s.clone(),
        _ => return None,
    };
    match s.strip_suffix('m') {
        Some(m) => m.parse().ok(),
        None => s.parse::<f64>().ok().map(|c| (c * 1000.0).round() as u64),
    }
}

#[test]
fn kubernetes_workloads_are_hardened_sized_and_drained() {
    let docs = kube_docs();
    let cs = containers(&docs);
    let mut p = Problems::default();
    for c in &cs {
        let pod_sc = &c.pod()["securityContext"];
        let sc = &c.c["securityContext"];
        let either = |k: &str| {
            if sc[k].is_null() {
                pod_sc[k].clone()
            } else {
                sc[k].clone()
            }
        };
        p.check(either("runAsNonRoot").as_bool() == Some(true), || {
            format!("{}: runAsNonRoot is not true", c.place("securityContext"))
        });
        p.check(
            either("seccompProfile")["type"].as_str() == Some("RuntimeDefault"),
            || {
                format!(
                    "{}: seccompProfile.type is not RuntimeDefault",
                    c.place("securityContext")
                )
            },
        );
        p.check(sc["readOnlyRootFilesystem"].as_bool() == Some(true), || {
            format!(
                "{}: readOnlyRootFilesystem is not true",
                c.place("securityContext")
            )
        });
        p.check(
            sc["allowPrivilegeEscalation"].as_bool() == Some(false),
            || {
                format!(
                    "{}: allowPrivilegeEscalation is not false",
                    c.place("securityContext")
                )
            },
        );
        let drops = strings(&sc["capabilities"]["drop"]);
        p.check(drops.iter().any(|d| d == "ALL"), || {
            format!(
                "{}: capabilities.drop does not contain ALL",
                c.place("securityContext")
            )
        });
        let grace = c.pod()["terminationGracePeriodSeconds"].as_f64();
        match c.program.as_str() {
            "mfprc-worker" => {
                // Default drain timeout: deploy/config/worker.toml's.
                let drain = arg_value(&c.args, "--drain-timeout-s")
                    .and_then(|v| v.parse::<f64>().ok())
                    .unwrap_or_else(worker_config_drain_s);
                p.check(grace.is_some_and(|g| g > drain), || {
                    format!(
                        "{}, spec.template.spec.terminationGracePeriodSeconds {grace:?}: must exceed \
                         the worker's drain timeout {drain} s",
                        c.doc.what()
                    )
                });
                let req = millicores(&c.c["resources"]["requests"]["cpu"]);
                let lim = millicores(&c.c["resources"]["limits"]["cpu"]);
                p.check(lim.is_some() && req == lim, || {
                    format!(
                        "{}: requests.cpu {req:?} m and limits.cpu {lim:?} m must be set and equal \
                         (one evaluation keeps a CPU busy)",
                        c.place("resources")
                    )
                });
                let from_arg = arg_value(&c.args, "--capacity").and_then(|v| v.parse::<u64>().ok());
                let from_env = c.c["env"]
                    .as_sequence()
                    .into_iter()
                    .flatten()
                    .find(|e| e["name"].as_str() == Some("MFPRC_CAPACITY"))
                    .map(|e| &e["valueFrom"]["resourceFieldRef"]);
                let env_ok = from_env.is_some_and(|r| {
                    r["resource"].as_str() == Some("limits.cpu")
                        && r["containerName"].as_str().is_none_or(|n| n == c.name())
                });
                let arg_ok = from_arg.zip(lim).is_some_and(|(cap, l)| cap * 1000 == l);
                p.check(env_ok || arg_ok, || {
                    format!(
                        "{}: capacity must follow limits.cpu (env MFPRC_CAPACITY from \
                         resourceFieldRef limits.cpu, or --capacity = limits.cpu)",
                        c.place("env")
                    )
                });
            }
            "mfprc-coordinator" => {
                p.check(grace.is_some_and(|g| g >= 10.0), || {
                    format!(
                        "{}, spec.template.spec.terminationGracePeriodSeconds {grace:?}: give the \
                         coordinator time to close its database",
                        c.doc.what()
                    )
                });
                p.check(c.doc.kind() == "StatefulSet", || {
                    format!("{}: the coordinator runs in a StatefulSet", c.doc.what())
                });
                let replicas = c.doc.value["spec"]["replicas"].as_u64();
                p.check(replicas == Some(1), || {
                    format!("{}: spec.replicas {replicas:?}, must be 1", c.doc.what())
                });
                // The database lives on a claim of the StatefulSet.
                let db = arg_value(&c.args, "--database").unwrap_or_default();
                let claims: BTreeSet<&str> = c.doc.value["spec"]["volumeClaimTemplates"]
                    .as_sequence()
                    .into_iter()
                    .flatten()
                    .filter_map(|t| t["metadata"]["name"].as_str())
                    .collect();
                let on_claim = c.c["volumeMounts"]
                    .as_sequence()
                    .into_iter()
                    .flatten()
                    .any(|m| {
                        let path = m["mountPath"].as_str().unwrap_or("/nowhere");
                        db.starts_with(&format!("{}/", path.trim_end_matches('/')))
                            && m["name"].as_str().is_some_and(|n| claims.contains(n))
                    });
                p.check(on_claim, || {
                    format!(
                        "{}: --database {db:?} is not under a volumeMount of a \
                         spec.volumeClaimTemplates claim {claims:?}",
                        c.place("volumeMounts")
                    )
                });
            }
            _ => {}
        }
    }
    p.assert_none();
}

fn worker_config_drain_s() -> f64 {
    let text = read("deploy/config/worker.toml");
    let t: toml::Table = toml::from_str(&text).expect("deploy/config/worker.toml: TOML");
    t.get("drain_timeout_s")
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .expect("deploy/config/worker.toml: drain_timeout_s")
}

#[test]
fn kubernetes_hpa_scales_workers_on_the_queue() {
    let docs = kube_docs();
    let cs = containers(&docs);
    let workers: BTreeSet<&str> = by_program(&cs, "mfprc-worker")
        .iter()
        .filter(|c| c.doc.kind() == "Deployment")
        .map(|c| c.doc.name())
        .collect();
    let mut p = Problems::default();
    let hpas: Vec<_> = docs
        .iter()
        .filter(|d| d.kind() == "HorizontalPodAutoscaler")
        .collect();
    p.check(!hpas.is_empty(), || {
        format!("{KUBE}: no HorizontalPodAutoscaler (hpa.yaml)")
    });
    for h in hpas {
        let target = &h.value["spec"]["scaleTargetRef"];
        p.check(
            target["kind"].as_str() == Some("Deployment")
                && target["name"].as_str().is_some_and(|n| workers.contains(n)),
            || {
                format!(
                    "{}: spec.scaleTargetRef {target:?} is not the workers' Deployment {workers:?}",
                    h.what()
                )
            },
        );
        let external: Vec<&str> = h.value["spec"]["metrics"]
            .as_sequence()
            .into_iter()
            .flatten()
            .filter(|m| m["type"].as_str() == Some("External"))
            .filter_map(|m| m["external"]["metric"]["name"].as_str())
            .collect();
        p.check(external.contains(&"mfprc_queue_depth"), || {
            format!(
                "{}: spec.metrics has no External metric mfprc_queue_depth ({external:?})",
                h.what()
            )
        });
    }
    p.assert_none();
}

#[test]
fn kubernetes_kustomization_lists_existing_files() {
    let docs = kube_docs();
    let k = docs
        .iter()
        .find(|d| d.kind() == "Kustomization")
        .expect("deploy/kubernetes/kustomization.yaml: kind Kustomization");
    let dir = root().join(KUBE);
    let mut p = Problems::default();
    let resources = strings(&k.value["resources"]);
    p.check(!resources.is_empty(), || {
        format!("{}: resources is empty", k.file)
    });
    for r in &resources {
        let path = dir.join(r);
        p.check(
            path.is_file() || path.join("kustomization.yaml").is_file(),
            || format!("{}: resources lists {r}, which does not exist", k.file),
        );
    }
    p.check(!resources.iter().any(|r| r == "hpa.yaml"), || {
        format!(
            "{}: resources lists hpa.yaml; it needs prometheus-adapter and stays optional",
            k.file
        )
    });
    let mut files = Vec::new();
    yaml_files(&dir, &mut files);
    for f in files {
        let name = f.strip_prefix(&dir).unwrap().to_string_lossy().into_owned();
        if name == "kustomization.yaml" || name == "hpa.yaml" {
            continue;
        }
        p.check(resources.contains(&name), || {
            format!("{}: resources does not list {name}", k.file)
        });
    }
    p.assert_none();

    // kubectl's built-in kustomize renders it offline, where kubectl is installed.
    match Command::new("kubectl")
        .args(["kustomize", &dir.to_string_lossy()])
        .output()
    {
        Ok(out) => assert!(
            out.status.success(),
            "{}: `kubectl kustomize {KUBE}` failed: {}",
            k.file,
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(_) => eprintln!("kubectl not found: `kubectl kustomize {KUBE}` not run"),
    }
}

// ---------------------------------------------------------------------------------------------
// systemd

const UNITS: [&str; 2] = [
    "deploy/systemd/mfprc-coordinator.service",
    "deploy/systemd/mfprc-worker.service",
];

/// `Section.Key` -> values, in order (continuation lines joined, comments dropped).
fn parse_unit(text: &str) -> BTreeMap<String, Vec<String>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut section = String::new();
    let mut pending = String::new();
    for raw in text.lines() {
        let line = raw.trim();
        if pending.is_empty() && (line.is_empty() || line.starts_with('#') || line.starts_with(';'))
        {
            continue;
        }
        if let Some(cont) = line.strip_suffix('\\') {
            pending.push_str(cont);
            pending.push(' ');
            continue;
        }
        let full = format!("{pending}{line}");
        pending.clear();
        if let Some(name) = full.strip_prefix('[').and_then(|f| f.strip_suffix(']')) {
            section = name.to_string();
        } else if let Some((k, v)) = full.split_once('=') {
            out.entry(format!("{section}.{}", k.trim()))
                .or_default()
                .push(v.trim().to_string());
        }
    }
    out
}

fn unit_value<'a>(u: &'a BTreeMap<String, Vec<String>>, key: &str) -> Option<&'a str> {
    u.get(key).and_then(|v| v.last()).map(String::as_str)
}

/// A systemd time span in seconds ("90", "90s", "1min 30s", "infinity" = None).
fn seconds(span: &str) -> Option<f64> {
    let mut total = 0.0;
    for part in span.split_whitespace() {
        let split = part
            .find(|ch: char| !(ch.is_ascii_digit() || ch == '.'))
            .unwrap_or(part.len());
        let (n, unit) = part.split_at(split);
        let n: f64 = n.parse().ok()?;
        total += n * match unit {
            "" | "s" | "sec" => 1.0,
            "ms" | "msec" => 0.001,
            "m" | "min" => 60.0,
            "h" | "hr" => 3600.0,
            _ => return None,
        };
    }
    Some(total)
}

/// ExecStart split into words, without systemd's prefixes (`-`, `@`, `:`, `+`, `!`).
fn exec_start(file: &str, u: &BTreeMap<String, Vec<String>>) -> Vec<String> {
    let line = unit_value(u, "Service.ExecStart")
        .unwrap_or_else(|| panic!("{file}: [Service] ExecStart missing"));
    let line = line.trim_start_matches(['-', '@', ':', '+', '!']);
    line.split_whitespace().map(str::to_string).collect()
}

#[test]
fn systemd_units_use_known_flags_notify_and_watchdog() {
    let mut p = Problems::default();
    for file in UNITS {
        let u = parse_unit(&read(file));
        let words = exec_start(file, &u);
        let program = basename(&words[0]).to_string();
        if binary(&program).is_none() || program == "mfprc" {
            p.push(format!("{file}: ExecStart runs {program}, not a daemon"));
            continue;
        }
        check_flags(
            &mut p,
            &format!("{file}: ExecStart"),
            &program,
            None,
            &words[1..],
        );
        p.check(unit_value(&u, "Service.Type") == Some("notify"), || {
            format!("{file}: [Service] Type is not notify")
        });
        p.check(
            unit_value(&u, "Service.NotifyAccess") == Some("main"),
            || format!("{file}: [Service] NotifyAccess is not main"),
        );
        let watchdog = unit_value(&u, "Service.WatchdogSec").and_then(seconds);
        p.check(watchdog.is_some_and(|w| w > 0.0), || {
            format!("{file}: [Service] WatchdogSec is not a positive time ({watchdog:?})")
        });
        p.check(unit_value(&u, "Service.UMask") == Some("0077"), || {
            format!("{file}: [Service] UMask is not 0077")
        });
        if program == "mfprc-worker" {
            let stop = unit_value(&u, "Service.TimeoutStopSec").and_then(seconds);
            let drain = worker_config_drain_s();
            p.check(stop.is_some_and(|s| s > drain), || {
                format!(
                    "{file}: [Service] TimeoutStopSec {stop:?} must exceed drain_timeout_s {drain} \
                     of deploy/config/worker.toml"
                )
            });
            p.check(unit_value(&u, "Service.MemoryMax").is_some(), || {
                format!("{file}: [Service] MemoryMax missing")
            });
        }
    }
    p.assert_none();
}

/// `systemd-analyze` where installed, or None (with a message) to skip.
fn systemd_analyze(what: &str) -> Option<()> {
    match Command::new("systemd-analyze").arg("--version").output() {
        Ok(out) if out.status.success() => Some(()),
        _ => {
            eprintln!("systemd-analyze not found: `systemd-analyze {what}` skipped");
            None
        }
    }
}

#[test]
fn systemd_analyze_security_rates_each_unit_at_most_2_5() {
    if systemd_analyze("security --offline=true").is_none() {
        return;
    }
    let mut p = Problems::default();
    for file in UNITS {
        let out = Command::new("systemd-analyze")
            .args(["security", "--offline=true", "--no-pager"])
            .arg(root().join(file))
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        if !out.status.success() && stderr.contains("offline") {
            eprintln!("systemd-analyze has no --offline (systemd < 250): {file} not rated");
            continue;
        }
        let level = stdout
            .lines()
            .find_map(|l| l.split_once("Overall exposure level for "))
            .and_then(|(_, rest)| rest.split_once(": "))
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .and_then(|n| n.parse::<f64>().ok());
        match level {
            Some(level) => {
                eprintln!("{file}: systemd-analyze security exposure {level}");
                p.check(level <= MAX_EXPOSURE, || {
                    format!(
                        "{file}: `systemd-analyze security --offline=true` rates it {level}, \
                         above {MAX_EXPOSURE}"
                    )
                });
            }
            None => p.push(format!(
                "{file}: no \"Overall exposure level\" in `systemd-analyze security --offline=true`: \
                 {stdout}{stderr}"
            )),
        }
    }
    p.assert_none();
}

#[test]
fn systemd_analyze_verify_is_clean() {
    if systemd_analyze("verify").is_none() {
        return;
    }
    let dir = tempfile::Builder::new()
        .prefix("mfprc-deploy-units-")
        .tempdir()
        .unwrap();
    let mut p = Problems::default();
    for file in UNITS {
        // /usr/local/bin/mfprc-* does not exist here: verify a copy that runs the built binary.
        let text = read(file);
        let u = parse_unit(&text);
        let program = basename(&exec_start(file, &u)[0]).to_string();
        let exe = binary(&program).unwrap_or_else(|| panic!("{file}: ExecStart runs {program}"));
        let rewritten: String = text
            .lines()
            .map(|l| {
                if l.starts_with("ExecStart=") {
                    l.replace(&format!("/usr/local/bin/{program}"), exe)
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n";
        let name = basename(file);
        let copy = dir.path().join(name);
        std::fs::write(&copy, rewritten).unwrap();
        let out = Command::new("systemd-analyze")
            .arg("verify")
            .arg(&copy)
            .output()
            .unwrap();
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let about_unit: Vec<&str> = all.lines().filter(|l| l.contains(name)).collect();
        p.check(out.status.success() && about_unit.is_empty(), || {
            format!(
                "{file}: `systemd-analyze verify` (ExecStart={exe}) failed ({}): {all}",
                out.status
            )
        });
    }
    p.assert_none();
}

// ---------------------------------------------------------------------------------------------
// Slurm

const SBATCH: &str = "deploy/slurm/mfprc.sbatch";

/// One invocation found in a shell script: program, subcommand (for `mfprc`), its words.
#[derive(Debug)]
struct Invocation {
    line: usize,
    program: String,
    subcommand: Option<String>,
    args: Vec<String>,
}

/// Logical lines (continuations joined) with the number of their first line; comment lines
/// dropped.
fn logical_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in text.lines().enumerate() {
        if pending.is_none() && raw.trim_start().starts_with('#') {
            continue;
        }
        let (start, mut acc) = pending.take().unwrap_or((i + 1, String::new()));
        match raw.strip_suffix('\\') {
            Some(cont) => {
                acc.push_str(cont);
                acc.push(' ');
                pending = Some((start, acc));
            }
            None => {
                acc.push_str(raw);
                out.push((start, acc));
            }
        }
    }
    if let Some(p) = pending {
        out.push(p);
    }
    out
}

fn is_operator(word: &str) -> bool {
    matches!(word, "|" | "||" | "&&" | ";" | "&" | ";;")
        || word.starts_with('>')
        || word.starts_with('<')
        || word.starts_with("2>")
        || word.starts_with("&>")
        || word.starts_with("1>")
}

/// The invocations of the three binaries in a shell script (see the module doc).
fn invocations(text: &str) -> Vec<Invocation> {
    let mut out = Vec::new();
    for (line, logical) in logical_lines(text) {
        let words: Vec<&str> = logical.split_whitespace().collect();
        for (i, w) in words.iter().enumerate() {
            let w = w.trim_matches(|ch| matches!(ch, '"' | '\'' | '(' | ')' | ';'));
            if !w.contains('/') {
                continue;
            }
            let program = basename(w);
            if binary(program).is_none() {
                continue;
            }
            let mut args = Vec::new();
            for next in &words[i + 1..] {
                if is_operator(next) {
                    break;
                }
                // A word closing a `bash -c '...'` string or a `$(...)` ends the command too.
                let closes = next.ends_with('\'')
                    || next.ends_with(';')
                    || next.matches(')').count() > next.matches('(').count();
                let clean = next.trim_matches(|ch| matches!(ch, '"' | '\'' | '(' | ')' | ';'));
                args.push(clean.to_string());
                if closes {
                    break;
                }
            }
            let subcommand = if program == "mfprc" {
                args.iter().find(|a| !a.starts_with('-')).cloned()
            } else {
                None
            };
            out.push(Invocation {
                line,
                program: program.to_string(),
                subcommand,
                args,
            });
        }
    }
    out
}

#[test]
fn slurm_script_parses_and_passes_known_flags() {
    let path = root().join(SBATCH);
    let out = Command::new("bash")
        .arg("-n")
        .arg(&path)
        .output()
        .expect("running bash -n");
    assert!(
        out.status.success(),
        "{SBATCH}: `bash -n` failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    match Command::new("shellcheck").arg(&path).output() {
        Ok(out) => assert!(
            out.status.success(),
            "{SBATCH}: shellcheck reports:\n{}",
            String::from_utf8_lossy(&out.stdout)
        ),
        Err(_) => eprintln!("shellcheck not found: {SBATCH} not linted"),
    }

    let text = read(SBATCH);
    let calls = invocations(&text);
    let mut p = Problems::default();
    for call in &calls {
        check_flags(
            &mut p,
            &format!("{SBATCH}:{}: {}", call.line, call.program),
            &call.program,
            call.subcommand.as_deref(),
            &call.args,
        );
    }
    let find = |program: &str, sub: Option<&str>| {
        calls
            .iter()
            .filter(|c| c.program == program && c.subcommand.as_deref() == sub)
            .collect::<Vec<_>>()
    };
    let coordinators = find("mfprc-coordinator", None);
    p.check(coordinators.len() == 1, || {
        format!(
            "{SBATCH}: {} mfprc-coordinator invocations found, want 1",
            coordinators.len()
        )
    });
    for c in &coordinators {
        p.check(arg_value(&c.args, "--listen").as_deref() == Some("0.0.0.0:0"), || {
            format!(
                "{SBATCH}:{}: mfprc-coordinator --listen must be 0.0.0.0:0 (port picked by the coordinator)",
                c.line
            )
        });
        for flag in ["--addr-file", "--database", "--token-file"] {
            p.check(arg_value(&c.args, flag).is_some(), || {
                format!("{SBATCH}:{}: mfprc-coordinator has no {flag}", c.line)
            });
        }
    }
    let workers = find("mfprc-worker", None);
    p.check(workers.len() == 1, || {
        format!(
            "{SBATCH}: {} mfprc-worker invocations found, want 1",
            workers.len()
        )
    });
    for w in &workers {
        for flag in ["--coordinator", "--capacity", "--token-file"] {
            p.check(arg_value(&w.args, flag).is_some(), || {
                format!("{SBATCH}:{}: mfprc-worker has no {flag}", w.line)
            });
        }
    }
    p.check(!find("mfprc", Some("submit")).is_empty(), || {
        format!("{SBATCH}: no `mfprc submit`")
    });
    p.assert_none();
}

// ---------------------------------------------------------------------------------------------
// Docker

const DOCKERFILE: &str = "deploy/docker/Dockerfile";

/// An image reference pinned to a version: a digest, or a tag with a dotted version or an
/// 8-digit date (`rust:1.95.0-bookworm`, `debian:12.12-slim`, `debian:bookworm-20250929-slim`).
fn pinned(image: &str) -> bool {
    if image.contains("@sha256:") {
        return true;
    }
    let last = basename(image);
    let Some((_, tag)) = last.split_once(':') else {
        return false;
    };
    if tag == "latest" {
        return false;
    }
    tag.split('-').any(|part| {
        let dotted = part.split('.').count() >= 2
            && part
                .split('.')
                .all(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()));
        let date = part.len() == 8 && part.chars().all(|c| c.is_ascii_digit());
        dotted || date
    })
}

#[test]
fn dockerfile_pins_images_and_cooks_dependencies_first() {
    let text = read(DOCKERFILE);
    let mut p = Problems::default();
    let mut stages: Vec<String> = Vec::new();
    // Per stage: (first line, lines).
    let mut blocks: Vec<Vec<(usize, String)>> = Vec::new();
    for (n, line) in logical_lines(&text) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(first) = words.first() else { continue };
        if first.eq_ignore_ascii_case("FROM") {
            let rest: Vec<&str> = words[1..]
                .iter()
                .copied()
                .filter(|w| !w.starts_with("--"))
                .collect();
            let image = rest.first().copied().unwrap_or("");
            if !stages.iter().any(|s| s == image) {
                p.check(pinned(image), || {
                    format!(
                        "{DOCKERFILE}:{n}: FROM {image} has no explicit version tag or digest \
                         (no `latest`, no bare major such as `1-bookworm`)"
                    )
                });
            }
            if let (Some(kw), Some(name)) = (rest.get(1), rest.get(2))
                && kw.eq_ignore_ascii_case("AS")
            {
                stages.push(name.to_string());
            }
            blocks.push(Vec::new());
        }
        if let Some(b) = blocks.last_mut() {
            b.push((n, line.clone()));
        }
    }
    p.check(blocks.len() >= 2, || {
        format!("{DOCKERFILE}: FROM: want build stages and a runtime stage")
    });
    let is_full_copy = |l: &str| {
        let w: Vec<&str> = l.split_whitespace().collect();
        w.len() == 3 && w[0].eq_ignore_ascii_case("COPY") && w[1] == "."
    };
    let build = blocks
        .iter()
        .find(|b| b.iter().any(|(_, l)| l.contains("cargo build")));
    match build {
        None => p.push(format!("{DOCKERFILE}: RUN: no stage runs `cargo build`")),
        Some(b) => {
            let cook = b.iter().position(|(_, l)| l.contains("cargo chef cook"));
            let copy = b.iter().position(|(_, l)| is_full_copy(l));
            let cargo = b.iter().position(|(_, l)| l.contains("cargo build"));
            let line = b[0].0;
            p.check(
                matches!((cook, copy, cargo), (Some(k), Some(c), Some(g)) if k < c && c < g),
                || {
                    format!(
                        "{DOCKERFILE}:{line}: the build stage must RUN `cargo chef cook` before \
                         `COPY . .` (the full source) and `cargo build` after it"
                    )
                },
            );
        }
    }
    let recipe = blocks.iter().any(|b| {
        b.iter().any(|(_, l)| l.contains("cargo chef prepare"))
            && b.iter().any(|(_, l)| is_full_copy(l))
    });
    p.check(recipe, || {
        format!("{DOCKERFILE}: RUN: no planner stage runs `cargo chef prepare` on the source")
    });
    // The runtime stage: non-root, robots/ shipped, the command's flags known.
    if let Some(runtime) = blocks.last() {
        let user = runtime
            .iter()
            .rev()
            .find_map(|(_, l)| l.strip_prefix("USER "))
            .map(str::trim);
        p.check(
            user.is_some_and(|u| !u.is_empty() && u != "root" && !u.starts_with('0')),
            || format!("{DOCKERFILE}: USER {user:?}: the runtime stage must not run as root"),
        );
        p.check(
            runtime.iter().any(|(_, l)| l.starts_with("COPY robots ")),
            || format!("{DOCKERFILE}: COPY robots: the runtime stage must ship robots/"),
        );
        if let Some((n, cmd)) = runtime
            .iter()
            .rev()
            .find_map(|(n, l)| l.strip_prefix("CMD ").map(|c| (n, c)))
        {
            let args: Vec<String> = serde_json::from_str(cmd.trim())
                .unwrap_or_else(|e| panic!("{DOCKERFILE}:{n}: CMD is not a JSON list: {e}"));
            check_flags(
                &mut p,
                &format!("{DOCKERFILE}:{n}: CMD"),
                &image_entrypoint(),
                None,
                &args,
            );
        }
    }
    p.assert_none();
}

#[test]
fn compose_commands_use_known_flags() {
    let file = "deploy/docker/compose.yml";
    let compose: Value = serde_norway::from_str(&read(file)).expect("compose.yml: YAML");
    let services = compose["services"]
        .as_mapping()
        .unwrap_or_else(|| panic!("{file}: no services"));
    let entry = image_entrypoint();
    let mut p = Problems::default();
    let mut seen = BTreeSet::new();
    for (name, s) in services {
        let name = name.as_str().unwrap_or("?");
        let entrypoint = strings(&s["entrypoint"]);
        let program = entrypoint
            .first()
            .map_or(entry.clone(), |e| basename(e).to_string());
        let mut args: Vec<String> = entrypoint.iter().skip(1).cloned().collect();
        args.extend(strings(&s["command"]));
        check_flags(
            &mut p,
            &format!("{file}: services.{name}.command"),
            &program,
            None,
            &args,
        );
        seen.insert(program.clone());
        let test = strings(&s["healthcheck"]["test"]);
        let test: Vec<&str> = test.iter().map(String::as_str).collect();
        if let ["CMD", prog, rest @ ..] = test.as_slice() {
            let prog = basename(prog);
            let (sub, rest) = match rest {
                [sub, tail @ ..] if prog == "mfprc" => (Some(*sub), tail),
                _ => (None, rest),
            };
            if binary(prog).is_some() {
                check_flags(
                    &mut p,
                    &format!("{file}: services.{name}.healthcheck.test"),
                    prog,
                    sub,
                    &rest.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
                );
            }
        }
        if program == "mfprc-worker" {
            let drain = arg_value(&args, "--drain-timeout-s")
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or_else(worker_config_drain_s);
            let grace = s["stop_grace_period"].as_str().and_then(seconds);
            p.check(grace.is_some_and(|g| g > drain), || {
                format!(
                    "{file}: services.{name}.stop_grace_period {grace:?} must exceed the drain \
                     timeout {drain} s"
                )
            });
        }
    }
    for program in ["mfprc-coordinator", "mfprc-worker"] {
        p.check(seen.contains(program), || {
            format!("{file}: services: none runs {program}")
        });
    }
    p.assert_none();
}

#[test]
fn the_scanners_find_what_they_should() {
    // The shell scan on a known line, so a broken scanner cannot pass vacuously.
    let calls = invocations(
        "x=$(\"$B/mfprc\" submit --quick --coordinator \"$u\" --quiet)\n\
         srun -n1 bash -c 'exec \"$B/mfprc-worker\" --capacity \"$N\" --name a' \\\n  >log 2>&1 &\n\
         # \"$B/mfprc-coordinator\" --commented-out\n",
    );
    assert_eq!(calls.len(), 2, "{calls:?}");
    assert_eq!(calls[0].subcommand.as_deref(), Some("submit"));
    assert_eq!(
        flags_of(&calls[0].args),
        ["--quick", "--coordinator", "--quiet"]
    );
    assert_eq!(flags_of(&calls[1].args), ["--capacity", "--name"]);
    assert!(pinned("rust:1.95.0-bookworm"));
    assert!(pinned("debian:bookworm-20250929-slim"));
    assert!(pinned("debian@sha256:0123"));
    assert!(!pinned("rust:1-bookworm"));
    assert!(!pinned("debian:latest"));
    assert!(!pinned("debian"));
    assert_eq!(seconds("1min 30s"), Some(90.0));
    assert!(help_flags("mfprc-worker", None).contains("--coordinator"));
}
