//! `simx-server`: serve a scene over the simx remote API.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context};
use simx_server::record::{replay, ReplayOutcome};
use simx_server::{Pacing, ServerConfig, SyncRule};

const USAGE: &str =
    "usage: simx-server [--scene NAME|FILE] [--port P] [--bind ADDR] [--mode realtime|fast|sync]
                   [--sync all|any] [--sync-clients N] [--seed N] [--client-timeout SECONDS]
                   [--autostart] [--record FILE]
       simx-server --replay FILE";

const HELP: &str = "
Serve a scene over the simx remote API (V-REP's legacy remote API over TCP).

  --scene NAME|FILE         built-in scene or TOML scene file [thesis_room]
  --port P                  TCP port, 0 for any free one [19997]
  --bind ADDR               address to listen on [127.0.0.1]
  --mode realtime|fast|sync pacing while no client is synchronous: wall-clock
                            time, as fast as possible, or only on triggers [realtime]
  --sync all|any            with synchronous clients, step when all of them have
                            triggered (a barrier) or when any has (V-REP's rule) [all]
  --sync-clients N          hold the first step until N clients are synchronous [0]
  --seed N                  seed of the world's noise [the scene's]
  --client-timeout SECONDS  drop a synchronous client that keeps the others
                            waiting this long [10]
  --autostart               start the simulation without waiting for a client's start
  --record FILE             write every applied command and every step's digest
  --replay FILE             re-run a record headless and check every digest
                            (exit 0 if all match, 1 at the first that differs;
                            a record cut short by a kill replays up to the cut)

It prints `listening on ADDR:PORT` once it accepts connections; Ctrl-C or
SIGTERM stops it cleanly (a record is complete).
Errors are one line on stderr and exit code 2.
";

fn main() {
    if let Err(e) = run() {
        // One clear line, whatever RUST_BACKTRACE says.
        eprintln!("simx-server: {e:#}");
        std::process::exit(2);
    }
}

fn run() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let mut scene = simx_scenes::DEFAULT_SCENE.to_string();
    let mut port = 19997u16;
    let mut bind = "127.0.0.1".to_string();
    let mut pacing = Pacing::RealTime;
    let mut sync_rule = SyncRule::All;
    let mut seed: Option<u64> = None;
    let mut timeout = 10.0f64;
    let mut autostart = false;
    let mut sync_clients = 0usize;
    let mut record: Option<PathBuf> = None;
    let mut replay_file: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || {
            args.next()
                .with_context(|| format!("{a} needs a value\n{USAGE}"))
        };
        match a.as_str() {
            "--scene" => scene = value()?,
            "--port" => {
                port = value()?
                    .parse()
                    .context("--port takes a number from 0 to 65535")?
            }
            "--bind" => bind = value()?,
            "--mode" => {
                pacing = match value()?.as_str() {
                    "realtime" => Pacing::RealTime,
                    "fast" => Pacing::Fast,
                    "sync" => Pacing::Sync,
                    m => bail!("unknown --mode {m:?}: realtime, fast or sync"),
                }
            }
            "--sync" => {
                sync_rule = match value()?.as_str() {
                    "all" => SyncRule::All,
                    "any" => SyncRule::Any,
                    m => bail!("unknown --sync {m:?}: all or any"),
                }
            }
            "--seed" => seed = Some(value()?.parse().context("--seed takes a whole number")?),
            "--client-timeout" => {
                timeout = value()?.parse().context("--client-timeout takes seconds")?;
                if !(timeout.is_finite() && timeout > 0.0 && timeout < 1e6) {
                    bail!("--client-timeout must be a positive number of seconds");
                }
            }
            "--autostart" => autostart = true,
            "--sync-clients" => {
                sync_clients = value()?
                    .parse()
                    .context("--sync-clients takes a whole number")?
            }
            "--record" => record = Some(value()?.into()),
            "--replay" => replay_file = Some(value()?.into()),
            "-h" | "--help" => {
                println!(
                    "{USAGE}\n{HELP}\nBuilt-in scenes: {}.",
                    simx_scenes::builtin_names()
                );
                return Ok(());
            }
            other => bail!("unknown argument {other:?}\n{USAGE}"),
        }
    }
    if let Some(file) = replay_file {
        let started = std::time::Instant::now();
        match replay(&file).with_context(|| format!("replaying {}", file.display()))? {
            ReplayOutcome::Ok { steps } => {
                println!(
                    "replay ok: {steps} steps ({:.3} s)",
                    started.elapsed().as_secs_f64()
                );
                return Ok(());
            }
            ReplayOutcome::Truncated { steps } => {
                println!(
                    "replay ok: {steps} steps, then the record ends in the middle of an entry (the recording server was killed?) ({:.3} s)",
                    started.elapsed().as_secs_f64()
                );
                return Ok(());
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
    let scene = Arc::new(simx_scenes::load(&scene)?);
    let mut config = ServerConfig::new(scene.clone());
    config.sim.pacing = pacing;
    config.sim.sync_rule = sync_rule;
    config.sim.seed = seed.unwrap_or(scene.seed);
    config.sim.client_timeout = Duration::from_secs_f64(timeout);
    config.sim.autostart = autostart;
    if sync_clients > config.max_clients {
        bail!(
            "--sync-clients {sync_clients}: the server takes at most {} clients",
            config.max_clients
        );
    }
    config.sim.sync_clients = sync_clients;
    config.sim.record = record;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind((bind.as_str(), port))
            .await
            .with_context(|| format!("cannot listen on {bind}:{port}"))?;
        println!("listening on {}", listener.local_addr()?);
        simx_server::run(listener, config, stop_signal()).await?;
        anyhow::Ok(())
    })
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
