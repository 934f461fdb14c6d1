//! `simx-scene`: print a scene's TOML text, to edit it or to see what a
//! generated scene is made of.

use clap::{Parser, Subcommand};
use simx_scenes::generate::{self, Family, FAMILIES};

/// Print simx scenes as TOML files.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print generated scene SEED of FAMILY (office, maze, cluttered,
    /// spiral): `simx-scene gen office 7 > my.toml`.
    Gen {
        /// office, maze, cluttered or spiral.
        #[arg(value_parser = parse_family)]
        family: Family,
        /// Any 64-bit number.
        seed: u64,
    },
    /// Print the TOML text of a shipped scene, a `gen:FAMILY:SEED` or a file.
    Show {
        /// The scene's name or path.
        scene: String,
    },
    /// List the shipped scenes and the generated families.
    List,
}

fn parse_family(s: &str) -> Result<Family, String> {
    s.parse()
        .map_err(|e: simx_scenes::SceneError| e.to_string())
}

fn main() {
    let cli = Cli::parse();
    match cli.command {
        Command::Gen { family, seed } => print!("{}", generate::scene_text(family, seed)),
        Command::Show { scene } => match simx_scenes::load(&scene) {
            Ok(s) => print!("{}", s.source),
            Err(e) => {
                eprintln!("simx-scene: {e}");
                std::process::exit(2);
            }
        },
        Command::List => {
            for (name, _) in simx_scenes::BUILTIN_SCENES {
                println!("{name}");
            }
            for f in FAMILIES {
                println!("gen:{f}:SEED");
            }
        }
    }
}
