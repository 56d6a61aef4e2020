//! `--replay FILE.html` of `simulate`, `reproduce` and `study`: where a replay is written and
//! how densely it is recorded (the page itself is `mfprc-replay`'s).

use std::path::{Path, PathBuf};

use anyhow::Context;
use mfprc_replay::{Replay, ReplayConfig, ReplayRecorder, ReplayRobot};
use mfprc_tensegrity::BodyModel;

/// The replay flags.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// Also write a 3D replay: one self-contained HTML file that plays offline in a browser.
    #[arg(long, value_name = "FILE.html")]
    pub replay: Option<PathBuf>,
    /// Replay frames: every this-many-th control step (2: 50 frames per simulated second).
    #[arg(long, default_value_t = 2, value_name = "N")]
    pub replay_every: usize,
}

impl ReplayArgs {
    /// How densely to record.
    pub fn config(&self) -> anyhow::Result<ReplayConfig> {
        anyhow::ensure!(self.replay_every >= 1, "--replay-every must be at least 1");
        Ok(ReplayConfig {
            every: self.replay_every,
            ..ReplayConfig::default()
        })
    }

    /// A recorder for `model`'s body, drawn from its own topology (None without
    /// `--replay`).
    pub fn recorder(&self, model: &BodyModel) -> anyhow::Result<Option<ReplayRecorder>> {
        if self.replay.is_none() {
            return Ok(None);
        }
        let robot = ReplayRobot::for_body(model)
            .map_err(anyhow::Error::msg)
            .context("building the robot for the replay")?;
        Ok(Some(ReplayRecorder::new(robot, self.config()?)))
    }
}

/// Writes `replay` as `path` and says where and how big.
pub fn write_replay(path: &Path, replay: &Replay, title: &str) -> anyhow::Result<()> {
    let html = replay.to_html(title);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(path, &html).with_context(|| format!("writing {}", path.display()))?;
    println!(
        "wrote replay {} ({:.1} MB, {} frames in {} segment{}; open it in a browser)",
        path.display(),
        html.len() as f64 / 1e6,
        replay.frames(),
        replay.segments.len(),
        if replay.segments.len() == 1 { "" } else { "s" }
    );
    Ok(())
}
