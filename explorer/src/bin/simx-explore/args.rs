//! The command line of `simx-explore`: every flag, its default and its range.

use std::path::PathBuf;

use clap::Parser;
use simx_explorer::explore::{FrontierRule, PlannerChoice, PoseChoice};

/// Explore a scene as the 2018 thesis does (scan, frontier, PRM path, drive;
/// repeat), against an embedded server or a running simx-server.
#[derive(Debug, Parser)]
#[command(
    name = "simx-explore",
    after_help = after_help(),
    after_long_help = after_help(),
)]
pub struct Args {
    /// Use a running simx-server instead of an embedded one.
    #[arg(long, value_name = "ADDR:PORT")]
    pub connect: Option<String>,
    /// Built-in scene, generated scene (gen:FAMILY:SEED) or TOML scene file.
    #[arg(long, value_name = "NAME|FILE", default_value = simx_scenes::DEFAULT_SCENE)]
    pub scene: String,
    /// The robot to drive [default: the scene's first].
    #[arg(long, value_name = "NAME")]
    pub robot: Option<String>,
    /// Explore with the scene's first N robots together, 1 to 64.
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u16).range(1..=64))]
    pub robots: u16,
    /// Seed of the roadmaps, N + k for the k-th robot; the world keeps its scene's seed.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// The embedded server's wheel slip, instead of the scene's `[slip]`:
    /// the body strays from its wheels' kinematics; the wheel encoders
    /// count what the wheels turned.
    #[arg(long, value_enum, value_name = "PRESET", conflicts_with = "connect")]
    pub slip: Option<simx_scenes::SlipPreset>,
    /// Where map.png, map.pgm + map.yaml, trajectory.csv and summary.json go.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Give up after S simulated seconds.
    #[arg(long, value_name = "S", default_value_t = 7200.0, value_parser = positive_seconds)]
    pub max_sim_time: f64,
    /// The thesis loop as written, or the fixed grid loop.
    #[arg(long, value_enum, default_value_t = FrontierRule::Thesis)]
    pub frontier: FrontierRule,
    /// The pathfind stage's planner: the thesis's PRM, or another of its
    /// chapter 4 (DXform, D*, a Voronoi roadmap, RRT, Bug2 on the map)
    /// [default: prm with `--frontier thesis`, dstar (on a clearance cost
    /// map) with `--frontier grid`].
    #[arg(long, value_enum)]
    pub planner: Option<PlannerChoice>,
    /// The thesis loop's planning inflation, metres (0 to 1.5; the thesis's 0.4).
    #[arg(long, value_name = "M", default_value_t = 0.4, value_parser = inflation_metres)]
    pub plan_inflation: f64,
    /// Nodes of the thesis's PRM, 10 to 20000 (the thesis's 400).
    #[arg(long, value_name = "N", default_value_t = 400,
          value_parser = clap::value_parser!(u16).range(10..=20000))]
    pub prm_nodes: u16,
    /// Map as the thesis did: a later scan's free polygon clears the cells
    /// earlier scans hit (wall ends and cylinder rims wear away) [default:
    /// every hit stays mapped].
    #[arg(long)]
    pub forget_hits: bool,
    /// The pose the loop drives on: the simulator's (the thesis's), dead
    /// reckoning from the wheels, EKF-SLAM on cylinders, or scan-matching SLAM.
    #[arg(long, value_enum, default_value_t = PoseChoice::Truth)]
    pub pose: PoseChoice,
    /// Also write one plot of map, roadmap and path per plan (and, with
    /// an estimated --pose, pose.png: true and estimated paths).
    #[arg(long)]
    pub plots: bool,
    /// Print the summary as one JSON line on stdout.
    #[arg(long)]
    pub json: bool,
    /// The embedded server records the run (simx-server --replay FILE checks it).
    #[arg(long, value_name = "FILE", conflicts_with = "connect")]
    pub record: Option<PathBuf>,
    /// Serve the live view on ADDR:PORT (port 0: a free one; the address
    /// is printed on stderr as `view listening on ADDR:PORT`): the world,
    /// and each explorer's map, target, path and roadmap.
    #[arg(long, value_name = "ADDR:PORT", conflicts_with = "connect")]
    pub view: Option<std::net::SocketAddr>,
    /// Send the map picture (map, target, path, roadmap) to the server's
    /// live view even without --view or --mcap: for `--connect` to a
    /// `simx-server --view`. (It never changes a digest.)
    #[arg(long)]
    pub show_map: bool,
    /// After the exploration, keep serving the view until killed (Ctrl-C, SIGTERM).
    #[arg(long, requires = "view", conflicts_with = "mcap")]
    pub hold: bool,
    /// The embedded server writes the run as an MCAP file (Foxglove): laser
    /// scans, poses and transforms at 10 Hz of simulated time, each
    /// explorer's map as a grid and its path.
    #[arg(long, value_name = "FILE", conflicts_with = "connect")]
    pub mcap: Option<PathBuf>,
}

fn after_help() -> String {
    format!(
        "Exit codes: 0 the exploration ended by its own rule, 3 --max-sim-time ran out, \
         2 any error (bad arguments, unknown robot, lost server).\n\n{}",
        simx_scenes::scenes_help()
    )
}

/// A finite, positive number of seconds.
fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        _ => Err(format!("{text:?} is not a positive number of seconds")),
    }
}

fn inflation_metres(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if (0.0..=1.5).contains(&m) => Ok(m),
        _ => Err(format!("{text:?} is not an inflation between 0 and 1.5 m")),
    }
}

impl Args {
    /// `--planner`, or the frontier rule's default: the thesis's PRM for the
    /// thesis loop, D* on the clearance cost map for the fixed loop.
    pub fn planner(&self) -> PlannerChoice {
        self.planner.unwrap_or(match self.frontier {
            FrontierRule::Thesis => PlannerChoice::Prm,
            FrontierRule::Grid => PlannerChoice::Dstar,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_declaration_is_consistent_and_keeps_the_defaults() {
        Args::command().debug_assert();
        let a = Args::try_parse_from(["simx-explore"]).unwrap();
        assert_eq!(
            (a.scene.as_str(), a.robots, a.seed, a.max_sim_time),
            ("thesis_room", 1, 1, 7200.0)
        );
        assert_eq!(a.out, PathBuf::from("out"));
        assert_eq!(a.frontier, FrontierRule::Thesis);
        let a =
            Args::try_parse_from(["simx-explore", "--frontier", "grid", "--robots", "3"]).unwrap();
        assert_eq!((a.frontier, a.robots), (FrontierRule::Grid, 3));
        assert_eq!(a.planner(), PlannerChoice::Dstar);
        let a = Args::try_parse_from(["simx-explore", "--planner", "dxform"]).unwrap();
        assert_eq!(a.planner(), PlannerChoice::Dxform);
        let a = Args::try_parse_from(["simx-explore"]).unwrap();
        assert_eq!(a.planner(), PlannerChoice::Prm);
        assert_eq!(a.slip, None);
        let a = Args::try_parse_from(["simx-explore", "--slip", "realistic"]).unwrap();
        assert_eq!(a.slip, Some(simx_scenes::SlipPreset::Realistic));
        assert_eq!(
            Args::try_parse_from(["simx-explore"]).unwrap().pose,
            PoseChoice::Truth
        );
        let a = Args::try_parse_from(["simx-explore", "--pose", "slam"]).unwrap();
        assert_eq!(a.pose, PoseChoice::Slam);
    }

    #[test]
    fn out_of_range_values_are_usage_errors() {
        for bad in [
            &["--robots", "0"][..],
            &["--robots", "65"],
            &["--max-sim-time", "0"],
            &["--max-sim-time", "inf"],
            &["--frontier", "spiral"],
            &["--plan-inflation", "-0.1"],
            &["--plan-inflation", "nan"],
            &["--prm-nodes", "5"],
            &["--slip", "icy"],
            &["--slip", "none", "--connect", "127.0.0.1:1"],
            &["--pose", "gps"],
            &["--record", "r", "--connect", "127.0.0.1:1"],
            &["--view", "127.0.0.1:0", "--connect", "127.0.0.1:1"],
            &["--view", "localhost"],
            &["--hold"],
        ] {
            let e =
                Args::try_parse_from(std::iter::once("simx-explore").chain(bad.iter().copied()))
                    .unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad:?}: {e}");
        }
    }
}
