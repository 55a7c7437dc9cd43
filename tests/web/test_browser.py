"""The page of ``terrapath serve`` in a real headless Chromium, driven with Playwright.

Debian's ``chromium`` (``.ci/run`` installs it; Playwright's own browser download is not
reachable here) is passed as ``executable_path``. The test opens the page, drags start and
goal, plans, reads the drawn path back from the page's state (``window.__terrapath``) and
checks it is ``tp.plan``'s; then it drives ``seed-field-hidden``, drops an obstacle on the path
ahead and waits (at most 1 s of wall time) for the re-plan that avoids it. Screenshots go to
the test's ``tmp_path``.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import warnings

import numpy as np
import pytest

pytest.importorskip("fastapi", reason="the web extra (pip install 'terrapath[web]') is missing")
pytest.importorskip("uvicorn", reason="the web extra (pip install 'terrapath[web]') is missing")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")


def chromium_path() -> str | None:
    for cand in (shutil.which("chromium"), "/usr/bin/chromium", shutil.which("chromium-browser")):
        if cand and os.path.exists(cand):
            return cand
    return None


CHROMIUM = chromium_path()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no Chromium found (shutil.which('chromium'), /usr/bin/chromium); "
    ".ci/run installs Debian's: apt-get install -y chromium",
)


@pytest.fixture(scope="module")
def server():
    import terrapath as tp
    from terrapath.web.app import ServerThread, create_app

    tp.warm_up("astar", drive=True, replanners="incremental")  # no compile in a timed window
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        srv = ServerThread(create_app(), port=0).start()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def page(server):
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM, headless=True, args=["--no-sandbox", "--disable-gpu"]
        )
        try:
            pg = browser.new_page(viewport={"width": 1280, "height": 860})
            pg.set_default_timeout(15_000)
            pg.goto(server.url + "/")
            pg.wait_for_function("window.__terrapath && window.__terrapath.ready === true")
            yield pg
        finally:
            browser.close()


def drag(page, frm, to):
    a = page.evaluate("([x, y]) => window.__terrapath.toPage(x, y)", list(frm))
    b = page.evaluate("([x, y]) => window.__terrapath.toPage(x, y)", list(to))
    page.mouse.move(*a)
    page.mouse.down()
    page.mouse.move(*b, steps=6)
    page.mouse.up()


def test_drag_plan_and_the_drawn_path_is_tp_plans(page, tmp_path):
    import terrapath as tp
    from terrapath.search.planner import plan_scenario

    assert page.evaluate("window.__terrapath.map.name") == "seed-field"
    drag(page, (10, 10), (14, 8))
    drag(page, (90, 90), (84, 92))
    start = page.evaluate("window.__terrapath.start")
    goal = page.evaluate("window.__terrapath.goal")
    assert np.allclose(start, (14, 8), atol=0.3) and np.allclose(goal, (84, 92), atol=0.3)
    page.click("#plan")
    page.wait_for_function("window.__terrapath.timings.length >= 1")
    drawn = page.evaluate("window.__terrapath.lastPlan")
    scn = dataclasses.replace(tp.load_scenario("seed-field"), start=tuple(start), goal=tuple(goal))
    ref = plan_scenario(scn, "astar")
    assert drawn["status"] == ref.status.value
    assert drawn["cost"] == pytest.approx(ref.cost, rel=1e-9)
    assert np.allclose(np.array(drawn["xy"]), ref.path.xy, atol=1e-3)
    rows = page.locator("#rows tbody tr")
    assert rows.count() == 1 and "astar" in rows.first.inner_text()
    page.screenshot(path=str(tmp_path / "plan.png"))


def test_drive_drop_an_obstacle_and_see_the_replan(page, tmp_path):
    page.select_option("#scenario", "seed-field-hidden")
    page.wait_for_function("window.__terrapath.map.name === 'seed-field-hidden'")
    page.select_option("#speedup", "1")
    page.fill("#size", "1.5")
    page.click("#drive-start")
    page.wait_for_function(
        "(() => { const d = window.__terrapath.drive; return d && d.path && d.t > 1.5; })()",
        timeout=20_000,
    )
    # 7 m ahead of the vehicle on the path it follows
    d = page.evaluate(
        "(() => { const d = window.__terrapath.drive; return {path: d.path, pose: d.pose, n: d.paths.length}; })()"
    )
    xy = np.array(d["path"])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    k = int(np.argmin(np.hypot(*(xy - d["pose"][:2]).T)))
    c = (float(np.interp(s[k] + 7.0, s, xy[:, 0])), float(np.interp(s[k] + 7.0, s, xy[:, 1])))
    at = page.evaluate("([x, y]) => window.__terrapath.toPage(x, y)", list(c))
    t_click = page.evaluate("performance.now()")
    page.mouse.click(*at)
    page.wait_for_function(
        f"window.__terrapath.drive.paths.length > {d['n']} && "
        f"window.__terrapath.drive.paths.at(-1).wall_ms > {t_click}",
        timeout=5_000,
    )
    after = page.evaluate(
        "(() => { const d = window.__terrapath.drive; return {p: d.paths.at(-1), dropped: d.dropped, replans: d.replans}; })()"
    )
    wait_ms = after["p"]["wall_ms"] - t_click
    assert wait_ms < 1000, f"the re-plan was drawn {wait_ms:.0f} ms after the click"
    assert after["dropped"], "the server did not report the dropped obstacle"
    centre = after["dropped"][-1]["center"]
    assert np.allclose(centre, c, atol=0.3)  # a screen pixel is about 0.15 m
    new = np.array(after["p"]["xy"])
    gap = np.hypot(new[:, 0] - centre[0], new[:, 1] - centre[1]).min()
    assert gap > 1.5, f"the new path passes {gap:.2f} m from the centre of the 1.5 m disc"
    assert any(r["reason"] == "blocked" for r in after["replans"])
    page.wait_for_timeout(1500)
    fps = page.evaluate("window.__terrapath.drive.fps")
    assert fps >= 12, f"{fps:.1f} frames per second drawn"  # >= 20 unloaded (bench_web.py)
    assert page.locator("#replans li").count() >= 1
    page.screenshot(path=str(tmp_path / "drive.png"))
    page.click("#drive-stop")
    page.wait_for_function("window.__terrapath.drive.running === false", timeout=10_000)
    assert page.evaluate("window.__terrapath.errors") == []
