//! The view server against raw HTTP clients on port 0: frames arrive, many
//! pages each get at least 10 frames a second, the viewer cap holds, places
//! are given back on disconnect, and shutdown ends open streams.

use std::time::{Duration, Instant};

use simx_view::{FramePacer, RobotView, SceneView, ViewFrame, ViewHub};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::oneshot;

fn hub(max_viewers: usize) -> ViewHub {
    let scene = simx_scenes::builtin("thesis_room").unwrap();
    ViewHub::with_scene_view(SceneView::from(&scene), max_viewers)
}

async fn start(hub: &ViewHub) -> (String, oneshot::Sender<()>, tokio::task::JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let (stop, stopped) = oneshot::channel::<()>();
    let server = tokio::spawn(simx_view::serve(listener, hub.clone(), async {
        let _ = stopped.await;
    }));
    let server = tokio::spawn(async move { server.await.unwrap().unwrap() });
    (addr, stop, server)
}

/// Publishes a frame every millisecond, paced to 30 Hz, until `stop`.
fn publisher(hub: ViewHub, mut stop: oneshot::Receiver<()>) -> tokio::task::JoinHandle<u64> {
    tokio::spawn(async move {
        let mut pacer = FramePacer::new(30.0);
        let mut step = 0u64;
        loop {
            step += 1;
            if hub.has_viewers() && pacer.due(Instant::now()) {
                let robot = RobotView {
                    name: "youBot".into(),
                    x: step as f64 * 1e-4,
                    ..RobotView::default()
                };
                hub.publish(&ViewFrame {
                    step,
                    robots: vec![robot],
                    ..ViewFrame::default()
                });
            }
            tokio::select! {
                _ = &mut stop => return step,
                _ = tokio::time::sleep(Duration::from_millis(1)) => {}
            }
        }
    })
}

async fn request(addr: &str, head: &str) -> TcpStream {
    let mut s = TcpStream::connect(addr).await.unwrap();
    s.write_all(format!("{head}\r\nHost: view\r\n\r\n").as_bytes())
        .await
        .unwrap();
    s
}

/// Reads `/stream` for `window` after the first frame; returns the status line and the frames seen.
async fn read_stream(addr: String, window: Duration) -> (String, usize) {
    let mut s = request(&addr, "GET /stream HTTP/1.1").await;
    let mut all = Vec::new();
    let mut buf = [0u8; 16384];
    let mut first_frame: Option<Instant> = None;
    let give_up = Instant::now() + Duration::from_secs(20);
    while Instant::now() < give_up && first_frame.is_none_or(|t| t.elapsed() < window) {
        let n = match tokio::time::timeout(Duration::from_secs(5), s.read(&mut buf)).await {
            Ok(Ok(n)) if n > 0 => n,
            _ => break,
        };
        all.extend_from_slice(&buf[..n]);
        if first_frame.is_none() && count(&all, b"data:") > 0 {
            first_frame = Some(Instant::now());
        }
    }
    let text = String::from_utf8_lossy(&all).to_string();
    (
        text.lines().next().unwrap_or("").to_string(),
        count(&all, b"data:"),
    )
}

fn count(haystack: &[u8], needle: &[u8]) -> usize {
    haystack
        .windows(needle.len())
        .filter(|w| *w == needle)
        .count()
}

async fn wait_for_viewers(hub: &ViewHub, n: usize) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while hub.viewer_count() != n {
        assert!(
            Instant::now() < deadline,
            "{} viewers, expected {n}",
            hub.viewer_count()
        );
        tokio::task::yield_now().await;
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twenty_pages_each_get_ten_frames_a_second_and_leave_cleanly() {
    let hub = hub(64);
    let (addr, stop_server, server) = start(&hub).await;
    let (stop_pub, pub_stopped) = oneshot::channel();
    let publishing = publisher(hub.clone(), pub_stopped);
    let window = Duration::from_secs(2);
    let readers: Vec<_> = (0..20)
        .map(|_| tokio::spawn(read_stream(addr.clone(), window)))
        .collect();
    for reader in readers {
        let (status, frames) = reader.await.unwrap();
        assert!(status.starts_with("HTTP/1.1 200"), "{status}");
        // ≥ 10 frames per second over the window, and no more than 30 Hz allows.
        assert!(frames >= 20, "{frames} frames in {window:?}");
        assert!(
            frames <= 2 * 31 + 2,
            "{frames} frames in {window:?}: the pacer let more through"
        );
    }
    wait_for_viewers(&hub, 0).await;
    stop_pub.send(()).unwrap();
    publishing.await.unwrap();
    stop_server.send(()).unwrap();
    server.await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_cap_refuses_extra_pages_and_shutdown_ends_open_streams() {
    let hub = hub(2);
    hub.publish(&ViewFrame {
        step: 1,
        ..ViewFrame::default()
    });
    let (addr, stop_server, server) = start(&hub).await;
    let mut open = Vec::new();
    for _ in 0..2 {
        let mut s = request(&addr, "GET /stream HTTP/1.1").await;
        let mut buf = [0u8; 4096];
        let n = s.read(&mut buf).await.unwrap();
        assert!(String::from_utf8_lossy(&buf[..n]).starts_with("HTTP/1.1 200"));
        open.push(s);
    }
    wait_for_viewers(&hub, 2).await;
    let mut third = request(&addr, "GET /stream HTTP/1.1\r\nConnection: close").await;
    let mut reply = String::new();
    tokio::time::timeout(Duration::from_secs(10), third.read_to_string(&mut reply))
        .await
        .unwrap()
        .ok();
    assert!(reply.starts_with("HTTP/1.1 503"), "{reply}");
    stop_server.send(()).unwrap();
    tokio::time::timeout(Duration::from_secs(10), server)
        .await
        .expect("shutdown hangs")
        .unwrap();
    for mut s in open {
        let mut rest = Vec::new();
        tokio::time::timeout(Duration::from_secs(5), s.read_to_end(&mut rest))
            .await
            .unwrap()
            .ok();
    }
    wait_for_viewers(&hub, 0).await;
}

#[tokio::test]
async fn page_scene_frame_map_and_control_routes() {
    let hub = hub(4);
    let (addr, stop_server, server) = start(&hub).await;
    let get = |path: &'static str| {
        let addr = addr.clone();
        async move {
            let mut s = request(&addr, &format!("GET {path} HTTP/1.1\r\nConnection: close")).await;
            let mut reply = Vec::new();
            s.read_to_end(&mut reply).await.unwrap();
            String::from_utf8_lossy(&reply).to_string()
        }
    };
    assert!(get("/").await.contains("<canvas"));
    assert!(get("/view.js").await.contains("EventSource"));
    assert!(get("/scene.json").await.contains("\"thesis_room\""));
    assert!(get("/frame.json").await.starts_with("HTTP/1.1 204"));
    assert!(get("/map/youBot").await.starts_with("HTTP/1.1 404"));
    let map = simx_view::MapPicture {
        cols: 2,
        rows: 1,
        resolution: 0.5,
        cells: vec![simx_view::Cell::Free; 2],
        ..Default::default()
    };
    hub.set_map("youBot#0", &map.encode().unwrap()).unwrap();
    hub.publish(&ViewFrame {
        step: 3,
        ..ViewFrame::default()
    });
    assert!(get("/frame.json").await.contains("\"youBot#0\":1"));
    let reply = get("/map/youBot%230").await;
    assert!(
        reply.starts_with("HTTP/1.1 200") && reply.contains("SXMP"),
        "{reply}"
    );
    let post = |body: &'static str| {
        let addr = addr.clone();
        async move {
            let head = format!("POST /control HTTP/1.1\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}", body.len());
            let mut s = TcpStream::connect(&addr).await.unwrap();
            s.write_all(format!("{head}\r\nHost: view\r\n\r\n{body}").as_bytes())
                .await
                .unwrap();
            let mut reply = String::new();
            s.read_to_string(&mut reply).await.unwrap();
            reply
        }
    };
    assert!(post(r#"{"command":"pause"}"#)
        .await
        .starts_with("HTTP/1.1 404"));
    let mut controls = hub.take_controls().unwrap();
    assert!(post(r#"{"command":"speed","value":2.5}"#)
        .await
        .starts_with("HTTP/1.1 202"));
    assert_eq!(
        controls.recv().await,
        Some(simx_view::ReplayControl::Speed(2.5))
    );
    assert!(post(r#"{"command":"speed","value":-1}"#)
        .await
        .starts_with("HTTP/1.1 422"));
    assert!(post(r#"{"command":"fly"}"#)
        .await
        .starts_with("HTTP/1.1 422"));
    stop_server.send(()).unwrap();
    server.await.unwrap();
}
