//! How the simx binaries log: one subscriber on stderr, filtered by
//! `RUST_LOG`. The libraries only emit `tracing` events; each binary
//! (`simx-server`, `simx-explore`, `simx-bench`) installs this once.

/// Log to stderr, filtered by `RUST_LOG`, else by `default_filter` (an
/// `EnvFilter` directive such as `"warn"` or `"info"`).
///
/// # Panics
/// If a global subscriber is already installed.
pub fn log_to_stderr(default_filter: &str) {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| default_filter.into()),
        )
        .with_writer(std::io::stderr)
        .init();
}
