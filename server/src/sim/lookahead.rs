//! The next step, computed while the clients think.
//!
//! In lockstep the server has nothing to do between writing a step's
//! replies and reading the next triggers, and the clients have nothing to
//! do while the server steps. Many clients leave the world as it was for
//! stretches of steps (a robot driving on with the same wheel targets, a
//! sweep turning at one speed), so the task steps a copy of the world in
//! that gap ([`Lookahead::prepare`]). When the triggers come,
//! [`Lookahead::step`] compares the world, word for word, with the state
//! the copy started from ([`World::state_words`], the words the digest
//! hashes): equal, and the copy's step is the step, with its digest; not
//! equal (a command changed a wheel target or a signal), and the world
//! steps as it always did. Either way the world after the step is the one
//! a plain [`World::step`] gives, bit for bit, so records, replays and
//! digests do not depend on it.
//!
//! A guess costs a step's work in time the server would spend waiting, so
//! it is made only on a machine with a core to spare
//! (`SimConfig::lookahead`), and only while guesses pay: after a wrong one
//! the next waits 1, 3, 7, … up to [`MAX_PAUSE`] steps, and a right one
//! brings guessing back to every step. A client whose commands change at
//! every step (a controller ramping its wheels) then costs a guess every
//! few dozen steps; one that holds its commands gets nearly every step
//! ahead.

use crate::world::{StateWords, World};

/// The most steps between two guesses while they keep missing.
pub const MAX_PAUSE: u32 = 63;

/// Worlds whose signals hold more bytes than this (names and string
/// values) are not guessed: copying and comparing them would cost more
/// than the step.
pub const MAX_GUESSED_SIGNAL_BYTES: usize = 64 * 1024;

/// A step computed ahead, and the state it was computed from.
#[derive(Debug)]
struct Ahead {
    /// The words of the world it was computed from.
    from: StateWords,
    /// That world, stepped.
    world: World,
    /// Its digest.
    digest: u64,
}

/// The step computed ahead, if any, and the buffers the next guess reuses.
#[derive(Debug, Default)]
pub(super) struct Lookahead {
    ahead: Option<Ahead>,
    /// A world whose buffers the next guess reuses.
    spare: Option<World>,
    /// The present world's words, to compare with a guess's.
    now: StateWords,
    /// Words to reuse for the next guess.
    spare_words: StateWords,
    /// Steps to take before the next guess.
    pause: u32,
    /// The pause after the next wrong guess.
    backoff: u32,
    /// Steps taken from a guess.
    pub hits: u64,
    /// Steps whose guess was wrong (the world had changed since).
    pub misses: u64,
}

impl Lookahead {
    /// Whether a guess is waiting for the next step.
    pub fn is_ready(&self) -> bool {
        self.ahead.is_some()
    }

    /// Whether to guess the next step: none is waiting, and the pause
    /// since the last wrong guess is over.
    pub fn due(&self) -> bool {
        !self.is_ready() && self.pause == 0
    }

    /// Step a copy of `world` as it is now, for [`Lookahead::step`].
    pub fn prepare(&mut self, world: &World) {
        let mut next = match self.spare.take() {
            Some(mut spare) => {
                spare.copy_state_from(world);
                spare
            }
            None => world.clone(),
        };
        let mut from = std::mem::take(&mut self.spare_words);
        world.state_words(&mut from);
        next.step();
        let digest = next.digest();
        self.ahead = Some(Ahead {
            from,
            world: next,
            digest,
        });
    }

    /// Step `world` by one time step and give its digest: the guess's step
    /// when the guess started from this very state, else a step of its own.
    pub fn step(&mut self, world: &mut World) -> u64 {
        if let Some(Ahead {
            from,
            world: next,
            digest,
        }) = self.ahead.take()
        {
            world.state_words(&mut self.now);
            let unchanged = next.same_scene(world) && self.now == from;
            self.spare_words = from;
            if unchanged {
                self.hits += 1;
                self.backoff = 0;
                self.spare = Some(std::mem::replace(world, next));
                return digest;
            }
            self.misses += 1;
            self.backoff = (self.backoff * 2 + 1).min(MAX_PAUSE);
            self.pause = self.backoff;
            self.spare = Some(next);
        } else {
            self.pause = self.pause.saturating_sub(1);
        }
        world.step();
        world.digest()
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use rand_chacha::rand_core::{RngCore, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::world::HOKUYO_SIGNAL;

    /// Three youBots, laser noise and wheel slip: every generator in use.
    fn world(seed: u64) -> World {
        let mut scene = simx_scenes::load("multi_robot").unwrap();
        scene.slip = Some(simx_scenes::SlipConfig::realistic());
        scene.laser.noise = true;
        let mut w = World::new(Arc::new(scene), seed);
        w.signals.set_int(HOKUYO_SIGNAL, 2);
        w
    }

    fn wheels(w: &World) -> Vec<i32> {
        ["", "#0", "#1"]
            .iter()
            .flat_map(|suffix| {
                ["fl", "rl", "rr", "fr"].map(|j| w.handle_of(&format!("rollingJoint_{j}{suffix}")))
            })
            .map(Result::unwrap)
            .collect()
    }

    /// One of the changes a client can make between steps, or none, applied to both worlds.
    fn change(rng: &mut ChaCha8Rng, step: usize, wheels: &[i32], worlds: [&mut World; 2]) {
        let pick = rng.next_u32() % 16;
        let value = f64::from(rng.next_u32() % 200) / 20.0 - 5.0;
        for w in worlds {
            let s = &mut w.signals;
            match pick {
                0 => w
                    .set_joint_target_velocity(wheels[step % 12], value)
                    .unwrap(),
                1 => w.set_joint_target_velocity(wheels[step % 12], 0.0).unwrap(),
                2 => w
                    .set_joint_target_velocity(wheels[step % 12], -0.0)
                    .unwrap(),
                // Mode 1: one scan, after which the step switches the laser off.
                3 => s.set_int(HOKUYO_SIGNAL, 1 + (step % 2) as i32),
                4 => s.set_float("gain", value),
                5 => s.set_string("note", vec![step as u8; step % 11]),
                6 => s.clear_strings("note"),
                _ => {}
            }
        }
    }

    /// With commands, signals and laser modes changed now and then between
    /// steps (a wheel target sometimes to the value it has, sometimes to
    /// its negative zero), and a guess whenever one is due, the world goes
    /// through the very states, digests and scans of one stepped plainly,
    /// guesses hitting and missing alike.
    #[test]
    fn a_world_stepped_through_guesses_is_the_world_stepped_plainly() {
        let (mut plain, mut guessed) = (world(3), world(3));
        let wheels = wheels(&plain);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut lookahead = Lookahead::default();
        for step in 0..600 {
            change(&mut rng, step, &wheels, [&mut plain, &mut guessed]);
            plain.step();
            let digest = lookahead.step(&mut guessed);
            assert_eq!(digest, plain.digest(), "step {step}");
            assert_eq!(guessed.digest(), plain.digest(), "step {step}");
            assert_eq!(guessed.robots(), plain.robots(), "step {step}");
            assert_eq!(guessed.signals, plain.signals, "step {step}");
            if lookahead.due() {
                lookahead.prepare(&guessed);
            }
        }
        assert!(lookahead.hits > 150, "{} hits", lookahead.hits);
        assert!(lookahead.misses > 20, "{} misses", lookahead.misses);
    }

    /// A signal set between the guess and the step is a change: the guess
    /// is not used.
    #[test]
    fn a_guess_from_another_state_is_not_used() {
        let mut w = world(1);
        let mut lookahead = Lookahead::default();
        lookahead.prepare(&w);
        w.signals.set_int(HOKUYO_SIGNAL, 0);
        let mut plain = w.clone();
        plain.step();
        assert_eq!(lookahead.step(&mut w), plain.digest());
        assert_eq!((lookahead.hits, lookahead.misses), (0, 1));
        assert!(!lookahead.is_ready());
    }

    /// A guess made before a stop (the world back to the scene's start)
    /// misses, and the next guess is of the new world.
    #[test]
    fn a_guess_from_before_a_reset_is_not_used() {
        let mut w = world(4);
        for _ in 0..5 {
            w.step();
        }
        let mut lookahead = Lookahead::default();
        lookahead.prepare(&w);
        crate::record::WorldCommand::Reset.apply(&mut w).unwrap();
        let mut plain = w.clone();
        plain.step();
        assert_eq!(lookahead.step(&mut w), plain.digest());
        assert_eq!(lookahead.misses, 1);
        while !lookahead.due() {
            plain.step();
            lookahead.step(&mut w);
        }
        lookahead.prepare(&w);
        plain.step();
        assert_eq!(lookahead.step(&mut w), plain.digest());
        assert_eq!(lookahead.hits, 1);
    }

    /// Wrong guesses space the next ones out, up to [`MAX_PAUSE`] steps; a
    /// right one brings guessing back to every step. The steps are those of
    /// a world stepped plainly throughout.
    #[test]
    fn guesses_back_off_while_they_miss() {
        let (mut w, mut plain) = (world(2), world(2));
        let joint = w.handle_of("rollingJoint_fl").unwrap();
        let mut lookahead = Lookahead::default();
        let mut gaps = Vec::new();
        let mut since = 0;
        for step in 0..400 {
            if lookahead.due() {
                gaps.push(since);
                since = 0;
                lookahead.prepare(&w);
            }
            since += 1;
            // A new target at every step: every guess is wrong.
            for x in [&mut w, &mut plain] {
                x.set_joint_target_velocity(joint, (step + 1) as f64 * 0.01)
                    .unwrap();
            }
            plain.step();
            assert_eq!(lookahead.step(&mut w), plain.digest());
        }
        assert_eq!(lookahead.hits, 0);
        assert_eq!(&gaps[..7], &[0, 2, 4, 8, 16, 32, 64], "gaps {gaps:?}");
        assert!(
            gaps[7..].iter().all(|g| *g == MAX_PAUSE + 1),
            "gaps {gaps:?}"
        );
        // Commands held: the next guess is right, and from then on every step is guessed.
        while !lookahead.due() {
            plain.step();
            lookahead.step(&mut w);
        }
        for _ in 0..10 {
            assert!(lookahead.due());
            lookahead.prepare(&w);
            plain.step();
            assert_eq!(lookahead.step(&mut w), plain.digest());
        }
        assert_eq!(lookahead.hits, 10);
    }
}
