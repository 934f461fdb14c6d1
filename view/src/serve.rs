//! [`serve`]: the view's HTTP server (axum).
//!
//! | route | what |
//! |---|---|
//! | `GET /` | the page (embedded; no build step) |
//! | `GET /view.js` | its script |
//! | `GET /scene.json` | the scene ([`crate::SceneView`]) |
//! | `GET /frame.json` | a fresh frame: the request counts as a viewer for up to [`FRAME_WAIT`], so that a publisher that builds frames only for viewers makes one; 204 if none comes and none was ever made |
//! | `GET /stream` | server-sent events, one `data:` line of frame JSON per event; 503 past the viewer cap |
//! | `GET /map/{robot}` | the robot's map picture, the bytes of its map signal |
//! | `POST /control` | a [`crate::ReplayControl`] as JSON, for a replay driver |

use std::convert::Infallible;
use std::future::Future;

use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use futures_util::stream::{self, Stream};
use tokio::sync::watch;

use crate::control::ReplayControl;
use crate::error::ViewError;
use crate::hub::{Published, ViewHub, ViewerSlot};

const PAGE: &str = include_str!("../static/index.html");
const SCRIPT: &str = include_str!("../static/view.js");

#[derive(Clone)]
struct AppState {
    hub: ViewHub,
    stop: watch::Receiver<bool>,
}

/// Serves the view on `listener` until `shutdown` completes; then every
/// stream ends and the server returns once its connections have closed.
pub async fn serve(
    listener: tokio::net::TcpListener,
    hub: ViewHub,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), ViewError> {
    let (stop_tx, stop) = watch::channel(false);
    let app = router(AppState { hub, stop });
    axum::serve(listener, app)
        .with_graceful_shutdown(async move {
            shutdown.await;
            let _ = stop_tx.send(true);
        })
        .await?;
    Ok(())
}

fn router(state: AppState) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/view.js", get(script))
        .route("/scene.json", get(scene))
        .route("/frame.json", get(frame))
        .route("/stream", get(stream_frames))
        .route("/map/{robot}", get(map))
        .route("/control", post(control))
        .with_state(state)
}

fn typed(content_type: &'static str, body: impl IntoResponse) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body,
    )
        .into_response()
}

async fn page() -> Response {
    typed("text/html; charset=utf-8", PAGE)
}

async fn script() -> Response {
    typed("text/javascript; charset=utf-8", SCRIPT)
}

async fn scene(State(s): State<AppState>) -> Response {
    typed("application/json", s.hub.scene_json().to_string())
}

/// Longest `GET /frame.json` waits for a publisher to make a frame for it.
pub const FRAME_WAIT: std::time::Duration = std::time::Duration::from_millis(500);

async fn frame(State(s): State<AppState>) -> Response {
    if let Some(_slot) = s.hub.join() {
        let mut frames = s.hub.subscribe();
        frames.mark_unchanged();
        let _ = tokio::time::timeout(FRAME_WAIT, frames.changed()).await;
    }
    let latest = s.hub.latest();
    if latest.seq == 0 {
        return (StatusCode::NO_CONTENT, "").into_response();
    }
    typed("application/json", latest.json.to_string())
}

async fn map(State(s): State<AppState>, Path(robot): Path<String>) -> Response {
    match s.hub.map_bytes(&robot) {
        Some(bytes) => typed("application/octet-stream", bytes.to_vec()),
        None => (StatusCode::NOT_FOUND, "no map for this robot").into_response(),
    }
}

async fn control(State(s): State<AppState>, Json(command): Json<ReplayControl>) -> Response {
    if !command.is_valid() {
        return (
            StatusCode::UNPROCESSABLE_ENTITY,
            "speed must be finite and > 0",
        )
            .into_response();
    }
    if !s.hub.controls_taken() {
        return (StatusCode::NOT_FOUND, "nothing to control: not a replay").into_response();
    }
    if s.hub.send_control(command) {
        (StatusCode::ACCEPTED, "").into_response()
    } else {
        (
            StatusCode::SERVICE_UNAVAILABLE,
            "the replay is behind on commands",
        )
            .into_response()
    }
}

async fn stream_frames(State(s): State<AppState>) -> Response {
    let Some(slot) = s.hub.join() else {
        return (StatusCode::SERVICE_UNAVAILABLE, "too many viewers").into_response();
    };
    let state = StreamState {
        frames: s.hub.subscribe(),
        stop: s.stop.clone(),
        _slot: slot,
    };
    Sse::new(frame_events(state))
        .keep_alive(KeepAlive::default())
        .into_response()
}

struct StreamState {
    frames: watch::Receiver<Published>,
    stop: watch::Receiver<bool>,
    _slot: ViewerSlot,
}

/// The latest frame whenever there is a new one (the current one first, if
/// any); ends when the hub is gone or the server stops.
fn frame_events(mut state: StreamState) -> impl Stream<Item = Result<Event, Infallible>> {
    if state.frames.borrow().seq > 0 {
        state.frames.mark_changed();
    }
    stream::unfold(state, |mut st| async move {
        tokio::select! {
            changed = st.frames.changed() => changed.ok()?,
            _ = st.stop.wait_for(|stopped| *stopped) => return None,
        }
        let latest = st.frames.borrow_and_update().clone();
        let event = Event::default()
            .id(latest.seq.to_string())
            .data(&*latest.json);
        Some((Ok(event), st))
    })
}
