//! The values of `mfprc study`'s flags that are more than a number: pairs `A,B`, clipping
//! policies, pushes `STEP:NODE:X,Y,Z`, touch windows; each error names its flag.

use anyhow::bail;
use mfprc_attractor::Push;
use mfprc_reservoir::Clipping;

pub fn pair(field: &str, text: &str) -> anyhow::Result<[f64; 2]> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("--{field} must be two numbers `A,B`, got `{text}`"))?;
    match v.as_slice() {
        [a, b] => Ok([*a, *b]),
        _ => bail!("--{field} must be two numbers `A,B`, got `{text}`"),
    }
}

pub fn parse_clip(text: &str) -> anyhow::Result<Clipping> {
    if text == "off" {
        return Ok(Clipping::Off);
    }
    if let Some(rest) = text.strip_prefix("after:") {
        let [min, max] = pair("clip", rest)?;
        return Ok(Clipping::AfterDivergence { min, max });
    }
    let [min, max] = pair("clip", text)?;
    Ok(Clipping::Always { min, max })
}

pub fn parse_push(text: &str) -> anyhow::Result<Push> {
    let parts: Vec<&str> = text.splitn(3, ':').collect();
    let err = || anyhow::anyhow!("--push must be `STEP:NODE:X,Y,Z`, got `{text}`");
    let [step, node, xyz] = parts.as_slice() else {
        return Err(err());
    };
    let impulse: Vec<f64> = xyz
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| err())?;
    let impulse: [f64; 3] = impulse.try_into().map_err(|_| err())?;
    Ok(Push {
        step: step.trim().parse().map_err(|_| err())?,
        node: node.trim().parse().map_err(|_| err())?,
        impulse,
    })
}

/// `START..END,...` of `--touch-windows`.
pub fn parse_windows(text: &str) -> anyhow::Result<Vec<[usize; 2]>> {
    text.split(',')
        .map(|w| {
            let (a, b) = w.trim().split_once("..").ok_or_else(|| {
                anyhow::anyhow!("--touch-windows must be `START..END,...`, got `{w}`")
            })?;
            let parse = |v: &str| {
                v.trim().parse::<usize>().map_err(|_| {
                    anyhow::anyhow!("--touch-windows must be `START..END,...` in steps, got `{w}`")
                })
            };
            Ok([parse(a)?, parse(b)?])
        })
        .collect()
}

/// The default windows of a `touch` study: the first 1000 steps, where the paper sees the
/// bottom face settle (about 600 steps), and the final 1000.
pub fn default_touch_windows(drive_steps: usize) -> Vec<[usize; 2]> {
    let mut w: Vec<[usize; 2]> = [
        [0, 50],
        [50, 100],
        [100, 200],
        [200, 400],
        [400, 600],
        [600, 1000],
    ]
    .into_iter()
    .filter(|w| w[1] <= drive_steps)
    .collect();
    let last = [
        drive_steps
            .saturating_sub(1000)
            .max(w.last().map_or(0, |l| l[1])),
        drive_steps,
    ];
    if last[0] < last[1] {
        w.push(last);
    }
    w
}
