//! Self-contained 3D replays of the robot as one HTML file that opens offline in any browser:
//! frames recorded from the robot's observations, packed compactly, and a page with vendored
//! three.js (r149, MIT) that plays them (bars, cables and actuators coloured by tension or by
//! command, the floor, the COM trail, the current bottom face, y(t) against the target).
//!
//! Sans-io like the other domain crates: the caller steps the robot and hands each control
//! step's [`Observation`] to a [`ReplayRecorder`]; [`Replay::to_html`] returns the page as a
//! string. Nothing here reads a clock or a file.
//!
//! # Encoding
//!
//! A segment (one simulation: an open loop, a closed loop) keeps every `every`-th control step.
//! Each frame has [`ReplayRobot::channels`] integer channels ([`CHANNELS`] for the six-bar):
//! the node coordinates (36 for the six-bar's 12 nodes) in units of 0.1 mm, the
//! commands `u1, u2`, the outputs `y1, y2` and the targets `d1, d2` in units of 1e-4 (absent
//! values are [`ABSENT`]), the touch mask and the bottom face (0: none). The channels are
//! stored column by column, each as its second differences over successive frames (values
//! before the first frame count as 0; an absent value is stored as [`ABSENT`] and restarts
//! the differences), as little-endian `i32`, then deflated (zlib) and base64-encoded into the
//! page. Smooth motion makes the second differences small, which is what deflate compresses
//! well; the page inflates them with the browser's `DecompressionStream` and sums twice.

use std::collections::VecDeque;
use std::io::Write;

pub mod evaluation;

pub use evaluation::EvaluationReplay;

use base64::Engine;
use mfprc_tensegrity::structure::StructureSpec;
use mfprc_tensegrity::structure::form_finding::Form;
use mfprc_tensegrity::topology::{CABLES, FACES};
use mfprc_tensegrity::{NODE_COUNT, Observation, RobotSpec, most_touching};
use serde::Serialize;

/// three.js r149 (MIT), minified, as published on npm.
const THREE_JS: &str = include_str!("../vendor/three-0.149.0.min.js");
/// three.js r149's OrbitControls as a classic script (see the file's header).
const ORBIT_CONTROLS_JS: &str = include_str!("../vendor/orbit-controls-0.149.0.js");
/// three.js's licence, carried into every page.
const THREE_LICENSE: &str = include_str!("../vendor/three-LICENSE");
/// The player.
const PLAYER_JS: &str = include_str!("../assets/replay.js");
const PAGE_CSS: &str = include_str!("../assets/replay.css");

/// Integer channels per frame of the six-bar (module docs).
pub const CHANNELS: usize = 3 * NODE_COUNT + 2 + 2 + 2 + 1 + 1;

/// Most nodes a replay draws: the touch mask is one 31-bit channel.
pub const MAX_NODES: usize = 31;
/// Metres per unit of a node coordinate.
pub const POSITION_UNIT: f64 = 1e-4;
/// Units of `u`, `y` and `d`.
pub const SIGNAL_UNIT: f64 = 1e-4;
/// The value of an absent `y` or `d`.
pub const ABSENT: i32 = i32::MIN;

/// How a replay is recorded; `Default` keeps every 2nd control step and names the bottom
/// face over the trailing 100 steps.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayConfig {
    /// Keep every this-many-th control step (2: 50 frames per simulated second).
    pub every: usize,
    /// Trailing control steps over which the bottom face is named (100, as `mfprc simulate`).
    pub face_window: usize,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        ReplayConfig {
            every: 2,
            face_window: 100,
        }
    }
}

/// What the page needs to know of the robot to draw it: any topology (the six-bar's, or a
/// structure's).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayRobot {
    /// Number of nodes (12 for the six-bar).
    pub nodes: usize,
    /// Each bar's end nodes.
    pub bars: Vec<[usize; 2]>,
    /// Each bar's capsule length, caps included, m.
    pub bar_lengths: Vec<f64>,
    /// Capsule radius, m (the largest, if they differ).
    pub bar_radius: f64,
    /// The passive cables' node pairs.
    pub cables: Vec<[usize; 2]>,
    /// Each cable's rest length, m, and stiffness, N/m: tension `k (l - l_0)`.
    pub cable_rest_lengths: Vec<f64>,
    pub cable_stiffnesses: Vec<f64>,
    /// The 2 actuators' node pairs.
    pub actuators: [[usize; 2]; 2],
    /// Each actuator's stiffness, N/m, and `L`, the length at which `u = 1` (rest length
    /// `L u`).
    pub actuator_stiffnesses: [f64; 2],
    pub actuator_lengths: [f64; 2],
    /// The faces' nodes, in label order (label = index + 1).
    pub faces: Vec<[usize; 3]>,
    /// Seconds per control step.
    pub control_period: f64,
}

/// A structure a replay cannot draw.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "a replay draws structures of at most {MAX_NODES} nodes and 2 actuators; this has {nodes} nodes and {actuators} actuators"
)]
pub struct ReplayTooLarge {
    /// Its nodes.
    pub nodes: usize,
    /// Its actuators.
    pub actuators: usize,
}

impl ReplayRobot {
    /// The drawing data of a robot built from `spec` whose actuator length is `actuator_length`
    /// (`Robot::actuator_length`).
    pub fn new(spec: &RobotSpec, actuator_length: f64) -> ReplayRobot {
        let bars = (0..NODE_COUNT / 2)
            .map(|b| [2 * b, 2 * b + 1])
            .collect::<Vec<_>>();
        ReplayRobot {
            nodes: NODE_COUNT,
            bar_lengths: vec![spec.bars.length; bars.len()],
            bars,
            bar_radius: spec.bars.radius,
            cables: CABLES.to_vec(),
            cable_rest_lengths: vec![spec.passive.rest_length; CABLES.len()],
            cable_stiffnesses: vec![spec.passive.stiffness; CABLES.len()],
            actuators: spec.actuators.nodes,
            actuator_stiffnesses: [spec.actuators.stiffness; 2],
            actuator_lengths: [actuator_length; 2],
            faces: FACES.to_vec(),
            control_period: spec.control_period(),
        }
    }

    /// The drawing data of a structure (its robot sections `spec`, its form `form`).
    pub fn for_structure(
        spec: &RobotSpec,
        structure: &StructureSpec,
        form: &Form,
    ) -> Result<ReplayRobot, ReplayTooLarge> {
        let nodes = structure.node_count();
        if nodes > MAX_NODES || structure.actuators.len() != 2 || form.actuator_lengths.len() != 2 {
            return Err(ReplayTooLarge {
                nodes,
                actuators: structure.actuators.len(),
            });
        }
        let d = mfprc_tensegrity::structure::MemberDefaults::of(spec);
        let actuator = |k: usize| &structure.actuators[k];
        Ok(ReplayRobot {
            nodes,
            bars: structure.bars.iter().map(|b| b.nodes).collect(),
            bar_lengths: structure.bar_lengths(&d),
            bar_radius: structure
                .bars
                .iter()
                .map(|b| b.radius.unwrap_or(d.bar_radius))
                .fold(0.0, f64::max),
            cables: structure.cables.iter().map(|c| c.nodes).collect(),
            cable_rest_lengths: structure
                .cables
                .iter()
                .map(|c| c.rest_length.unwrap_or(d.cable_rest_length))
                .collect(),
            cable_stiffnesses: structure
                .cables
                .iter()
                .map(|c| c.stiffness.unwrap_or(d.cable_stiffness))
                .collect(),
            actuators: [actuator(0).nodes, actuator(1).nodes],
            actuator_stiffnesses: [0, 1]
                .map(|k| actuator(k).stiffness.unwrap_or(d.actuator_stiffness)),
            actuator_lengths: [form.actuator_lengths[0], form.actuator_lengths[1]],
            faces: form.faces.clone(),
            control_period: spec.control_period(),
        })
    }

    /// Integer channels per frame (module docs).
    pub fn channels(&self) -> usize {
        3 * self.nodes + 2 + 2 + 2 + 1 + 1
    }
}

/// One recorded simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// Its name in the page ("open loop A", ...).
    pub name: String,
    /// Global control step of the first recorded step.
    pub first_step: u64,
    /// Frames kept.
    pub frames: usize,
    /// Control steps between frames.
    pub every: usize,
    /// Whether any frame has `y` / `d`.
    pub has_output: bool,
    pub has_target: bool,
    /// The packed frames (module docs), before base64.
    pub packed: Vec<u8>,
}

/// A segment being recorded.
#[derive(Debug)]
struct Recording {
    name: String,
    first_step: u64,
    steps: usize,
    columns: Vec<Vec<i32>>,
    /// The trailing `face_window` steps' touch flags, as node masks, and their counts.
    touch: VecDeque<u32>,
    touch_counts: Vec<u32>,
    has_output: bool,
    has_target: bool,
}

/// Records the frames of one or more segments (recorded in any interleaving; each segment's
/// frames in its own order).
#[derive(Debug)]
pub struct ReplayRecorder {
    config: ReplayConfig,
    robot: ReplayRobot,
    recordings: Vec<Recording>,
}

fn quantize(v: f64, unit: f64) -> i32 {
    if v.is_finite() {
        (v / unit)
            .round()
            .clamp(f64::from(i32::MIN + 1), f64::from(i32::MAX)) as i32
    } else {
        ABSENT
    }
}

impl ReplayRecorder {
    /// A recorder of `robot` (config `every` 0 is taken as 1).
    pub fn new(robot: ReplayRobot, config: ReplayConfig) -> ReplayRecorder {
        ReplayRecorder {
            config: ReplayConfig {
                every: config.every.max(1),
                face_window: config.face_window.max(1),
            },
            robot,
            recordings: Vec::new(),
        }
    }

    /// Starts a segment named `name` whose first step is global control step `first_step`;
    /// returns its index for [`ReplayRecorder::record`].
    pub fn begin(&mut self, name: &str, first_step: u64) -> usize {
        self.recordings.push(Recording {
            name: name.to_string(),
            first_step,
            steps: 0,
            columns: vec![Vec::new(); self.robot.channels()],
            touch: VecDeque::with_capacity(self.config.face_window + 1),
            touch_counts: vec![0; self.robot.nodes],
            has_output: false,
            has_target: false,
        });
        self.recordings.len() - 1
    }

    /// Records one control step of `segment`: what the robot showed before the step, the
    /// command `u` applied, and the readout output `y` and target `d` when there are any. An
    /// unknown segment index records nothing.
    pub fn record(
        &mut self,
        segment: usize,
        observation: &Observation,
        u: [f64; 2],
        y: Option<[f64; 2]>,
        d: Option<[f64; 2]>,
    ) {
        self.record_nodes(segment, &observation.nodes, &observation.touch, u, y, d);
    }

    /// [`ReplayRecorder::record`] for any body: its node positions and touch flags (a
    /// structure's `BodyObservation`), one per node of the replay's robot.
    pub fn record_nodes(
        &mut self,
        segment: usize,
        nodes: &[[f64; 3]],
        touch: &[bool],
        u: [f64; 2],
        y: Option<[f64; 2]>,
        d: Option<[f64; 2]>,
    ) {
        let window = self.config.face_window;
        let every = self.config.every;
        let faces = &self.robot.faces;
        let Some(rec) = self.recordings.get_mut(segment) else {
            return;
        };
        let mask = touch
            .iter()
            .take(MAX_NODES)
            .enumerate()
            .fold(0u32, |m, (n, &t)| m | (u32::from(t) << n));
        rec.touch.push_back(mask);
        for (n, c) in rec.touch_counts.iter_mut().enumerate() {
            *c += (mask >> n) & 1;
        }
        if rec.touch.len() > window
            && let Some(old) = rec.touch.pop_front()
        {
            for (n, c) in rec.touch_counts.iter_mut().enumerate() {
                *c -= (old >> n) & 1;
            }
        }
        let step = rec.steps;
        rec.steps += 1;
        if step % every != 0 {
            return;
        }
        let mut k = 0;
        let mut push = |rec: &mut Recording, v: i32| {
            rec.columns[k].push(v);
            k += 1;
        };
        for node in nodes {
            for &x in node {
                push(rec, quantize(x, POSITION_UNIT));
            }
        }
        for v in u {
            push(rec, quantize(v, SIGNAL_UNIT));
        }
        rec.has_output |= y.is_some();
        rec.has_target |= d.is_some();
        for v in y.map_or([f64::NAN; 2], |y| y) {
            push(rec, quantize(v, SIGNAL_UNIT));
        }
        for v in d.map_or([f64::NAN; 2], |d| d) {
            push(rec, quantize(v, SIGNAL_UNIT));
        }
        push(rec, mask as i32);
        // The bottom face over the trailing window (Appendix D's rule on the robot's faces).
        let counts = &rec.touch_counts;
        let face = most_touching(counts)
            .and_then(|top| faces.iter().position(|f| *f == top))
            .map_or(0, |k| k as i32 + 1);
        push(rec, face);
    }

    fn pack(rec: Recording, every: usize) -> Segment {
        let frames = rec.columns[0].len();
        let mut raw = Vec::with_capacity(frames * rec.columns.len() * 4);
        for column in &rec.columns {
            let (mut previous, mut previous_delta) = (0i32, 0i32);
            for &v in column {
                // An absent value stays absent and restarts the differences.
                let out = if v == ABSENT {
                    previous = 0;
                    previous_delta = 0;
                    ABSENT
                } else {
                    let delta = v.wrapping_sub(previous);
                    let second = delta.wrapping_sub(previous_delta);
                    previous = v;
                    previous_delta = delta;
                    second
                };
                raw.extend_from_slice(&out.to_le_bytes());
            }
        }
        let mut encoder = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
        encoder
            .write_all(&raw)
            .expect("writing to a Vec cannot fail");
        let packed = encoder.finish().expect("writing to a Vec cannot fail");
        Segment {
            name: rec.name,
            first_step: rec.first_step,
            frames,
            every,
            has_output: rec.has_output,
            has_target: rec.has_target,
            packed,
        }
    }

    /// The replay of every segment begun, in the order they were begun (empty segments
    /// left out).
    pub fn finish(self) -> Replay {
        let every = self.config.every;
        Replay {
            robot: self.robot,
            segments: self
                .recordings
                .into_iter()
                .filter(|r| !r.columns[0].is_empty())
                .map(|r| ReplayRecorder::pack(r, every))
                .collect(),
        }
    }
}

/// A finished replay.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    pub robot: ReplayRobot,
    pub segments: Vec<Segment>,
}

#[derive(Serialize)]
struct SegmentMeta<'a> {
    name: &'a str,
    first_step: u64,
    frames: usize,
    every: usize,
    has_output: bool,
    has_target: bool,
}

#[derive(Serialize)]
struct Meta<'a> {
    title: &'a str,
    robot: &'a ReplayRobot,
    channels: usize,
    position_unit: f64,
    signal_unit: f64,
    absent: i32,
    segments: Vec<SegmentMeta<'a>>,
}

/// `</` would end a `<script>` element early; JSON and base64 never need it escaped otherwise.
fn script_safe(text: &str) -> String {
    text.replace("</", "<\\/")
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Replay {
    /// Frames over all segments.
    pub fn frames(&self) -> usize {
        self.segments.iter().map(|s| s.frames).sum()
    }

    /// The page: one self-contained HTML document titled `title`.
    pub fn to_html(&self, title: &str) -> String {
        let meta = Meta {
            title,
            robot: &self.robot,
            channels: self.robot.channels(),
            position_unit: POSITION_UNIT,
            signal_unit: SIGNAL_UNIT,
            absent: ABSENT,
            segments: self
                .segments
                .iter()
                .map(|s| SegmentMeta {
                    name: &s.name,
                    first_step: s.first_step,
                    frames: s.frames,
                    every: s.every,
                    has_output: s.has_output,
                    has_target: s.has_target,
                })
                .collect(),
        };
        let meta = serde_json::to_string(&meta).expect("replay metadata serialises");
        let mut data = String::new();
        for (i, s) in self.segments.iter().enumerate() {
            data.push_str(&format!(
                "<script type=\"application/octet-stream\" id=\"segment-{i}\">{}</script>\n",
                base64::engine::general_purpose::STANDARD.encode(&s.packed)
            ));
        }
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <title>{title_html}</title>\n<style>{PAGE_CSS}</style>\n</head>\n<body>\n\
             <div id=\"app\"></div>\n\
             <script type=\"application/json\" id=\"replay-meta\">{meta}</script>\n{data}\
             <!-- three.js r149: {license} -->\n\
             <script>{three}</script>\n<script>{orbit}</script>\n<script>{player}</script>\n\
             </body>\n</html>\n",
            title_html = html_escape(title),
            meta = script_safe(&meta),
            license = THREE_LICENSE.replace("--", "- -"),
            three = script_safe(THREE_JS),
            orbit = script_safe(ORBIT_CONTROLS_JS),
            player = script_safe(PLAYER_JS),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn observation(t: f64) -> Observation {
        let mut o = Observation::default();
        for (n, node) in o.nodes.iter_mut().enumerate() {
            *node = [t + n as f64 * 0.01, -0.5 * t, 0.1 + 0.001 * n as f64];
        }
        o.touch[6] = true;
        o.touch[9] = true;
        o.touch[11] = true;
        o
    }

    /// The page's decoding, in Rust: inflate, then prefix sums per column.
    fn decode(segment: &Segment) -> Vec<Vec<i32>> {
        let mut raw = Vec::new();
        flate2::read::ZlibDecoder::new(&segment.packed[..])
            .read_to_end(&mut raw)
            .unwrap();
        assert_eq!(raw.len(), segment.frames * CHANNELS * 4);
        let values: Vec<i32> = raw
            .chunks_exact(4)
            .map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        values
            .chunks_exact(segment.frames)
            .map(|column| {
                let (mut previous, mut previous_delta) = (0i32, 0i32);
                column
                    .iter()
                    .map(|&dd| {
                        if dd == ABSENT {
                            previous = 0;
                            previous_delta = 0;
                            return ABSENT;
                        }
                        previous_delta = previous_delta.wrapping_add(dd);
                        previous = previous.wrapping_add(previous_delta);
                        previous
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn frames_round_trip_within_their_units() {
        let robot = ReplayRobot::new(&RobotSpec::default(), 0.5);
        let mut recorder = ReplayRecorder::new(robot, ReplayConfig::default());
        let open = recorder.begin("open loop A", 0);
        let closed = recorder.begin("closed loop A", 101);
        let _unused = recorder.begin("never recorded", 0);
        for t in 0..101 {
            let tt = f64::from(t) * 0.01;
            recorder.record(
                open,
                &observation(tt),
                [1.0 + tt, 0.9],
                None,
                Some([0.5, -0.25]),
            );
            if t < 10 {
                recorder.record(
                    closed,
                    &observation(tt),
                    [1.0, 1.0],
                    Some([1.0, f64::NAN]),
                    None,
                );
            }
        }
        let replay = recorder.finish();
        assert_eq!(replay.segments.len(), 2);
        let open = &replay.segments[0];
        assert_eq!((open.frames, open.every), (51, 2), "every 2nd of 101 steps");
        assert!(open.has_target && !open.has_output);
        let columns = decode(open);
        // Frame 10 is control step 20, t = 0.2.
        let x = f64::from(columns[3][10]) * POSITION_UNIT;
        assert!((x - (0.2 + 0.01)).abs() <= POSITION_UNIT, "{x}");
        let u1 = f64::from(columns[36][10]) * SIGNAL_UNIT;
        assert!((u1 - 1.2).abs() <= SIGNAL_UNIT);
        assert!(
            columns[38].iter().all(|&v| v == ABSENT),
            "no y in open loop"
        );
        assert!(columns[41].iter().all(|&v| v == -2500), "d2");
        assert_eq!(
            columns[42][0],
            (1 << 6) | (1 << 9) | (1 << 11),
            "touch mask"
        );
        // Nodes 6, 9, 11 are face 19.
        assert_eq!(columns[43][0], 19);
        let closed = decode(&replay.segments[1]);
        assert!(closed[38].iter().all(|&v| v == 10_000));
        assert!(closed[39].iter().all(|&v| v == ABSENT));

        let html = replay.to_html("Table 2 <test>");
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.contains("<title>Table 2 &lt;test&gt;</title>"));
        assert!(html.contains("id=\"segment-1\""));
        assert!(html.contains("The MIT License"));
        // No script element ends early.
        let body = html.split("<script").skip(1);
        for part in body {
            assert_eq!(part.matches("</script>").count(), 1);
        }
    }

    #[test]
    fn smooth_motion_packs_small() {
        let robot = ReplayRobot::new(&RobotSpec::default(), 0.5);
        let mut recorder = ReplayRecorder::new(robot, ReplayConfig::default());
        let segment = recorder.begin("simulation", 0);
        for t in 0..20_000 {
            let tt = f64::from(t) * 0.01;
            let mut o = observation(0.0);
            for node in &mut o.nodes {
                node[0] += 0.3 * (tt * 6.0).sin();
                node[2] += 0.05 * (tt * 9.0).cos();
            }
            recorder.record(segment, &o, [1.0 + 0.2 * (tt * 6.0).sin(), 1.0], None, None);
        }
        let replay = recorder.finish();
        let packed = replay.segments[0].packed.len();
        // 10 000 frames of 44 channels: 1.76 MB raw, 424 kB packed when this was written.
        assert!(packed < 500_000, "{packed} bytes");
    }
}
