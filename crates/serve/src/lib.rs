//! `peristalsis serve`: a local web explorer over the `peristalsis` library. It owns the HTTP
//! server (axum on tokio), the JSON API (`POST /api/run`, [`api`]), the interactive caps and
//! request limits ([`Limits`]) and the page, whose assets (HTML, JS, CSS; no network loads) are
//! embedded in the binary ([`assets`]). Every computation goes through the library's scenario
//! parser and `Scenario::compute`, so a scenario answers exactly what `peristalsis run` prints.

pub mod api;
pub mod assets;

use anyhow::{Context, Result};
use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::Semaphore;

/// Largest request body, in bytes (1 MiB: a simulate scenario with 10⁴ per-segment amplitudes
/// and phases fits); larger bodies are answered 413.
pub const MAX_BODY_BYTES: usize = 1024 * 1024;
/// Default time limit of one request (waiting for a slot and computing), in seconds.
pub const DEFAULT_TIMEOUT_SECS: u64 = 30;

/// The interactive caps, the time limit and the bound on concurrent computations.
#[derive(Debug, Clone)]
pub struct Limits {
    /// Time limit of a request: queueing for a computation slot plus the computation.
    pub timeout: Duration,
    /// Computations running at once (each on the blocking pool); further requests wait.
    pub max_concurrent: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(DEFAULT_TIMEOUT_SECS),
            max_concurrent: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
                .min(4),
        }
    }
}

/// Shared state of the handlers.
#[derive(Clone)]
pub struct AppState {
    pub limits: Limits,
    pub slots: Arc<Semaphore>,
}

/// The application: the page, its assets and the API.
pub fn router(limits: Limits) -> Router {
    let state = AppState {
        slots: Arc::new(Semaphore::new(limits.max_concurrent.max(1))),
        limits,
    };
    Router::new()
        .route("/", get(assets::index))
        .route("/assets/{name}", get(assets::asset))
        .route("/api/run", post(api::run))
        .route("/api/caps", get(api::caps))
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .with_state(state)
}

/// Serves `router(limits)` on `listener` until `shutdown` resolves (then finishes the requests
/// in flight and returns).
pub async fn serve_on(
    listener: tokio::net::TcpListener,
    limits: Limits,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<()> {
    // single-threaded dense linear algebra, as the command line: the same bytes as `run`
    faer::set_global_parallelism(faer::Par::Seq);
    axum::serve(listener, router(limits))
        .with_graceful_shutdown(shutdown)
        .await
        .context("the server failed")
}

/// `peristalsis serve`: the options of the subcommand.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// Address to bind (loopback by default: the explorer is for this machine; give 0.0.0.0
    /// to let others reach it)
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Port to listen on (0: any free port)
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Open the page in the default browser (xdg-open / open / start)
    #[arg(long)]
    pub open: bool,
    /// Time limit of one request in seconds (waiting for a slot plus computing); past it the
    /// request is answered 503
    #[arg(long, default_value_t = DEFAULT_TIMEOUT_SECS)]
    pub timeout: u64,
    /// Computations running at once [default: the number of CPUs, at most 4]
    #[arg(long)]
    pub max_concurrent: Option<usize>,
}

/// Runs the server of `args` until Ctrl-C; `announce` receives the URL once it listens.
pub fn run(args: &ServeArgs, announce: impl FnOnce(&str)) -> Result<()> {
    let mut limits = Limits {
        timeout: Duration::from_secs(args.timeout.max(1)),
        ..Limits::default()
    };
    if let Some(n) = args.max_concurrent {
        anyhow::ensure!(n >= 1, "--max-concurrent must be at least 1, got {n}");
        limits.max_concurrent = n;
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .worker_threads(2)
        .max_blocking_threads(limits.max_concurrent.max(1) + 2)
        .build()
        .context("cannot start the async runtime")?;
    rt.block_on(async {
        let listener = tokio::net::TcpListener::bind((args.host.as_str(), args.port))
            .await
            .with_context(|| format!("cannot listen on {}:{}", args.host, args.port))?;
        let addr: SocketAddr = listener.local_addr()?;
        let url = format!("http://{addr}/");
        announce(&url);
        if args.open {
            open_browser(&url);
        }
        let ctrl_c = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        serve_on(listener, limits, ctrl_c).await
    })
}

/// Best effort: asks the desktop to open `url` (a failure is not an error; the URL is printed).
fn open_browser(url: &str) {
    let cmd = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(windows) {
        "explorer"
    } else {
        "xdg-open"
    };
    let _ = std::process::Command::new(cmd)
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
}
