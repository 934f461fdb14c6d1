//! `simx-explore`: the thesis's exploration, against a simx server.
//!
//! Without `--connect` it starts an embedded server on a loopback port with
//! the scene (default `thesis_room`) and explores it. Exit codes: 0 the
//! exploration ended by its own rule, 3 `--max-sim-time` ran out, 2 any
//! error (clap's usage errors exit 2 too).

mod args;
mod progress;

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Parser;
use simx_client::Simx;
use simx_explorer::explore::{
    explore_observed, ground_truth, Exploration, ExploreConfig, FrontierRule, Observer,
};
use simx_explorer::output::{
    merge_maps, write_map_png, write_pose_plots, write_ros_map, write_trajectory,
};
use simx_explorer::summary::{Run, Summary};
use simx_scenes::{GridSpec, Scene};
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

use crate::args::Args;
use crate::progress::ProgressLine;

fn main() {
    let args = Args::parse();
    simx_server::logging::log_to_stderr("warn");
    match run(&args) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("simx-explore: {e:#}");
            std::process::exit(2);
        }
    }
}

fn run(a: &Args) -> anyhow::Result<i32> {
    let mut scene = simx_scenes::load(&a.scene)?;
    if let Some(preset) = a.slip {
        scene = scene.with_slip(preset.config())?;
    }
    let scene = Arc::new(scene);
    let robots = team(a, &scene)?;
    let _server;
    let addr = match &a.connect {
        Some(addr) => addr.clone(),
        None => {
            let server = embedded_server(a, &scene, robots.len())?;
            if let Some(view) = server.view_addr() {
                eprintln!("view listening on {view}");
            }
            let addr = server.addr().to_string();
            _server = server;
            addr
        }
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let spec = GridSpec::thesis();
    let wall = Instant::now();
    let results = explore_all(a, &scene, &robots, &addr, spec)?;
    let wall_time_s = wall.elapsed().as_secs_f64();
    let maps: Vec<_> = results.iter().map(|(_, r)| &r.map).collect();
    let merged = merge_maps(&maps).context("no explorer returned a map")?;
    write_outputs(a, &merged, &results)?;
    let summary = Summary::new(Run {
        scene: &scene,
        seed: a.seed,
        frontier: a.frontier,
        planner: a.planner(),
        pose: a.pose,
        spec,
        robots: &results,
        merged: &merged,
        wall_time_s,
    });
    report(a, &summary)?;
    if a.hold {
        hold();
    }
    if !summary.finished() {
        eprintln!(
            "simx-explore: --max-sim-time of {} s reached before the exploration ended",
            a.max_sim_time
        );
        return Ok(3);
    }
    Ok(0)
}

/// The robots to drive: `--robot`, or the scene's first `--robots`.
fn team(a: &Args, scene: &Scene) -> anyhow::Result<Vec<String>> {
    let n = usize::from(a.robots);
    let robots: Vec<String> = match &a.robot {
        Some(r) if n == 1 => vec![r.clone()],
        Some(_) => bail!("--robot and --robots > 1 do not go together"),
        None if n > scene.robots.len() => bail!(
            "--robots {n}: the scene {:?} has {} robots",
            scene.name,
            scene.robots.len()
        ),
        None => scene.robots[..n].iter().map(|r| r.name.clone()).collect(),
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
    Ok(robots)
}

/// A lockstep server for the scene on a loopback port.
fn embedded_server(a: &Args, scene: &Arc<Scene>, robots: usize) -> anyhow::Result<EmbeddedServer> {
    let mut config = ServerConfig::new(scene.clone());
    config.sim.pacing = Pacing::Sync;
    config.sim.client_timeout = Duration::from_secs(60);
    // All explorers start at step 0 together, whatever the thread timing.
    config.sim.sync_clients = robots;
    config.sim.record = a.record.clone();
    config.sim.mcap = a.mcap.clone();
    config.view_bind = a.view;
    Ok(EmbeddedServer::start(config)?)
}

/// `--hold`: the page stays up, showing the end of the run, until the process is killed.
fn hold() -> ! {
    eprintln!("simx-explore: the exploration has ended; the view stays up until killed (Ctrl-C)");
    loop {
        std::thread::park();
    }
}

/// The configuration of the `k`-th explorer.
fn config(a: &Args, scene: &Scene, robot: &str, k: usize, spec: GridSpec) -> ExploreConfig {
    let mut cfg = ExploreConfig::thesis(robot, a.seed.wrapping_add(k as u64));
    cfg.frontier = a.frontier;
    cfg.planner = a.planner();
    cfg.pose = a.pose;
    // The grid mode is the fixed loop: no creeping while turning, paths followed to the goal.
    cfg.stop_while_turning = a.frontier == FrontierRule::Grid;
    cfg.follow_to_goal = a.frontier == FrontierRule::Grid;
    cfg.max_sim_time = a.max_sim_time;
    cfg.keep_hits = !a.forget_hits;
    cfg.plan_inflation = a.plan_inflation;
    cfg.prm_nodes = a.prm_nodes.into();
    cfg.grid = spec;
    cfg.truth = ground_truth(scene, robot, spec);
    cfg.publish_map = a.view.is_some() || a.mcap.is_some() || a.show_map;
    if a.plots {
        cfg.plot_dir = Some(if a.robots > 1 {
            a.out.join(robot.replace('#', "_"))
        } else {
            a.out.clone()
        });
    }
    cfg
}

/// One explorer thread per robot, each with its own connection.
fn explore_all(
    a: &Args,
    scene: &Scene,
    robots: &[String],
    addr: &str,
    spec: GridSpec,
) -> anyhow::Result<Vec<(String, Exploration)>> {
    let handles: Vec<_> = robots
        .iter()
        .enumerate()
        .map(|(k, robot)| {
            let cfg = config(a, scene, robot, k, spec);
            let addr = addr.to_string();
            // The first robot's progress is shown on stderr.
            let mut observer: Box<dyn Observer + Send> = if k == 0 {
                Box::new(ProgressLine::on_stderr())
            } else {
                Box::new(())
            };
            std::thread::spawn(move || -> anyhow::Result<Exploration> {
                let mut simx = Simx::start(
                    &addr,
                    true,
                    Duration::from_secs(10),
                    &format!("simx-explore {}", cfg.robot),
                )
                .context("connecting to the server")?;
                let out = explore_observed(&mut simx, &cfg, observer.as_mut())
                    .with_context(|| format!("exploring with {}", cfg.robot))?;
                simx.finish();
                Ok(out)
            })
        })
        .collect();
    let mut results = Vec::new();
    for (h, name) in handles.into_iter().zip(robots) {
        let out = h
            .join()
            .map_err(|_| anyhow::anyhow!("an explorer thread panicked"))??;
        results.push((name.clone(), out));
    }
    Ok(results)
}

/// map.png, map.pgm + map.yaml and trajectory.csv.
fn write_outputs(
    a: &Args,
    merged: &simx_explorer::mapping::OccupancyGrid,
    results: &[(String, Exploration)],
) -> anyhow::Result<()> {
    let trajs: Vec<_> = results
        .iter()
        .map(|(_, r)| r.trajectory.as_slice())
        .collect();
    write_map_png(&a.out.join("map.png"), merged, &trajs)?;
    write_ros_map(&a.out, merged)?;
    let named: Vec<(&str, &[_])> = results
        .iter()
        .map(|(name, r)| (name.as_str(), r.trajectory.as_slice()))
        .collect();
    write_trajectory(&a.out.join("trajectory.csv"), &named)?;
    if a.plots {
        write_pose_plots(&a.out, merged, &named)?;
    }
    Ok(())
}

/// summary.json, and the summary on stdout: one JSON line, or one sentence.
fn report(a: &Args, s: &Summary) -> anyhow::Result<()> {
    std::fs::write(a.out.join("summary.json"), serde_json::to_string_pretty(s)?)?;
    if a.json {
        println!("{}", serde_json::to_string(s)?);
    } else {
        println!(
            "{}: {} after {:.0} s simulated in {:.1} s ({:.0}x real time): coverage {:.3}, map error {:.4}, {} collisions; wrote {}",
            s.scene,
            s.robots[0].finished_reason,
            s.sim_time_s,
            s.wall_time_s,
            s.real_time_factor,
            s.coverage,
            s.map_error,
            s.collisions,
            a.out.display()
        );
    }
    Ok(())
}
