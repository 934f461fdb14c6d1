//! `simx-localise`: global localisation with Monte Carlo localisation on a
//! known map, from random start poses the filter is not told, each against
//! a fresh embedded server (issue 14).
//!
//! The known map is the scene's ground truth at the explorer's grid
//! (`GridSpec::thesis()`), free where the laser can reach from the scene's
//! start and unknown beyond. Exit codes: 0 every start ran (whether or not
//! it converged), 2 any error (clap's usage errors exit 2 too).

mod args;
mod convergence;
mod known_map;
mod motion;
mod report;
mod starts;
mod trial;

use std::time::Instant;

use anyhow::Context;
use clap::Parser;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use simx_estimation::kld::KldSampling;
use simx_estimation::likelihood::LikelihoodField;
use simx_estimation::mcl::MclConfig;

use crate::args::Args;
use crate::motion::Schedule;
use crate::report::RunId;
use crate::trial::{run_start, Outcome, Setup};

/// The likelihood field's hit spread, metres (two cells of the map).
const FIELD_SIGMA: f64 = 0.15;
/// The likelihood field's share of random returns.
const FIELD_Z_RAND: f64 = 0.05;

/// KLD-sampling's floor: enough that a second mode keeps a few particles
/// while the first gathers (AMCL's default floor, 500, loses it more often).
const MIN_PARTICLES: usize = 3000;

fn main() {
    let args = Args::parse();
    simx_server::logging::log_to_stderr("warn");
    if let Err(e) = run(&args) {
        eprintln!("simx-localise: {e:#}");
        std::process::exit(2);
    }
}

fn run(a: &Args) -> anyhow::Result<()> {
    let scene = simx_scenes::load(&a.scene)?.with_slip(a.slip.config())?;
    let robot = scene
        .robots
        .first()
        .with_context(|| format!("the scene {:?} has no robot", scene.name))?;
    let (truth, reachable) = known_map::ground_truth(&scene, [robot.start.x, robot.start.y]);
    let map = known_map::known_map(&truth, &reachable);
    let field = LikelihoodField::new(&map, FIELD_SIGMA, FIELD_Z_RAND)
        .context("the known map has no surface to localise against")?;
    let half_width = robot.model.footprint_half_extents()[0];
    let prior = known_map::particle_prior(&map, half_width);
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let starts = starts::sample_starts(&truth, &reachable, a.clearance, a.starts.into(), &mut rng)?;
    let setup = Setup {
        scene: &scene,
        prior: &prior,
        field: &field,
        config: MclConfig {
            particles: a.particles as usize,
            kld: Some(KldSampling {
                min_particles: MIN_PARTICLES.min(a.particles as usize),
                ..KldSampling::default()
            }),
            ..MclConfig::default()
        },
        max_sim_time: a.max_sim_time,
        update_every: a.update_every.into(),
        schedule: Schedule {
            first_turn_s: a.first_turn,
            drive_m: a.drive,
            open_half_angle: 15.0f64.to_radians(),
            open_range_m: 2.0,
            margin_m: 0.4,
            half_extents: robot.model.footprint_half_extents(),
        },
    };
    let id = RunId {
        scene: &scene.name,
        seed: a.seed,
    };
    let wall = Instant::now();
    let outcomes = run_all(a, &setup, id, &starts)?;
    let wall_time_s = wall.elapsed().as_secs_f64();
    if a.json {
        println!("{}", report::summary_line(id, &outcomes, wall_time_s));
    } else {
        print!("{}", report::table(id, &outcomes, wall_time_s));
    }
    Ok(())
}

/// Every start in turn; with `--json` each line is printed as it ends.
fn run_all(
    a: &Args,
    setup: &Setup<'_>,
    id: RunId<'_>,
    starts: &[simx_scenes::Pose2],
) -> anyhow::Result<Vec<Outcome>> {
    let mut outcomes = Vec::with_capacity(starts.len());
    for (k, start) in starts.iter().enumerate() {
        let o = run_start(setup, *start, a.seed.wrapping_add(k as u64))
            .with_context(|| format!("start {k} at {start:?}"))?;
        if a.json {
            println!("{}", report::start_line(id, k, &o));
        }
        outcomes.push(o);
    }
    Ok(outcomes)
}
