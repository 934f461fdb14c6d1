//! The command line of `simx-bench`: one subcommand per bench, each with its
//! flags, defaults and ranges.

use clap::builder::RangedU64ValueParser;
use clap::{Args, Parser, Subcommand};

/// Throughput figures; human-readable lines on stderr, one JSON object as
/// the last line of stdout.
#[derive(Debug, Parser)]
#[command(name = "simx-bench")]
pub struct Cli {
    /// The bench to run.
    #[command(subcommand)]
    pub bench: Bench,
}

/// The benches.
#[derive(Debug, Subcommand)]
pub enum Bench {
    /// Steps of a scene's world with N robots, each scanning every step.
    World(WorldArgs),
    /// 684-ray scans among N seeded random obstacles in an M x M field, with
    /// parry2d's per-ray BVH measured beside them as a yardstick, and the
    /// floor of any exact caster (each beam already told what it hits).
    Scan(ScanArgs),
    /// N synchronous clients over loopback TCP, each checking that it sees every step.
    Lockstep(LockstepArgs),
    /// N connects and disconnects: server memory and open descriptors; then
    /// the memory of 100 idle connections that each sent one 10 MiB frame.
    Churn(ChurnArgs),
    /// Record a run, then replay it checking every digest.
    Replay(ReplayArgs),
    /// A server holding N integer signals answers a batch of K updates to them.
    Signals(SignalsArgs),
    /// The largest requests a client may send (8,192 calls of one kind
    /// each), R times per kind, while another client pings: how long each
    /// takes, and how long the pinger waits at worst.
    Requests(RequestsArgs),
    /// One ZMQ remote API client in stepping mode: per step `sim.step`, the pose, a Hokuyo read.
    Zmq(crate::zmq::ZmqArgs),
    /// One V-REP legacy remote API client in lockstep over loopback: per
    /// step a trigger, then a ping carrying the streamed pose and a scan.
    Legacy(LegacyArgs),
    /// Explorations of scenes × seeds, several at once, each a
    /// `simx-explore` process: one JSON line per run, a table per scene family.
    Explore(crate::explore::ExploreArgs),
}

/// `--scene`.
#[derive(Debug, Args)]
pub struct SceneArg {
    /// Built-in scene, generated scene (gen:FAMILY:SEED) or TOML scene file.
    #[arg(long, value_name = "NAME|FILE", default_value = simx_scenes::DEFAULT_SCENE)]
    pub scene: String,
}

/// `--seed`.
#[derive(Debug, Args)]
pub struct SeedArg {
    /// Seed of the bench's random choices (placements, wheel targets, obstacles).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
}

/// A count of at least one.
fn at_least_one() -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(1..)
}

/// `simx-bench world`.
#[derive(Debug, Args)]
pub struct WorldArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Robots in the world (youBots are added to the scene's).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = at_least_one())]
    pub robots: usize,
    /// World steps timed.
    #[arg(long, value_name = "K", default_value_t = 2000,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    /// Scans timed after the steps.
    #[arg(long, value_name = "K", default_value_t = 2000, value_parser = at_least_one())]
    pub scans: usize,
    #[command(flatten)]
    pub seed: SeedArg,
}

/// `simx-bench scan`.
#[derive(Debug, Args)]
pub struct ScanArgs {
    /// Obstacles in the field.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub obstacles: usize,
    /// Side of the square obstacle field, metres (at least 4).
    #[arg(long, value_name = "M", default_value_t = 100.0, value_parser = field_side)]
    pub field: f64,
    /// Scans timed.
    #[arg(long, value_name = "K", default_value_t = 2000, value_parser = at_least_one())]
    pub scans: usize,
    #[command(flatten)]
    pub seed: SeedArg,
}

/// `simx-bench lockstep`.
#[derive(Debug, Args)]
pub struct LockstepArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Synchronous clients, one robot each (youBots are added to the scene's).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = at_least_one())]
    pub clients: usize,
    /// Steps each client takes.
    #[arg(long, value_name = "K", default_value_t = 10_000,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    #[command(flatten)]
    pub seed: SeedArg,
    /// How long a client spins before it sleeps on a reply, microseconds
    /// [default: 100, or 0 on one core].
    #[arg(long, value_name = "U")]
    pub spin_us: Option<u64>,
    /// Serve the live view and keep N pages streaming it during the run
    /// (raw `/stream` clients); 0: no view at all.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub view_pages: usize,
    /// Never step a copy of the world ahead of the triggers (the server's
    /// look-ahead, on by default with two cores or more).
    #[arg(long)]
    pub no_lookahead: bool,
}

/// `simx-bench churn`.
#[derive(Debug, Args)]
pub struct ChurnArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Connections opened and closed, one after the other.
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    pub connections: usize,
}

/// `simx-bench replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Steps recorded, then replayed.
    #[arg(long, value_name = "K", default_value_t = 10_000,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    #[command(flatten)]
    pub seed: SeedArg,
}

/// `simx-bench signals`.
#[derive(Debug, Args)]
pub struct SignalsArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Integer signals the server holds.
    #[arg(long, value_name = "N", default_value_t = 65_000, value_parser = at_least_one())]
    pub signals: usize,
    /// Updates in the timed batch (at most N).
    #[arg(long, value_name = "K", default_value_t = 10_000, value_parser = at_least_one())]
    pub updates: usize,
}

/// `simx-bench requests`.
#[derive(Debug, Args)]
pub struct RequestsArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Requests timed per kind.
    #[arg(long, value_name = "R", default_value_t = 20, value_parser = at_least_one())]
    pub repeats: usize,
}

/// `simx-bench legacy`.
#[derive(Debug, Args)]
pub struct LegacyArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Steps timed.
    #[arg(long, value_name = "K", default_value_t = 20_000,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    #[command(flatten)]
    pub seed: SeedArg,
    /// How long the client polls for a reply before it sleeps,
    /// microseconds (while replies come that fast; 0: always sleep), as
    /// the native client does. On an idle machine a sleeping thread's
    /// wake-up costs more than the server's answer; on a loaded one a
    /// polling client takes the core the server needs. (The C client never
    /// polls: it sleeps 1 ms between looks.)
    #[arg(long, value_name = "U", default_value_t = 100)]
    pub spin_us: u64,
}

/// A finite side of at least 4 m.
fn field_side(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if m.is_finite() && m >= 4.0 => Ok(m),
        _ => Err(format!("{text:?} is not a side of at least 4 m")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_declaration_is_consistent_and_each_bench_has_its_defaults() {
        Cli::command().debug_assert();
        let steps = |line: &[&str]| match Cli::try_parse_from(line).unwrap().bench {
            Bench::World(a) => a.steps,
            Bench::Lockstep(a) => a.steps,
            Bench::Replay(a) => a.steps,
            other => panic!("{other:?}"),
        };
        match Cli::try_parse_from(["simx-bench", "explore", "--seeds", "3..4"])
            .unwrap()
            .bench
        {
            Bench::Explore(a) => {
                assert_eq!((a.seeds, a.frontier.as_str()), (3..=4, "thesis"));
                assert_eq!((a.scenes.as_str(), a.jobs), ("thesis_room", None));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(steps(&["simx-bench", "world"]), 2000);
        assert_eq!(steps(&["simx-bench", "lockstep"]), 10_000);
        assert_eq!(steps(&["simx-bench", "replay", "--steps", "5"]), 5);
        for bad in [
            &["simx-bench"][..],
            &["simx-bench", "fly"],
            &["simx-bench", "world", "--robots", "0"],
            &["simx-bench", "scan", "--field", "3"],
            &["simx-bench", "lockstep", "--clients", "0"],
            &["simx-bench", "explore", "--frontier", "spiral"],
            &["simx-bench", "explore", "--seeds", "4..2"],
            &["simx-bench", "explore", "--jobs", "0"],
            &["simx-bench", "explore", "--max-sim-time", "-1"],
        ] {
            let e = Cli::try_parse_from(bad).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad:?}: {e}");
        }
    }
}
