//! Locomotion of the robot's centre of mass over the final window of an open loop: the net
//! displacement that makes up `F1` (paper Sec. III C; reference `locomotion_distance`) and the
//! travelled path (reference `path_length`), which tells a circling crawl from oscillation on
//! the spot.

/// `|c_xy(last) - c_xy(first)|` over the final `window` samples of the centre-of-mass track
/// (all of it if shorter): the Euclidean distance in the horizontal plane between the first and
/// the last sample. 0 for fewer than two samples.
pub fn locomotion_distance(com: &[[f64; 3]], window: usize) -> f64 {
    let start = com.len().saturating_sub(window);
    match (com[start..].first(), com.last()) {
        (Some(first), Some(last)) => (last[0] - first[0]).hypot(last[1] - first[1]),
        _ => 0.0,
    }
}

/// `sum_t |c_xy(t+1) - c_xy(t)|` over the final `window` samples (all of it if shorter): the
/// length of the horizontal path. 0 for fewer than two samples.
pub fn path_length(com: &[[f64; 3]], window: usize) -> f64 {
    let start = com.len().saturating_sub(window);
    com[start..]
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_and_path_of_a_circle_and_a_line() {
        // A full circle of radius 2 in 1000 steps: back where it started, path ~ 4 pi.
        let circle: Vec<[f64; 3]> = (0..=1000)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / 1000.0;
                [2.0 * a.cos(), 2.0 * a.sin(), 0.3]
            })
            .collect();
        assert!(locomotion_distance(&circle, 5000) < 1e-12);
        assert!((path_length(&circle, 5000) - 4.0 * std::f64::consts::PI).abs() < 1e-4);
        // A straight line with z motion: z is ignored, only the final window counts.
        let line: Vec<[f64; 3]> = (0..100)
            .map(|k| [0.03 * k as f64, 0.04 * k as f64, k as f64])
            .collect();
        assert!((locomotion_distance(&line, 11) - 0.5).abs() < 1e-12);
        assert!((path_length(&line, 11) - 0.5).abs() < 1e-12);
        assert!((locomotion_distance(&line, 1000) - 0.05 * 99.0).abs() < 1e-12);
        assert_eq!(locomotion_distance(&[], 10), 0.0);
        assert_eq!(path_length(&line[..1], 10), 0.0);
    }
}
