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
    /// Built-in scene, generated scene (gen:FAMILY:SEED) or TOML scene file.
    #[arg(long, value_name = "NAME|FILE", default_value = simx_scenes::DEFAULT_SCENE)]
    scene: String,
    /// TCP port of the native simx protocol, 0 for any free one.
    #[arg(long, value_name = "P", default_value_t = 19998)]
    port: u16,
    /// TCP port of V-REP's legacy remote API (simxStart's port), 0 for any
    /// free one, `off` for no legacy listener.
    #[arg(long, value_name = "P|off", default_value = "19997", value_parser = listener_port)]
    legacy_port: ListenerPort,
    /// TCP port of CoppeliaSim's ZMQ remote API (ZMTP 3, as
    /// `coppeliasim-zmqremoteapi-client` speaks it), 0 for any free one,
    /// `off` for none.
    #[arg(long, value_name = "P|off", default_value = "23000", value_parser = listener_port)]
    zmq_port: ListenerPort,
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
    /// Wheel slip of every youBot base, instead of the scene's `[slip]`:
    /// the body strays from its wheels' kinematics; the wheel encoders
    /// count what the wheels turned.
    #[arg(long, value_enum, value_name = "PRESET")]
    slip: Option<simx_scenes::SlipPreset>,
    /// Drop a synchronous client that keeps the others waiting this long.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, value_parser = seconds)]
    client_timeout: f64,
    /// Start the simulation without waiting for a client's start.
    #[arg(long)]
    autostart: bool,
    /// Never step a copy of the world ahead of the lockstep triggers. By
    /// default, with two cores or more, the server steps one while the
    /// clients think and takes it when their commands changed nothing:
    /// the same results, sooner.
    #[arg(long)]
    no_lookahead: bool,
    /// Write every applied command and every step's digest to FILE.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    /// Re-run a record headless and check every digest (exit 0 if all
    /// match, 1 at the first that differs; a record cut short by a kill
    /// replays up to the cut).
    #[arg(long, value_name = "FILE")]
    replay: Option<PathBuf>,
    /// Print every object of the scene a client can ask for (handle, name,
    /// what it is), then exit.
    #[arg(long)]
    list_objects: bool,
    /// Serve the live view, a page for a browser, on ADDR:PORT (port 0: any
    /// free one); with --replay, the record plays there (pause, step, speed).
    #[arg(long, value_name = "ADDR:PORT")]
    view: Option<std::net::SocketAddr>,
    /// Write the run as an MCAP file for Foxglove (scans, poses, transforms
    /// at 10 Hz of simulated time; clients' map signals as grids and paths).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
}

const ABOUT: &str = "\
Serve a scene over TCP in three protocols at once, over one world: the simx
wire protocol (length-prefixed bincode frames, --port, default 19998), as the
simx client library sends it; V-REP's own legacy remote API (--legacy-port,
default 19997), as unmodified simx* clients send it (the C library, MATLAB's
remApi, Python's sim.py / vrep.py, DQ Robotics' DQ_VrepInterface); and
CoppeliaSim's ZMQ remote API (--zmq-port, default 23000), as the unmodified
coppeliasim-zmqremoteapi-client sends it.";

const AFTER_HELP: &str = "\
It prints `listening on ADDR:PORT` (native), then `legacy listening on
ADDR:PORT` and `zmq listening on ADDR:PORT` for the listeners that are on,
once it accepts connections; Ctrl-C or SIGTERM stops it cleanly (a record
is complete).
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

/// `--legacy-port` and `--zmq-port`: a port, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ListenerPort {
    /// Listen on this port (0: any free one).
    On(u16),
    /// No such listener.
    Off,
}

/// A port number, or `off`.
fn listener_port(text: &str) -> Result<ListenerPort, String> {
    if text.eq_ignore_ascii_case("off") {
        return Ok(ListenerPort::Off);
    }
    text.parse::<u16>()
        .map(ListenerPort::On)
        .map_err(|_| "a port number (0..=65535) or `off`".into())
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
    let command =
        Args::command().after_help(format!("{AFTER_HELP}\n{}", simx_scenes::scenes_help()));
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
    simx_server::logging::log_to_stderr("info");
    if let Some(file) = &args.replay {
        return replay_command(file, args.view, args.mcap.as_deref());
    }
    let mut scene = simx_scenes::load(&args.scene)?;
    if let Some(preset) = args.slip {
        scene = scene.with_slip(preset.config())?;
    }
    let scene = Arc::new(scene);
    if args.list_objects {
        print!("{}", simx_server::world::objects::object_listing(&scene));
        return Ok(());
    }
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
    config.sim.lookahead &= !args.no_lookahead;
    config.sim.sync_clients = args.sync_clients;
    config.sim.record = args.record;
    config.sim.mcap = args.mcap;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    let (bind, port) = (args.bind, args.port);
    let (legacy_port, zmq_port) = (args.legacy_port, args.zmq_port);
    rt.block_on(async move {
        let native = listen(&bind, port).await?;
        let legacy = match legacy_port {
            ListenerPort::On(port) => Some(listen(&bind, port).await?),
            ListenerPort::Off => None,
        };
        let zmq = match zmq_port {
            ListenerPort::On(port) => Some(listen(&bind, port).await?),
            ListenerPort::Off => None,
        };
        let view = listen_view(args.view, &mut config).await?;
        // Every line in one write, once every listener is bound: a reader
        // that takes the first line and closes the pipe does not make the
        // others fail.
        let mut lines = format!("listening on {}\n", native.local_addr()?);
        if let Some(legacy) = &legacy {
            lines += &format!("legacy listening on {}\n", legacy.local_addr()?);
        }
        if let Some(zmq) = &zmq {
            lines += &format!("zmq listening on {}\n", zmq.local_addr()?);
        }
        if let Some((view, _)) = &view {
            lines += &format!("view listening on {}\n", view.local_addr()?);
        }
        print!("{lines}");
        std::io::Write::flush(&mut std::io::stdout())?;
        let stop = StopOnce::watch();
        view.map(|(listener, hub)| tokio::spawn(simx_view::serve(listener, hub, stop.wait())));
        simx_server::serve(native, legacy, zmq, config, stop.wait()).await?;
        anyhow::Ok(())
    })
}

async fn listen(bind: &str, port: u16) -> anyhow::Result<tokio::net::TcpListener> {
    tokio::net::TcpListener::bind((bind, port))
        .await
        .with_context(|| format!("cannot listen on {bind}:{port}"))
}

/// `--replay FILE`, headless or on the page (`--view`, with `--mcap` if given).
fn replay_command(
    file: &std::path::Path,
    view: Option<std::net::SocketAddr>,
    mcap: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    match view {
        Some(at) => view_replay(file, at, mcap),
        None if mcap.is_some() => anyhow::bail!("--mcap with --replay needs --view"),
        None => replay_record(file),
    }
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

/// The stop signal, for every task that waits for it (the listeners and the view).
#[derive(Clone)]
struct StopOnce(tokio::sync::watch::Receiver<bool>);

impl StopOnce {
    /// Watches for Ctrl-C or SIGTERM ([`stop_signal`]) on the current runtime.
    fn watch() -> StopOnce {
        let (tx, rx) = tokio::sync::watch::channel(false);
        tokio::spawn(async move {
            stop_signal().await;
            let _ = tx.send(true);
        });
        StopOnce(rx)
    }

    /// Completes once the signal has come.
    fn wait(&self) -> impl std::future::Future<Output = ()> + Send + 'static {
        let mut rx = self.0.clone();
        async move {
            let _ = rx.wait_for(|stopped| *stopped).await;
        }
    }
}

/// `--view`: its listener, and the hub the simulation feeds; `None` without `--view`.
async fn listen_view(
    at: Option<std::net::SocketAddr>,
    config: &mut ServerConfig,
) -> anyhow::Result<Option<(tokio::net::TcpListener, simx_view::ViewHub)>> {
    let Some(at) = at else { return Ok(None) };
    let listener = tokio::net::TcpListener::bind(at)
        .await
        .with_context(|| format!("cannot listen on {at} for the view"))?;
    let hub = simx_view::ViewHub::new(&config.sim.scene);
    config.sim.view = Some(hub.clone());
    Ok(Some((listener, hub)))
}

/// `--replay FILE --view ADDR:PORT`: the record plays on the page until
/// Ctrl-C; the outcome is printed as soon as it is known (exit 1 if it diverged).
fn view_replay(
    file: &std::path::Path,
    at: std::net::SocketAddr,
    mcap: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    let scene = simx_server::record::Replayer::open(file)
        .with_context(|| format!("replaying {}", file.display()))?
        .world()
        .scene()
        .clone();
    let outcome = rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(at)
            .await
            .with_context(|| format!("cannot listen on {at} for the view"))?;
        println!("view listening on {}", listener.local_addr()?);
        let hub = simx_view::ViewHub::new(&scene);
        let stop = StopOnce::watch();
        tokio::spawn(simx_view::serve(listener, hub.clone(), stop.wait()));
        let report = |outcome: &ReplayOutcome| println!("{}", describe(outcome));
        simx_server::view::replay_in_view(file, hub, mcap, 1.0, report, stop.wait())
            .await
            .with_context(|| format!("replaying {}", file.display()))
    })?;
    if matches!(outcome, Some(ReplayOutcome::Diverged { .. })) {
        std::process::exit(1);
    }
    Ok(())
}

fn describe(outcome: &ReplayOutcome) -> String {
    match outcome {
        ReplayOutcome::Ok { steps } => format!("replay ok: {steps} steps"),
        ReplayOutcome::Truncated { steps } => format!("replay ok: {steps} steps, then the record ends in the middle of an entry"),
        ReplayOutcome::Diverged { step, recorded, replayed } => format!("replay diverged at step {step}: recorded digest {recorded:016x}, replayed {replayed:016x}"),
    }
}
