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

/// The two packets of one sensor from its `points` (sensor frame, metres)
/// and the laser's `range` (metres): 15 values, then 2 + 4 per point,
/// written straight into their wire form.
pub(super) fn vision_packets(points: impl ExactSizeIterator<Item = [f64; 4]>, range: f64) -> Value {
    let n = points.len();
    // One pass: the same minimum, maximum, sum (in point order, from −0.0
    // as `Iterator::sum` starts) and detection as one pass each.
    let (mut min, mut max, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, -0.0);
    let mut detection = false;
    let mut second = PackedF32s::with_capacity(2 + 4 * n);
    second.push(n as f32);
    second.push(1.0);
    for p in points {
        let depth = p[2] / range;
        // Plain comparisons: depths are finite, and `f64::min`'s NaN
        // rule costs more than the rest of the loop.
        if depth < min {
            min = depth;
        }
        if depth > max {
            max = depth;
        }
        sum += depth;
        detection |= p[3] < range * 0.99998;
        second.push4(p.map(|v| v as f32));
    }
    let mean = sum / n.max(1) as f64;
    // Depth is the last of each five (intensity, red, green, blue, depth).
    let mut first = [0f32; 15];
    first[4] = min as f32;
    first[9] = max as f32;
    first[14] = mean as f32;
    Value::Vision {
        detection,
        packets: vec![PackedF32s::from(&first[..]), second],
    }
}
