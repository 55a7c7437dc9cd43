"""``terrapath serve`` in a headless Chromium: plan-to-drawn latency and the drive's frame rate.

Workloads (the server in a thread on a free loopback port, the page driven with Playwright and
Debian's ``chromium``, as ``tests/web/test_browser.py``):

* plan-to-drawn on ``seed-field`` (astar, the scenario's start and goal): the page's Plan call,
  from the request to the first animation frame after the path is drawn, ``--runs`` times
  (default 20); the median of that time beyond the planner's own (``PlanResult.elapsed_s``).
  Goal: < 100 ms. The page sends the request of ``POST /api/plan`` over its kept-open
  WebSocket (``/ws/api``). The split: server (request parsing, ``plan_scenario`` around the
  search, the GeoJSON), transfer and JSON parsing, drawing; for scale, a bare GET and the same
  plan by ``fetch``.
* the live drive of ``seed-field-hidden`` at speed-up 1 for ``--drive-s`` wall seconds: frames
  the page received and frames it drew per wall second. Goal: >= 20 frames per second.

Kernels are warmed before anything is timed. ``--screenshot PNG`` saves the page during the
drive (palette PNG, the README's ``docs/img/serve.png``).

Usage::

    python benchmarks/bench_web.py [--runs 20] [--drive-s 8] [--screenshot docs/img/serve.png]
"""

from __future__ import annotations

import argparse
import io
import platform
import shutil
import statistics
import time
import warnings

#: Drop a 1.5 m disc on the followed path, ``ahead`` metres past the vehicle (page script).
DROP_AHEAD = """(ahead) => {
  const d = window.__terrapath.drive, p = d.path, [x, y] = d.pose;
  let k = 0, best = Infinity;
  p.forEach(([px, py], i) => { const e = Math.hypot(px - x, py - y); if (e < best) { best = e; k = i; } });
  let s = 0;
  for (let i = k + 1; i < p.length; i++) {
    s += Math.hypot(p[i][0] - p[i - 1][0], p[i][1] - p[i - 1][1]);
    if (s >= ahead) { window.__terrapath.send({type: "drop", shape: "circle", x: p[i][0], y: p[i][1], size: 1.5}); return true; }
  }
  return false;
}"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--drive-s", type=float, default=8.0)
    ap.add_argument("--screenshot", metavar="PNG")
    args = ap.parse_args()

    from playwright.sync_api import sync_playwright

    import terrapath as tp
    from terrapath.web.app import ServerThread, create_app

    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    tp.warm_up("astar", drive=True, replanners="incremental")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        srv = ServerThread(create_app(), port=0).start()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=chromium, headless=True, args=["--no-sandbox", "--disable-gpu"]
            )
            page = browser.new_page(viewport={"width": 1280, "height": 780})
            page.goto(srv.url + "/")
            page.wait_for_function("window.__terrapath && window.__terrapath.ready === true")
            page.evaluate("window.__terrapath.plan()")  # the first plan of the server process
            timings = [page.evaluate("window.__terrapath.plan()") for _ in range(args.runs)]
            med = {k: statistics.median(t[k] for t in timings) for k in timings[0] if k != "method"}
            floor = page.evaluate(
                """async (n) => { const out = [];
                  for (let i = 0; i < n; i++) { const t = performance.now();
                    await (await fetch('/api/scenarios')).json(); out.push(performance.now() - t); }
                  out.sort((a, b) => a - b); return out[Math.floor(n / 2)]; }""",
                args.runs,
            )
            http_ms = page.evaluate(
                """async (n) => { const out = [], body = JSON.stringify({scenario: 'seed-field'});
                  for (let i = 0; i < n; i++) { const t = performance.now();
                    await (await fetch('/api/plan', {method: 'POST', body,
                      headers: {'content-type': 'application/json'}})).json();
                    out.push(performance.now() - t); }
                  out.sort((a, b) => a - b); return out[Math.floor(n / 2)]; }""",
                args.runs,
            )
            print(
                f"# terrapath serve, {platform.processor() or platform.machine()}, Chromium "
                f"{browser.version}, Python {platform.python_version()}"
            )
            print(f"\nplan-to-drawn on seed-field (astar), median of {args.runs}:\n")
            print("| measure | ms |\n|---|---|")
            rows = [
                ("planner's own time (PlanResult.elapsed_s)", med["planner_ms"]),
                ("server, beyond the planner", med["server_ms"] - med["planner_ms"]),
                (
                    "transfer (WebSocket /ws/api) and JSON parsing",
                    med["data_ms"] - med["server_ms"],
                ),
                ("drawing, to the next animation frame", med["total_ms"] - med["data_ms"]),
                ("**click to drawn, beyond the planner** (goal < 100)", med["beyond_planner_ms"]),
                ("click to drawn, in all", med["total_ms"]),
                ("for scale: a bare GET /api/scenarios from the page", floor),
                ("for scale: POST /api/plan by fetch, to the parsed JSON", http_ms),
            ]
            for name, v in rows:
                print(f"| {name} | {v:.1f} |")

            page.select_option("#scenario", "seed-field-hidden")
            page.wait_for_function("window.__terrapath.map.name === 'seed-field-hidden'")
            page.select_option("#speedup", "1")
            page.click("#drive-start")
            page.wait_for_function(
                "(() => { const d = window.__terrapath.drive; return d && d.frames > 0; })()",
                timeout=30_000,
            )
            f0 = page.evaluate(
                "[window.__terrapath.drive.frames, window.__terrapath.drive.drawn, performance.now(), window.__terrapath.drive.t]"
            )
            shot_at = time.perf_counter() + min(5.0, args.drive_s / 2)
            drop_at = shot_at - 2.0
            shot = None
            t_end = time.perf_counter() + args.drive_s
            while time.perf_counter() < t_end:
                if args.screenshot and drop_at is not None and time.perf_counter() >= drop_at:
                    page.evaluate(DROP_AHEAD, 7.0)  # for the picture: a re-plan drawn
                    drop_at = None
                if args.screenshot and shot is None and time.perf_counter() >= shot_at:
                    shot = page.screenshot()
                time.sleep(0.1)
            f1 = page.evaluate(
                "[window.__terrapath.drive.frames, window.__terrapath.drive.drawn, performance.now(), window.__terrapath.drive.t]"
            )
            wall = (f1[2] - f0[2]) / 1e3
            print(f"\nlive drive of seed-field-hidden at speed-up 1, {wall:.1f} s of wall time:\n")
            print("| measure | per wall second |\n|---|---|")
            print(f"| frames received (simulator steps) | {(f1[0] - f0[0]) / wall:.1f} |")
            print(f"| **frames drawn** (goal >= 20) | {(f1[1] - f0[1]) / wall:.1f} |")
            print(f"| simulated seconds | {(f1[3] - f0[3]) / wall:.2f} |")
            page.click("#drive-stop")
            browser.close()
    finally:
        srv.stop()
    if args.screenshot and shot is not None:
        from PIL import Image

        img = Image.open(io.BytesIO(shot)).convert("RGB")
        img = img.quantize(colors=160, method=Image.Quantize.MEDIANCUT)
        img.save(args.screenshot, optimize=True)
        print(f"\nwrote {args.screenshot}")


if __name__ == "__main__":
    main()
