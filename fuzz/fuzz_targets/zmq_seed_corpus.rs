//! Writes starting inputs for the `zmq_requests` and `zmtp` targets from
//! the bytes of a real Python client session (zmq/fixtures/README.md):
//! each request body, and the client's whole byte stream.
//! `cargo run --manifest-path fuzz/Cargo.toml --bin zmq_seed_corpus`.

use std::path::Path;

use simx_zmq::zmtp::{split_request, Codec, Event, Role, ZmtpLimits};

fn main() -> std::io::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let log = std::fs::read_to_string(root.join("../zmq/fixtures/session-2.0.4.hexlog"))?;
    let mut stream = Vec::new();
    for line in log.lines() {
        if let Some(hex) = line.strip_prefix("C>S ") {
            stream.extend(
                (0..hex.len())
                    .step_by(2)
                    .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap_or(0)),
            );
        }
    }
    let zmtp = root.join("corpus/zmtp");
    std::fs::create_dir_all(&zmtp)?;
    // The first byte picks the chunk size in the target.
    std::fs::write(
        zmtp.join("python-client-2.0.4"),
        [&[63u8][..], &stream].concat(),
    )?;
    let requests = root.join("corpus/zmq_requests");
    std::fs::create_dir_all(&requests)?;
    let mut codec = Codec::new(Role::Rep, ZmtpLimits::default());
    let mut buf = stream;
    let mut n = 0;
    while let Ok(Some(event)) = codec.decode(&mut buf) {
        if let Event::Message(frames) = event {
            if let Ok((_, body)) = split_request(frames) {
                n += 1;
                std::fs::write(requests.join(format!("request-{n:02}")), body)?;
            }
        }
    }
    println!("wrote {n} requests and one stream");
    Ok(())
}
