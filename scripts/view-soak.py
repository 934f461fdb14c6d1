#!/usr/bin/env python3
"""Many pages on one live view, connecting and disconnecting, for a while.

Usage: view-soak.py HOST:PORT SERVER_PID SECONDS [PAGES]

PAGES (default 20) threads each open /stream, read it for 1 to 4 s, close
it and open it again, until SECONDS have passed; every 10 s the server's
resident memory (VmRSS of /proc/SERVER_PID/status) is sampled. Prints each
sample, then the slowest page's frame rate over its sessions, the number
of connections and the memory at the start, the end and its peak. Exit 1
if a page stayed under 10 frames/s or the memory at the end exceeds the
first sample after warm-up by more than 10 %. Only the standard library.
"""
import socket
import sys
import threading
import time


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def session(host, port, seconds):
    """One page: frames seen per second after the first frame."""
    s = socket.create_connection((host, port), timeout=5)
    s.sendall(b"GET /stream HTTP/1.1\r\nHost: view\r\n\r\n")
    s.settimeout(0.5)
    tail, frames, first, end = b"", 0, None, time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            data = s.recv(65536)
        except socket.timeout:
            continue
        if not data:
            break
        tail += data
        seen = tail.count(b"data:")
        tail = tail[-4:]
        if seen and first is None:
            first, seen = time.monotonic(), seen - 1
        frames += seen
    s.close()
    span = time.monotonic() - first if first else 0
    return frames / span if span > 0.5 else None


def page(host, port, until, k, rates, counts):
    i = 0
    while time.monotonic() < until:
        rate = session(host, port, 1 + (k * 7 + i * 3) % 4)
        if rate is not None:
            rates.append(rate)
        counts[k] += 1
        i += 1


def main():
    addr, pid, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    pages = int(sys.argv[4]) if len(sys.argv) > 4 else 20
    host, port = addr.rsplit(":", 1)
    until = time.monotonic() + seconds
    rates, counts = [], [0] * pages
    threads = [threading.Thread(target=page, args=(host, int(port), until, k, rates, counts)) for k in range(pages)]
    for t in threads:
        t.start()
    samples, started = [], time.monotonic()
    while time.monotonic() < until:
        time.sleep(min(10, max(0.1, until - time.monotonic())))
        samples.append(rss_kib(pid))
        print(f"t={time.monotonic() - started:6.0f} s  rss={samples[-1]} KiB  connections={sum(counts)}", flush=True)
    for t in threads:
        t.join()
    warm = samples[min(2, len(samples) - 1)]
    slowest = min(rates) if rates else 0
    print(f"view-soak: {pages} pages, {sum(counts)} connections in {seconds:.0f} s; slowest session {slowest:.1f} frames/s, "
          f"mean {sum(rates) / max(1, len(rates)):.1f}; rss {samples[0]} KiB at 10 s, {warm} after warm-up, "
          f"{samples[-1]} at the end, peak {max(samples)}")
    ok = slowest >= 10 and samples[-1] <= warm * 1.10
    print("view-soak:", "ok" if ok else "FAIL")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
