//! `simx-explore`: the thesis's exploration, against a simx server.
//!
//! Without `--connect` it starts an embedded server on a loopback port with
//! the scene (default `thesis_room`) and explores it.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context};
use serde_json::json;
use simx_cli::parse;
use simx_client::explore::{
    coverage, explore, ground_truth, map_error, time_to, Exploration, ExploreConfig, FrontierRule,
};
use simx_client::output::{merge_maps, write_map_png, write_ros_map, write_trajectory};
use simx_client::Simx;
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

const USAGE: &str = "usage: simx-explore [--connect ADDR:PORT] [--scene NAME|FILE] [--robot NAME] [--robots N]
                    [--seed N] [--out DIR] [--max-sim-time S] [--frontier thesis|grid] [--plots] [--json]
                    [--record FILE]";

const HELP: &str = "
Explore a scene as the 2018 thesis does (scan, frontier, PRM path, drive;
repeat), against an embedded server or a running simx-server.

  --connect ADDR:PORT    use a running simx-server instead of an embedded one
  --scene NAME|FILE      built-in scene or TOML scene file [thesis_room]
  --robot NAME           the robot to drive [the scene's first]
  --robots N             explore with the scene's first N robots together, 1 to 64 [1]
  --seed N               seed of the roadmaps, N + k for the k-th robot; the
                         world keeps its scene's seed [1]
  --out DIR              where map.png, map.pgm + map.yaml, trajectory.csv and
                         summary.json go [out]
  --max-sim-time S       give up after S simulated seconds [7200]
  --frontier thesis|grid the thesis loop as written, or the fixed grid loop [thesis]
  --plots                also write one plot of map, roadmap and path per plan
  --json                 print the summary as one JSON line on stdout
  --record FILE          the embedded server records the run (simx-server
                         --replay FILE checks it); not with --connect

Exit codes: 0 the exploration ended by its own rule, 3 --max-sim-time ran
out, 2 any error (bad arguments, unknown robot, lost server).
";

struct Args {
    connect: Option<String>,
    scene: String,
    robot: Option<String>,
    robots: usize,
    seed: u64,
    out: PathBuf,
    max_sim_time: f64,
    frontier: FrontierRule,
    plots: bool,
    json: bool,
    record: Option<PathBuf>,
}

fn args() -> anyhow::Result<Args> {
    let mut a = Args {
        connect: None,
        scene: simx_scenes::DEFAULT_SCENE.into(),
        robot: None,
        robots: 1,
        seed: 1,
        out: "out".into(),
        max_sim_time: 7200.0,
        frontier: FrontierRule::Thesis,
        plots: false,
        json: false,
        record: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        match flag.as_str() {
            "--connect" => a.connect = Some(parse(&flag, it.next())?),
            "--scene" => a.scene = parse(&flag, it.next())?,
            "--robot" => a.robot = Some(parse(&flag, it.next())?),
            "--robots" => a.robots = parse(&flag, it.next())?,
            "--seed" => a.seed = parse(&flag, it.next())?,
            "--out" => a.out = parse::<String>(&flag, it.next())?.into(),
            "--max-sim-time" => a.max_sim_time = parse(&flag, it.next())?,
            "--frontier" => {
                a.frontier = match parse::<String>(&flag, it.next())?.as_str() {
                    "thesis" => FrontierRule::Thesis,
                    "grid" => FrontierRule::Grid,
                    f => bail!("--frontier {f:?}: thesis or grid"),
                }
            }
            "--plots" => a.plots = true,
            "--json" => a.json = true,
            "--record" => a.record = Some(parse::<String>(&flag, it.next())?.into()),
            "-h" | "--help" => {
                println!(
                    "{USAGE}\n{HELP}\nBuilt-in scenes: {}.",
                    simx_scenes::builtin_names()
                );
                std::process::exit(0);
            }
            f => bail!("unknown argument {f:?}\n{USAGE}"),
        }
    }
    if !(a.max_sim_time.is_finite() && a.max_sim_time > 0.0) {
        bail!("--max-sim-time must be a positive number of seconds");
    }
    if a.record.is_some() && a.connect.is_some() {
        bail!(
            "--record goes with the embedded server: give it to simx-server instead of --connect"
        );
    }
    if a.robots == 0 || a.robots > 64 {
        bail!("--robots must be from 1 to 64");
    }
    Ok(a)
}

fn main() {
    match run() {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("simx-explore: {e:#}");
            std::process::exit(2);
        }
    }
}

fn run() -> anyhow::Result<i32> {
    simx_cli::init_tracing();
    let a = args()?;
    let scene = Arc::new(simx_scenes::load(&a.scene)?);
    let robots: Vec<String> = match (&a.robot, a.robots) {
        (Some(r), 1) => vec![r.clone()],
        (Some(_), _) => bail!("--robot and --robots > 1 do not go together"),
        (None, n) => {
            if n > scene.robots.len() {
                bail!(
                    "--robots {n}: the scene {:?} has {} robots",
                    scene.name,
                    scene.robots.len()
                );
            }
            scene.robots[..n].iter().map(|r| r.name.clone()).collect()
        }
    };
    for r in &robots {
        if scene.robot_index(r).is_none() && a.connect.is_none() {
            bail!(
                "unknown robot {r:?}: the scene {:?} has {:?}",
                scene.name,
                scene.robots.iter().map(|r| &r.name).collect::<Vec<_>>()
            );
        }
    }
    let _server;
    let addr = match &a.connect {
        Some(addr) => addr.clone(),
        None => {
            let mut config = ServerConfig::new(scene.clone());
            config.sim.pacing = Pacing::Sync;
            config.sim.client_timeout = Duration::from_secs(60);
            // All explorers start at step 0 together, whatever the thread timing.
            config.sim.sync_clients = robots.len();
            config.sim.record = a.record.clone();
            let server = EmbeddedServer::start(config)?;
            let addr = server.addr().to_string();
            _server = server;
            addr
        }
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let spec = simx_scenes::GridSpec::thesis();
    let wall = std::time::Instant::now();
    let handles: Vec<_> = robots
        .iter()
        .enumerate()
        .map(|(k, robot)| {
            let mut cfg = ExploreConfig::thesis(robot, a.seed.wrapping_add(k as u64));
            cfg.frontier = a.frontier;
            // The grid mode is the fixed loop: no creeping while turning.
            cfg.stop_while_turning = a.frontier == FrontierRule::Grid;
            cfg.follow_to_goal = a.frontier == FrontierRule::Grid;
            cfg.max_sim_time = a.max_sim_time;
            cfg.grid = spec;
            cfg.progress = k == 0;
            cfg.truth = ground_truth(&scene, robot, spec);
            if a.plots {
                cfg.plot_dir = Some(if robots.len() > 1 {
                    a.out.join(robot.replace('#', "_"))
                } else {
                    a.out.clone()
                });
            }
            let addr = addr.clone();
            std::thread::spawn(move || -> anyhow::Result<Exploration> {
                let mut simx = Simx::start(
                    &addr,
                    true,
                    Duration::from_secs(10),
                    &format!("simx-explore {}", cfg.robot),
                )
                .context("connecting to the server")?;
                let out = explore(&mut simx, &cfg)
                    .with_context(|| format!("exploring with {}", cfg.robot))?;
                simx.finish();
                Ok(out)
            })
        })
        .collect();
    let mut results = Vec::new();
    for h in handles {
        results.push(
            h.join()
                .map_err(|_| anyhow::anyhow!("an explorer thread panicked"))??,
        );
    }
    let wall_time = wall.elapsed().as_secs_f64();
    let maps: Vec<_> = results.iter().map(|r| &r.map).collect();
    let merged = merge_maps(&maps).context("no explorer returned a map")?;
    let (truth, reach) = {
        let t = simx_scenes::GroundTruth::rasterise(&scene, spec);
        let mut reach = vec![false; spec.len()];
        for r in &robots {
            if let Some(spec_r) = scene.robots.iter().find(|x| &x.name == r) {
                for (i, v) in t
                    .reachable_free([spec_r.start.x, spec_r.start.y])
                    .into_iter()
                    .enumerate()
                {
                    reach[i] |= v;
                }
            }
        }
        (t, reach)
    };
    let cov = coverage(&merged, &reach);
    let err = map_error(&merged, &truth);
    let trajs: Vec<_> = results.iter().map(|r| r.trajectory.as_slice()).collect();
    write_map_png(&a.out.join("map.png"), &merged, &trajs)?;
    write_ros_map(&a.out, &merged)?;
    let named: Vec<(&str, &[_])> = robots
        .iter()
        .map(|s| s.as_str())
        .zip(trajs.iter().copied())
        .collect();
    write_trajectory(&a.out.join("trajectory.csv"), &named)?;
    let sim_time = results.iter().map(|r| r.sim_time_s).fold(0.0, f64::max);
    let curve = &results[0].coverage_curve;
    let per_robot: Vec<_> = results
        .iter()
        .zip(&robots)
        .map(|(r, name)| {
            let own = ground_truth(&scene, name, spec).map(|(_, reach)| coverage(&r.map, &reach));
            json!({
                "robot": name, "finished_reason": r.finished.as_str(), "coverage": own,
                "sim_time_s": r.sim_time_s, "steps": r.steps, "scans": r.scans, "plans": r.plans,
                "path_length_m": r.path_length_m, "collisions": r.collisions, "stalls": r.stalls, "escapes": r.escapes,
                "map_digest": format!("{:016x}", r.map.digest()),
            })
        })
        .collect();
    let finished_ok = results.iter().all(|r| r.finished.is_thesis_end());
    let summary = json!({
        "scene": scene.name,
        "seed": a.seed,
        "frontier": match a.frontier { FrontierRule::Thesis => "thesis", FrontierRule::Grid => "grid" },
        "finished_reason": if finished_ok { results[0].finished.as_str() } else { "max_sim_time" },
        "coverage": cov,
        "map_error": err,
        "sim_time_s": sim_time,
        "wall_time_s": wall_time,
        "real_time_factor": sim_time / wall_time.max(1e-9),
        "steps": results.iter().map(|r| r.steps).sum::<u64>(),
        "scans": results.iter().map(|r| r.scans).sum::<u64>(),
        "plans": results.iter().map(|r| r.plans).sum::<u64>(),
        "path_length_m": results.iter().map(|r| r.path_length_m).sum::<f64>(),
        "collisions": results.iter().map(|r| r.collisions).sum::<i32>(),
        "stalls": results.iter().map(|r| r.stalls).sum::<u64>(),
        "escapes": results.iter().map(|r| r.escapes).sum::<u64>(),
        "t90_s": time_to(curve, 0.9),
        "t99_s": time_to(curve, 0.99),
        "map_digest": format!("{:016x}", merged.digest()),
        "world_digest": format!("{:016x}", results[0].world_digest),
        "robots": per_robot,
    });
    std::fs::write(
        a.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    if a.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        println!(
            "{}: {} after {:.0} s simulated in {:.1} s ({:.0}x real time): coverage {:.3}, map error {:.4}, {} collisions; wrote {}",
            scene.name,
            results[0].finished.as_str(),
            sim_time,
            wall_time,
            sim_time / wall_time.max(1e-9),
            cov,
            err,
            summary["collisions"],
            a.out.display()
        );
    }
    if !finished_ok {
        eprintln!(
            "simx-explore: --max-sim-time of {} s reached before the exploration ended",
            a.max_sim_time
        );
        return Ok(3);
    }
    Ok(0)
}
