//! Pages streaming the live view during a bench (`simx-bench lockstep
//! --view-pages N`): raw HTTP clients of `/stream`, each on its own thread,
//! counting the frames they receive.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Barrier};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context;

/// Open streams; [`Pages::close`] ends them and reports.
pub struct Pages {
    stop: Arc<AtomicBool>,
    readers: Vec<JoinHandle<anyhow::Result<u64>>>,
    opened: Instant,
}

/// What the pages saw.
pub struct PagesSeen {
    /// Frames per second of the slowest page, over the time the pages were open.
    pub slowest_fps: f64,
    /// Frames per second, averaged over the pages.
    pub mean_fps: f64,
}

impl Pages {
    /// `n` pages on the view at `addr`, returned once each has its first frame.
    pub fn open(addr: SocketAddr, n: usize) -> anyhow::Result<Pages> {
        let stop = Arc::new(AtomicBool::new(false));
        let ready = Arc::new(Barrier::new(n + 1));
        let readers = (0..n)
            .map(|_| {
                let (stop, ready) = (stop.clone(), ready.clone());
                std::thread::spawn(move || read_frames(addr, &stop, &ready))
            })
            .collect();
        ready.wait();
        Ok(Pages {
            stop,
            readers,
            opened: Instant::now(),
        })
    }

    /// Close every page; their frame rates since they were all open.
    pub fn close(self) -> anyhow::Result<PagesSeen> {
        let seconds = self.opened.elapsed().as_secs_f64();
        self.stop.store(true, Ordering::Release);
        let mut frames = Vec::new();
        for r in self.readers {
            frames.push(r.join().map_err(|_| anyhow::anyhow!("a page panicked"))??);
        }
        let fps: Vec<f64> = frames.iter().map(|&f| f as f64 / seconds).collect();
        Ok(PagesSeen {
            slowest_fps: fps.iter().copied().fold(f64::INFINITY, f64::min),
            mean_fps: fps.iter().sum::<f64>() / fps.len().max(1) as f64,
        })
    }
}

/// One page: frames (`data:` lines) counted after the first, until `stop`.
fn read_frames(addr: SocketAddr, stop: &AtomicBool, ready: &Barrier) -> anyhow::Result<u64> {
    let mut ready = Some(ready);
    let outcome = (|| {
        let mut s = TcpStream::connect(addr).context("connecting to the view")?;
        s.write_all(b"GET /stream HTTP/1.1\r\nHost: view\r\n\r\n")?;
        s.set_read_timeout(Some(Duration::from_millis(100)))?;
        let (mut buf, mut frames, mut tail) = ([0u8; 16384], 0u64, Vec::new());
        while !stop.load(Ordering::Acquire) {
            let n = match s.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    continue
                }
                Err(e) => return Err(e.into()),
            };
            // Count `data:` across reads: keep the last 4 bytes for the next one.
            tail.extend_from_slice(&buf[..n]);
            let seen = tail.windows(5).filter(|w| w == b"data:").count() as u64;
            tail.drain(..tail.len().saturating_sub(4));
            if seen > 0 {
                if let Some(r) = ready.take() {
                    r.wait();
                    continue;
                }
            }
            frames += seen;
        }
        Ok(frames)
    })();
    if let Some(r) = ready.take() {
        r.wait();
    }
    outcome
}
