//! `simx-bench`: throughput figures of the world, the laser, the lockstep
//! protocol and the server's limits. Human-readable lines go to stderr; the
//! last line of stdout is one JSON object. `simx-bench --help` lists the
//! benches, `simx-bench BENCH --help` their flags and defaults.

mod args;
mod churn;
mod explore;
mod explore_fields;
mod explore_run;
mod explore_table;
mod legacy;
mod lockstep;
mod requests;
mod signals;
mod view_pages;
mod world;
mod zmq;

use std::sync::Arc;

use clap::Parser;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use simx_scenes::Scene;
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

use crate::args::{Bench, Cli};

fn main() {
    let cli = Cli::parse();
    simx_server::logging::log_to_stderr("warn");
    if let Err(e) = run(cli.bench) {
        eprintln!("simx-bench: {e:#}");
        std::process::exit(2);
    }
}

fn run(bench: Bench) -> anyhow::Result<()> {
    let report = match bench {
        Bench::World(a) => world::world_bench(&a)?,
        Bench::Scan(a) => world::scan_bench(&a)?,
        Bench::Lockstep(a) => lockstep::lockstep_bench(&a)?,
        Bench::Churn(a) => churn::churn_bench(&a)?,
        Bench::Replay(a) => lockstep::replay_bench(&a)?,
        Bench::Signals(a) => signals::signals_bench(&a)?,
        Bench::Requests(a) => requests::requests_bench(&a)?,
        Bench::Zmq(a) => zmq::zmq_bench(&a)?,
        Bench::Legacy(a) => legacy::legacy_bench(&a)?,
        Bench::Explore(a) => explore::explore_bench(&a)?,
    };
    println!("{report}");
    Ok(())
}

/// A server for `scene` that steps only on triggers, with `tweak` applied to its settings.
fn sync_server(
    scene: Arc<Scene>,
    tweak: impl FnOnce(&mut ServerConfig),
) -> anyhow::Result<EmbeddedServer> {
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    tweak(&mut config);
    Ok(EmbeddedServer::start(config)?)
}

/// The median of `samples` (seconds), in microseconds; NaN for none.
fn median_us(mut samples: Vec<f64>) -> f64 {
    if samples.is_empty() {
        return f64::NAN;
    }
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2] * 1e6
}

/// A wheel target set that makes a youBot drive a slow arc, seeded per robot.
fn arc_targets(rng: &mut ChaCha8Rng) -> [f64; 4] {
    let f = 2.0 + rng.random_range(0..400) as f64 / 100.0;
    let r = rng.random_range(0..200) as f64 / 100.0 - 1.0;
    [-f + r, -f + r, -f - r, -f - r]
}
