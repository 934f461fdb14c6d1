//! `simx-server`: serve a scene to simx clients.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use clap::{CommandFactory, FromArgMatches, Parser, ValueEnum};
use simx_server::net::DEFAULT_MAX_CLIENTS;
use simx_server::record::{replay, ReplayOutcome};
use simx_server::{Pacing, ServerConfig, SyncRule};

/// The command line.
#[derive(Debug, Parser)]
#[command(name = "simx-server", about = ABOUT, after_help = AFTER_HELP)]
struct Args {
    /// Built-in scene or TOML scene file.
    #[arg(long, value_name = "NAME|FILE", default_value = simx_scenes::DEFAULT_SCENE)]
    scene: String,
    /// TCP port, 0 for any free one.
    #[arg(long, value_name = "P", default_value_t = 19997)]
    port: u16,
    /// TCP port of CoppeliaSim's ZMQ remote API (ZMTP 3, as
    /// `coppeliasim-zmqremoteapi-client` speaks it), 0 for any free one,
    /// `off` for none.
    #[arg(long, value_name = "P|off", default_value = "23000", value_parser = zmq_port)]
    zmq_port: ZmqPort,
    /// Address to listen on.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    bind: String,
    /// Pacing while no client is synchronous.
    #[arg(long, value_enum, default_value_t = Mode::Realtime)]
    mode: Mode,
    /// With synchronous clients, when a step runs.
    #[arg(long, value_enum, default_value_t = Sync::All)]
    sync: Sync,
    /// Hold the first step until N clients are synchronous.
    #[arg(long, value_name = "N", default_value_t = 0,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=DEFAULT_MAX_CLIENTS as u64))]
    sync_clients: usize,
    /// Seed of the world's noise [default: the scene's].
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Drop a synchronous client that keeps the others waiting this long.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, value_parser = seconds)]
    client_timeout: f64,
    /// Start the simulation without waiting for a client's start.
    #[arg(long)]
    autostart: bool,
    /// Write every applied command and every step's digest to FILE.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    /// Re-run a record headless and check every digest (exit 0 if all
    /// match, 1 at the first that differs; a record cut short by a kill
    /// replays up to the cut).
    #[arg(long, value_name = "FILE")]
    replay: Option<PathBuf>,
}

const ABOUT: &str = "\
Serve a scene to simx clients over TCP: the simx wire protocol (length-prefixed
bincode frames) with calls named after V-REP's legacy remote API
(simxGetObjectPosition, simxReadVisionSensor, ...), as the simx client library
sends them. It does not speak V-REP's own wire format.";

const AFTER_HELP: &str = "\
It prints `listening on ADDR:PORT` once it accepts connections (and
`zmq listening on ADDR:PORT` for the ZMQ remote API; `--zmq-port off` turns
that listener off); Ctrl-C or
SIGTERM stops it cleanly (a record is complete).
Errors are one line on stderr and exit code 2.";

/// `--mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    /// One step per time step of wall-clock time.
    Realtime,
    /// Steps back to back, as fast as possible.
    Fast,
    /// A step only on a trigger.
    Sync,
}

/// `--sync`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Sync {
    /// When every synchronous client has triggered (a barrier).
    All,
    /// When any has (V-REP's rule).
    Any,
}

/// `--zmq-port`: a port, or none.
#[derive(Debug, Clone, Copy)]
struct ZmqPort(Option<u16>);

fn zmq_port(text: &str) -> Result<ZmqPort, String> {
    if text == "off" {
        return Ok(ZmqPort(None));
    }
    text.parse::<u16>()
        .map(|p| ZmqPort(Some(p)))
        .map_err(|_| "a TCP port (0 for any free one) or `off`".into())
}

/// A positive number of seconds below 10⁶.
fn seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s < 1e6 => Ok(s),
        _ => Err("a positive number of seconds (below 1000000)".into()),
    }
}

fn main() {
    let args = parse_args();
    if let Err(e) = run(args) {
        // One clear line, whatever RUST_BACKTRACE says.
        eprintln!("simx-server: {e:#}");
        std::process::exit(2);
    }
}

/// The command line, or an exit: 0 after `--help`, 2 with one line on
/// stderr for anything clap refuses.
fn parse_args() -> Args {
    let command = Args::command().after_help(format!(
        "{AFTER_HELP}\nBuilt-in scenes: {}.",
        simx_scenes::builtin_names()
    ));
    let parsed = command
        .try_get_matches()
        .and_then(|m| Args::from_arg_matches(&m));
    match parsed {
        Ok(args) => args,
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            // clap's first paragraph says what is wrong; the usage after it is what --help is for.
            let text = e.render().to_string();
            let first: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            let line = first.join(" ");
            eprintln!("simx-server: {}", line.trim_start_matches("error: "));
            std::process::exit(2);
        }
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    if let Some(file) = &args.replay {
        return replay_record(file);
    }
    let scene = Arc::new(simx_scenes::load(&args.scene)?);
    let mut config = ServerConfig::new(scene.clone());
    config.sim.pacing = match args.mode {
        Mode::Realtime => Pacing::RealTime,
        Mode::Fast => Pacing::Fast,
        Mode::Sync => Pacing::Sync,
    };
    config.sim.sync_rule = match args.sync {
        Sync::All => SyncRule::All,
        Sync::Any => SyncRule::Any,
    };
    config.sim.seed = args.seed.unwrap_or(scene.seed);
    config.sim.client_timeout = Duration::from_secs_f64(args.client_timeout);
    config.sim.autostart = args.autostart;
    config.sim.sync_clients = args.sync_clients;
    config.sim.record = args.record;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    let (bind, port, zmq_port) = (args.bind, args.port, args.zmq_port.0);
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind((bind.as_str(), port))
            .await
            .with_context(|| format!("cannot listen on {bind}:{port}"))?;
        let zmq = match zmq_port {
            Some(p) => Some(
                tokio::net::TcpListener::bind((bind.as_str(), p))
                    .await
                    .with_context(|| format!("cannot listen for ZMQ clients on {bind}:{p}"))?,
            ),
            None => None,
        };
        println!("listening on {}", listener.local_addr()?);
        if let Some(zmq) = &zmq {
            println!("zmq listening on {}", zmq.local_addr()?);
        }
        simx_server::run_with_zmq(listener, zmq, config, stop_signal()).await?;
        anyhow::Ok(())
    })
}

/// `--replay FILE`: report the outcome; exit 1 at a divergence.
fn replay_record(file: &std::path::Path) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let seconds = || started.elapsed().as_secs_f64();
    match replay(file).with_context(|| format!("replaying {}", file.display()))? {
        ReplayOutcome::Ok { steps } => {
            println!("replay ok: {steps} steps ({:.3} s)", seconds());
            Ok(())
        }
        ReplayOutcome::Truncated { steps } => {
            println!(
                "replay ok: {steps} steps, then the record ends in the middle of an entry (the recording server was killed?) ({:.3} s)",
                seconds()
            );
            Ok(())
        }
        ReplayOutcome::Diverged {
            step,
            recorded,
            replayed,
        } => {
            eprintln!("replay diverged at step {step}: recorded digest {recorded:016x}, replayed {replayed:016x}");
            std::process::exit(1);
        }
    }
}

/// Completes on Ctrl-C (SIGINT) or SIGTERM, what `kill`, CI runners and
/// container managers send: either way the server shuts down cleanly and
/// a `--record` file is complete.
async fn stop_signal() {
    use tokio::signal::unix::{signal, SignalKind};
    match signal(SignalKind::terminate()) {
        Ok(mut term) => {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
        }
        Err(e) => {
            tracing::warn!(error = %e, "cannot watch SIGTERM; only Ctrl-C stops the server cleanly");
            let _ = tokio::signal::ctrl_c().await;
        }
    }
    tracing::info!("stop signal received");
}
