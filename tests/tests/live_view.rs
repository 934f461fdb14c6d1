//! The live view wired into the server: an exploration streamed to a page
//! (and logged as MCAP) ends with the same digests as one without; map
//! signals reach the page and stay out of the world.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use simx_client::OpMode;
use simx_explorer::explore::{explore, ExploreConfig};
use simx_server::record::ReplayOutcome;
use simx_tests::{connect, spawn_with};
use simx_view::{map_signal_name, Cell, MapPicture};

/// `GET path` on the view: status code and body.
fn get(view: SocketAddr, path: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(view).expect("view connects");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: view\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut all = Vec::new();
    s.read_to_end(&mut all).unwrap();
    let end = all
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a head")
        + 4;
    let status = String::from_utf8_lossy(&all[9..12])
        .parse()
        .expect("a status");
    (status, all[end..].to_vec())
}

/// A page reading `/stream` until `stop`; the number of frames it got.
fn page(view: SocketAddr, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<usize> {
    std::thread::spawn(move || {
        let mut s = TcpStream::connect(view).expect("view connects");
        s.write_all(b"GET /stream HTTP/1.1\r\nHost: view\r\n\r\n")
            .unwrap();
        s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
        let (mut buf, mut seen) = ([0u8; 16384], Vec::new());
        while !stop.load(Ordering::Acquire) {
            if let Ok(n) = s.read(&mut buf) {
                if n == 0 {
                    break;
                }
                seen.extend_from_slice(&buf[..n]);
            }
        }
        seen.windows(5).filter(|w| w == b"data:").count()
    })
}

fn explore_briefly(view: bool, mcap: Option<std::path::PathBuf>) -> (u64, u64, u64, usize, bool) {
    let server = spawn_with("thesis_room", |c| {
        c.view_bind = view.then(|| ([127, 0, 0, 1], 0).into());
        c.sim.mcap = mcap;
    });
    let stop = Arc::new(AtomicBool::new(false));
    let reader = server.view_addr().map(|v| page(v, stop.clone()));
    let mut simx = connect(&server, "explore");
    let mut cfg = ExploreConfig::thesis("youBot", 1);
    cfg.max_sim_time = 60.0;
    cfg.publish_map = view;
    let out = explore(&mut simx, &cfg).expect("exploration runs");
    let map_served = server
        .view_addr()
        .is_some_and(|v| get(v, "/map/youBot").1.starts_with(b"SXMP"));
    stop.store(true, Ordering::Release);
    let frames = reader.map_or(0, |r| r.join().unwrap());
    simx.finish();
    server.stop().unwrap();
    (
        out.world_digest,
        out.map.digest(),
        out.steps,
        frames,
        map_served,
    )
}

#[test]
fn an_exploration_streamed_and_logged_has_the_digests_of_one_without() {
    let dir = std::env::temp_dir().join(format!("simx-live-view-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("run.mcap");
    let (world, map, steps, _, _) = explore_briefly(false, None);
    let (world_v, map_v, steps_v, frames, map_served) = explore_briefly(true, Some(mcap.clone()));
    assert_eq!((world, map, steps), (world_v, map_v, steps_v));
    assert_eq!(steps, 1200, "60 s of 50 ms steps");
    assert!(frames >= 1, "the page got no frame");
    assert!(map_served, "the explorer's map did not reach the view");
    let bytes = std::fs::read(&mcap).unwrap();
    assert!(bytes.starts_with(b"\x89MCAP0\r\n"), "not an MCAP file");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn picture() -> MapPicture {
    MapPicture {
        cols: 2,
        rows: 1,
        resolution: 0.1,
        cells: vec![Cell::Free, Cell::Occupied],
        target: Some([1.0, 2.0]),
        ..MapPicture::default()
    }
}

#[test]
fn map_signals_reach_the_page_and_stay_out_of_the_world() {
    let server = spawn_with("thesis_room", |c| {
        c.view_bind = Some(([127, 0, 0, 1], 0).into());
    });
    let view = server.view_addr().unwrap();
    let mut simx = connect(&server, "mapper");
    let (_, _, before) = simx.get_digest(OpMode::OneshotWait);
    let name = map_signal_name("youBot");
    let bytes = picture().encode().unwrap();
    assert!(simx
        .set_string_signal(&name, &bytes, OpMode::OneshotWait)
        .is_ok());
    assert_eq!(get(view, "/map/youBot"), (200, bytes.clone()));
    let (_, _, after) = simx.get_digest(OpMode::OneshotWait);
    assert_eq!(before, after, "a map signal changed the world's digest");
    assert!(!simx.get_string_signal(&name, OpMode::OneshotWait).0.is_ok());
    // Not a picture, or not a robot of the scene: refused, and the page keeps the last good one.
    assert!(!simx
        .set_string_signal(&name, b"junk", OpMode::OneshotWait)
        .is_ok());
    let stranger = map_signal_name("nobody");
    assert!(!simx
        .set_string_signal(&stranger, &bytes, OpMode::OneshotWait)
        .is_ok());
    assert_eq!(get(view, "/map/youBot").0, 200);
    assert!(simx.clear_string_signal(&name, OpMode::OneshotWait).is_ok());
    assert_eq!(get(view, "/map/youBot").0, 404);
    // Every other signal is the world's, as before.
    assert!(simx
        .set_string_signal("plain", b"x", OpMode::OneshotWait)
        .is_ok());
    assert_ne!(simx.get_digest(OpMode::OneshotWait).2, after);
    simx.finish();
    server.stop().unwrap();
}

/// `POST /control` with `body`: the status code.
fn post(view: SocketAddr, body: &str) -> u16 {
    let mut s = TcpStream::connect(view).expect("view connects");
    write!(
        s,
        "POST /control HTTP/1.1\r\nHost: view\r\nConnection: close\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut all = String::new();
    s.read_to_string(&mut all).unwrap();
    all[9..12].parse().expect("a status")
}

/// The latest frame, polled until `ready` holds (for at most 10 s).
fn frame_when(view: SocketAddr, ready: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    let give_up = std::time::Instant::now() + Duration::from_secs(10);
    loop {
        let (status, body) = get(view, "/frame.json");
        if status == 200 {
            let frame: serde_json::Value = serde_json::from_slice(&body).unwrap();
            if ready(&frame) || std::time::Instant::now() > give_up {
                return frame;
            }
        }
        assert!(std::time::Instant::now() < give_up, "no frame");
    }
}

/// A record of `steps` lockstep steps with the Hokuyo on.
fn record(path: &std::path::Path, steps: u64) {
    let server = spawn_with("thesis_room", |c| c.sim.record = Some(path.to_path_buf()));
    let mut simx = connect(&server, "recorder");
    assert!(simx.synchronous(true).is_ok());
    assert!(simx
        .set_integer_signal("handle_xy_sensor", 2, OpMode::OneshotWait)
        .is_ok());
    assert!(simx.start_simulation(OpMode::OneshotWait).is_ok());
    for _ in 0..steps {
        assert!(simx.synchronous_trigger().is_ok());
    }
    simx.finish();
    server.stop().unwrap();
}

type Replaying = (
    tokio::runtime::Runtime,
    SocketAddr,
    tokio::sync::oneshot::Sender<()>,
    std::sync::mpsc::Receiver<ReplayOutcome>,
    tokio::task::JoinHandle<simx_server::Result<Option<ReplayOutcome>>>,
);

/// The record at `path` replaying on a page: the runtime, the view's
/// address, a stop, where the outcome is reported, and the replay's task.
fn start_replay(path: std::path::PathBuf) -> Replaying {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    let scene = simx_server::record::Replayer::open(&path)
        .unwrap()
        .world()
        .scene()
        .clone();
    let hub = simx_view::ViewHub::new(&scene);
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let view = listener.local_addr().unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    rt.spawn(simx_view::serve(
        listener,
        hub.clone(),
        std::future::pending(),
    ));
    let replay = rt.spawn(async move {
        let report = move |o: &ReplayOutcome| done_tx.send(o.clone()).unwrap();
        let stop = async {
            let _ = stop_rx.await;
        };
        simx_server::view::replay_in_view(&path, hub, None, 1.0, report, stop).await
    });
    (rt, view, stop_tx, done_rx, replay)
}

#[test]
fn a_record_plays_on_the_page_with_pause_step_and_speed() {
    let dir = std::env::temp_dir().join(format!("simx-view-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.rec");
    record(&path, 200);
    let (rt, view, stop_tx, done_rx, replay) = start_replay(path);
    // Its first frame: the replay has taken the controls.
    frame_when(view, |_| true);
    assert_eq!(post(view, r#"{"command":"pause"}"#), 202);
    let paused = frame_when(view, |f| f["replay"]["paused"] == true);
    let at = paused["step"].as_u64().unwrap();
    assert!(at < 200, "paused at {at}");
    assert_eq!(post(view, r#"{"command":"step"}"#), 202);
    let stepped = frame_when(view, |f| f["step"].as_u64() != Some(at));
    assert_eq!(stepped["step"].as_u64(), Some(at + 1));
    assert!(stepped["robots"][0]["scan"]["hits"]
        .as_array()
        .is_some_and(|h| !h.is_empty()));
    assert_eq!(post(view, r#"{"command":"speed","value":1000}"#), 202);
    assert_eq!(post(view, r#"{"command":"resume"}"#), 202);
    let outcome = done_rx
        .recv_timeout(Duration::from_secs(20))
        .expect("the replay ends");
    assert_eq!(outcome, ReplayOutcome::Ok { steps: 200 });
    let last = frame_when(view, |f| f["step"].as_u64() == Some(200));
    assert_eq!(last["pacing"], "replay ended");
    stop_tx.send(()).unwrap();
    let result = rt.block_on(replay).unwrap().unwrap();
    assert_eq!(result, Some(ReplayOutcome::Ok { steps: 200 }));
    std::fs::remove_dir_all(&dir).unwrap();
}
