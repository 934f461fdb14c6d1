//! The fastHokuyo's answer to `simxReadVisionSensor`: what the TRS
//! toolbox's `youbot_hokuyo.m` (ULgRobotics/trs, `matlab/youbot_hokuyo.m`)
//! reads from each of the two vision sensors.
//!
//! A V-REP vision sensor returns its detection state and auxiliary packets
//! (`simxReadVisionSensor`, CoppeliaRobotics/remoteApi `extApi.c`): first
//! the 15 default values (minima, maxima and means of intensity, red,
//! green, blue and depth: V-REP's vision-sensor filter documentation),
//! then one packet per filter that adds one. The fastHokuyo's filter ("coordinates from
//! image", CoppeliaRobotics/simVision `simVision.cpp`) adds the point
//! packet: width and height of the point grid, then `(x, y, z, distance)`
//! per point in the sensor's frame. `youbot_hokuyo.m` takes a point as an
//! obstacle when its distance is under 4.9999 m of the 5 m range.

use simx_protocol::{PackedF32s, Value};

use crate::world::{sensor_point, SensorBeams};

/// The two packets of one sensor from its half of the scan and the
/// laser's `range` (metres): 15 values, then 2 + 4 per point (its
/// `[d·sin, 0, d·cos, d]` in the sensor's frame), written straight into
/// their wire form.
pub(super) fn vision_packets(beams: SensorBeams<'_>, range: f64) -> Value {
    let n = beams.ranges.len();
    let (min, max, mean, detection) = depth_statistics(beams, range);
    // Depth is the last of each five (intensity, red, green, blue, depth).
    let mut first = [0f32; 15];
    first[4] = min as f32;
    first[9] = max as f32;
    first[14] = mean as f32;
    let mut second = vec![0u8; 4 * (2 + 4 * n)];
    second[..4].copy_from_slice(&(n as f32).to_le_bytes());
    second[4..8].copy_from_slice(&1f32.to_le_bytes());
    // A pass of its own with no branch and no growth check: four floats per point.
    let points = second[8..].chunks_exact_mut(16);
    for ((out, &d), &sin_cos) in points.zip(beams.ranges).zip(beams.sin_cos) {
        let p = sensor_point(d, sin_cos).map(|v| v as f32);
        for (slot, v) in out.chunks_exact_mut(4).zip(p) {
            slot.copy_from_slice(&v.to_le_bytes());
        }
    }
    let second = PackedF32s::from_le_bytes(second).expect("4 bytes per value");
    Value::Vision {
        detection,
        packets: vec![PackedF32s::from(&first[..]), second],
    }
}

/// The minimum, maximum and mean of the depths (`d·cos / range`, the sum
/// in point order from −0.0 as `Iterator::sum` starts) and whether any
/// beam hit something (under 0.99998 of the range).
fn depth_statistics(beams: SensorBeams<'_>, range: f64) -> (f64, f64, f64, bool) {
    let (mut min, mut max, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, -0.0);
    let mut detection = false;
    for (&d, &(_, c)) in beams.ranges.iter().zip(beams.sin_cos) {
        let depth = d * c / range;
        // Plain comparisons: depths are finite, and `f64::min`'s NaN
        // rule costs more than the rest of the loop.
        if depth < min {
            min = depth;
        }
        if depth > max {
            max = depth;
        }
        sum += depth;
        detection |= d < range * 0.99998;
    }
    let mean = sum / beams.ranges.len().max(1) as f64;
    (min, max, mean, detection)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The packets as `youbot_hokuyo.m` reads them, computed the plain
    /// way: the points, then each statistic with the library's min, max and sum.
    fn reference(ranges: &[f64], sin_cos: &[(f64, f64)], range: f64) -> Vec<Vec<f32>> {
        let pts: Vec<[f64; 4]> = ranges
            .iter()
            .zip(sin_cos)
            .map(|(&d, &(s, c))| [d * s, 0.0, d * c, d])
            .collect();
        let depths = pts.iter().map(|p| p[2] / range);
        let min = depths.clone().fold(f64::INFINITY, f64::min);
        let max = depths.clone().fold(f64::NEG_INFINITY, f64::max);
        let mean = depths.sum::<f64>() / pts.len() as f64;
        let mut first = vec![0f32; 15];
        (first[4], first[9], first[14]) = (min as f32, max as f32, mean as f32);
        let mut second = vec![pts.len() as f32, 1.0];
        second.extend(pts.iter().flat_map(|p| p.map(|v| v as f32)));
        vec![first, second]
    }

    #[test]
    fn the_packets_are_the_points_and_their_depth_statistics_bit_for_bit() {
        let n = 342;
        let sin_cos: Vec<(f64, f64)> = (0..n)
            .map(|i| libm::sincos(-1.047 + 2.094 * i as f64 / (n - 1) as f64))
            .collect();
        for (k, hits) in [(0, true), (1, false)] {
            let ranges: Vec<f64> = (0..n)
                .map(|i| match hits {
                    true => 0.3 + 4.0 * libm::fabs(libm::sin(0.05 * (i + k) as f64)),
                    false => 5.0,
                })
                .collect();
            let beams = SensorBeams {
                ranges: &ranges,
                sin_cos: &sin_cos,
            };
            let Value::Vision { detection, packets } = vision_packets(beams, 5.0) else {
                panic!("not a vision result");
            };
            assert_eq!(detection, hits);
            let got: Vec<Vec<u32>> = packets
                .iter()
                .map(|p| p.iter().map(f32::to_bits).collect())
                .collect();
            let want: Vec<Vec<u32>> = reference(&ranges, &sin_cos, 5.0)
                .iter()
                .map(|p| p.iter().map(|v| v.to_bits()).collect())
                .collect();
            assert_eq!(got, want);
        }
    }
}
