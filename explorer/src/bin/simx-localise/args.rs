//! The command line of `simx-localise`: every flag, its default and its range.

use clap::Parser;

/// Global localisation with Monte Carlo localisation (`simx-estimation`'s
/// particle filter) on a known map: the robot starts at poses it is not
/// told, turns on the spot, and the filter must find it from the wheel
/// encoders and the laser alone, through the remote API of an embedded
/// server (a fresh one per start).
#[derive(Debug, Parser)]
#[command(name = "simx-localise", after_help = after_help())]
pub struct Args {
    /// Built-in scene, generated scene (gen:FAMILY:SEED) or TOML scene file.
    #[arg(long, value_name = "NAME|FILE", default_value = simx_scenes::DEFAULT_SCENE)]
    pub scene: String,
    /// Number of random start poses, 1 to 1000.
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub starts: u16,
    /// Seed of the start poses (ChaCha8) and of the filter (seed + k for
    /// the k-th start); the world keeps its scene's seed.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// The embedded server's wheel slip, instead of the scene's `[slip]`.
    #[arg(long, value_enum, value_name = "PRESET", default_value = "realistic")]
    pub slip: simx_scenes::SlipPreset,
    /// Simulated seconds per start.
    #[arg(long, value_name = "S", default_value_t = 30.0, value_parser = positive_seconds)]
    pub max_sim_time: f64,
    /// Least distance from a start pose to every surface, metres (0.3 to 3).
    #[arg(long, value_name = "M", default_value_t = 0.6, value_parser = clearance_metres)]
    pub clearance: f64,
    /// Particles of the global start, 1000 to 1000000; KLD-sampling then
    /// adapts the count at each resampling, down to 3000 once the cloud
    /// has gathered.
    #[arg(long, value_name = "N", default_value_t = 100_000,
          value_parser = clap::value_parser!(u32).range(1000..=1_000_000))]
    pub particles: u32,
    /// Weight the particles with every K-th step's scan, 1 to 100.
    #[arg(long, value_name = "K", default_value_t = 5,
          value_parser = clap::value_parser!(u16).range(1..=100))]
    pub update_every: u16,
    /// Turn on the spot for S simulated seconds (one revolution takes about
    /// 12 s) before the drive.
    #[arg(long, value_name = "S", default_value_t = 12.0, value_parser = positive_seconds)]
    pub first_turn: f64,
    /// Then turn until the way ahead is open and drive at most M metres
    /// (by odometry) into it, stopping short of anything the laser sees in
    /// the way; then turn to the end (0 to 5; 0: turn only).
    #[arg(long, value_name = "M", default_value_t = 1.0, value_parser = drive_metres)]
    pub drive: f64,
    /// Print one JSON line per start and a summary line instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn after_help() -> String {
    format!(
        "Converged: position error < 0.1 m and heading error < 5° from some \
         simulated time to the end (the truth, simxGetObjectPosition and \
         simxGetObjectOrientation, only scores). Exit codes: 0 every start ran \
         (converged or not), 2 any error.\n\n{}",
        simx_scenes::scenes_help()
    )
}

/// A finite, positive number of seconds, at most a day.
fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s <= 86_400.0 => Ok(s),
        _ => Err(format!("{text:?} is not a number of seconds in (0, 86400]")),
    }
}

fn clearance_metres(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if (0.3..=3.0).contains(&m) => Ok(m),
        _ => Err(format!("{text:?} is not a clearance between 0.3 and 3 m")),
    }
}

fn drive_metres(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if (0.0..=5.0).contains(&m) => Ok(m),
        _ => Err(format!("{text:?} is not a drive between 0 and 5 m")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_declaration_is_consistent_and_keeps_the_defaults() {
        Args::command().debug_assert();
        let a = Args::try_parse_from(["simx-localise"]).unwrap();
        assert_eq!(
            (a.scene.as_str(), a.starts, a.seed, a.max_sim_time),
            ("thesis_room", 10, 1, 30.0)
        );
        assert_eq!(a.slip, simx_scenes::SlipPreset::Realistic);
        assert_eq!((a.particles, a.update_every, a.json), (100_000, 5, false));
        let a = Args::try_parse_from(["simx-localise", "--slip", "none", "--json"]).unwrap();
        assert_eq!((a.slip, a.json), (simx_scenes::SlipPreset::None, true));
    }

    #[test]
    fn out_of_range_values_are_usage_errors() {
        for bad in [
            &["--starts", "0"][..],
            &["--starts", "1001"],
            &["--max-sim-time", "0"],
            &["--max-sim-time", "nan"],
            &["--clearance", "0.1"],
            &["--particles", "10"],
            &["--update-every", "0"],
            &["--slip", "icy"],
            &["--seed", "-1"],
            &["--drive", "-1"],
            &["--first-turn", "0"],
        ] {
            let e =
                Args::try_parse_from(std::iter::once("simx-localise").chain(bad.iter().copied()))
                    .unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad:?}: {e}");
        }
    }
}
