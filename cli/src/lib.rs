//! Shared pieces of the simx command-line tools.

/// Parse the value of a flag, with a message that names the flag.
pub fn parse<T: std::str::FromStr>(flag: &str, value: Option<String>) -> anyhow::Result<T> {
    let v = value.ok_or_else(|| anyhow::anyhow!("{flag} needs a value"))?;
    v.parse()
        .map_err(|_| anyhow::anyhow!("{flag}: cannot parse {v:?}"))
}

/// Log to stderr, filtered by `RUST_LOG` (default: warnings only).
pub fn init_tracing() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
}
