"""The web viewer in a real browser (issue 14): Debian's Chromium, headless, loads a recorded
episode from ``kejia view``'s server, the scrubber is moved with the mouse, and the page's tree,
conflict marker and plan table are asserted; the live view follows a running ``kejia run --view``;
the exported file works offline."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kejia_bt.episode.record import load_episode
from kejia_bt.viewer.server import ViewerServer, export_html

from .conftest import ROOT, SCENARIO3, TREE

STATUS_OF = """(path) => { const n = [...document.querySelectorAll('.node')].find((e) => e.dataset.path === path);
                          return n ? n.dataset.status : null; }"""


def status(page, path: str) -> str | None:
    return page.evaluate(f"({STATUS_OF})({json.dumps(path)})")


def scrub_to(page, tick: int) -> int:
    """Drag the scrubber's thumb to ``tick`` with the mouse; returns the tick the page shows."""
    box = page.evaluate("""(() => { const r = document.getElementById('scrubber').getBoundingClientRect();
        const s = document.getElementById('scrubber');
        return [r.left, r.top + r.height / 2, r.width, Number(s.value), Number(s.max)]; })()""")
    left, y, width, value, top = box
    thumb = 8  # the thumb's half width: the track runs from left + thumb to left + width - thumb
    at = lambda v: left + thumb + (width - 2 * thumb) * v / top  # noqa: E731
    page.drag(at(value), y, at(tick))
    return int(page.evaluate("Number(document.body.dataset.tick)"))


@pytest.fixture
def served(scenario3_episode):
    server = ViewerServer(port=0, episode=load_episode(scenario3_episode), title="test")
    server.start()
    yield server
    server.stop()


def test_the_page_shows_the_tree_the_conflict_and_the_plans(browser, served, scenario3_episode):
    episode = load_episode(scenario3_episode)
    conflict = episode.of("ConflictDetected")[0]["tick"]
    last = episode.of("Tick")[-1]["tick"]
    page = browser.open(served.url)
    page.wait("document.body.dataset.ready === '1'")
    assert page.evaluate("Number(document.body.dataset.tick)") == last  # it opens at the end
    assert status(page, "within five minutes") == "SUCCESS"

    # the timeline's conflict marker sits at the conflict's tick; clicking it goes there
    markers = page.evaluate("[...document.querySelectorAll('#markers .marker.conflict')].map((m) => Number(m.dataset.tick))")
    assert markers == [conflict]

    # one tick before the conflict: plan 1 runs, put_in is about to start, no conflict yet
    assert scrub_to(page, conflict - 1) == conflict - 1
    assert page.evaluate("document.getElementById('conflict').textContent") == ""
    rows = page.evaluate("[...document.querySelectorAll('#plan tbody tr')].map((r) => [r.dataset.action, r.dataset.status])")
    assert len(rows) == 9 and rows[5][0] == "put_in(cup,oven)"
    assert [s for _, s in rows[:5]] == ["SUCCESS"] * 5 and rows[5][1] == "RUNNING"
    plan1 = "within five minutes/heat the popcorn/heat the popcorn (9 steps)"
    assert status(page, plan1 + "/06 put_in(cup,oven)") == "RUNNING"

    # the conflict's tick: the guard failed, its subtree is replaced, a new one grafted
    assert scrub_to(page, conflict) == conflict
    text = page.evaluate("document.getElementById('conflict').textContent")
    assert "expected door_open(oven)" in text and "observed door_close(oven)" in text
    assert status(page, plan1 + "/06 put_in(cup,oven)") == "FAILURE"
    # (the placeholder before the first plan was replaced at tick 0)
    assert page.evaluate("[...document.querySelectorAll('details.replaced')].map((d) => d.dataset.replacedAt)") == [
        "0", str(conflict)]
    assert page.evaluate("document.querySelector('.subtree.fresh').dataset.graftedAt") == str(conflict)
    title = page.evaluate("document.getElementById('plantitle').textContent")
    assert title.startswith("Plan 2 of heat the popcorn (replan") and "7 steps" in title
    rows = page.evaluate("[...document.querySelectorAll('#plan tbody tr')].map((r) => r.dataset.action)")
    assert rows[:2] == ["place(cup,counter)", "open(oven)"]

    # the end: every step of plan 2 succeeded and its observed effects are as predicted
    page.click(*page.evaluate("""(() => { const r = document.getElementById('scrubber').getBoundingClientRect();
                                        return [r.right - 2, r.top + r.height / 2]; })()"""))
    assert int(page.evaluate("Number(document.body.dataset.tick)")) == last
    statuses = page.evaluate("[...document.querySelectorAll('#plan tbody tr')].map((r) => r.dataset.status)")
    assert statuses == ["SUCCESS"] * 7
    assert page.evaluate("document.querySelectorAll('#plan .fl.bad').length") == 0
    assert page.evaluate("document.querySelectorAll('#plan .fl.ok').length") > 7
    assert status(page, "within five minutes/heat the popcorn/heat the popcorn (7 steps)/goal cooked(corn)") == "SUCCESS"


def test_belief_and_percept_differences_are_highlighted(browser, served):
    page = browser.open(served.url)
    page.wait("document.body.dataset.ready === '1'")
    # a percept the belief does not hold, injected as a tick: both columns mark the difference
    page.evaluate("""(() => { const m = window.kejia.model; const t = m.ticks[m.ticks.length - 1] + 1;
        window.kejia.ingest({event: 'Tick', tick: t, time: t * 0.05, nodes: {},
                             percepts: [[1, ['door_open(oven)'], ['door_close(oven)']]]});
        window.kejia.refresh(); })()""")
    diffs = page.evaluate("[...document.querySelectorAll('#state .fl.diff')].map((e) => [e.parentElement.id, e.textContent])")
    assert sorted(diffs) == [["belief", "door_close(oven)"], ["percept", "door_open(oven)"]]


def test_the_sim_episode_shows_camera_frames(browser):
    episode = load_episode(ROOT / "docs" / "episodes" / "scenario3_sapien.jsonl.gz")
    server = ViewerServer(port=0, episode=episode)
    server.start()
    try:
        page = browser.open(server.url)
        page.wait("document.body.dataset.ready === '1'", timeout=60)
        frames = episode.of("Frame")
        page.evaluate(f"window.kejia.setTick({frames[1]['tick'] + 3})")
        assert page.evaluate("document.querySelector('#frameview img').dataset.tick") == str(frames[1]["tick"])
        assert page.wait("document.querySelector('#frameview img').naturalWidth") == frames[1]["width"]
    finally:
        server.stop()


def test_the_exported_file_is_self_contained_and_works_offline(browser, scenario3_episode, tmp_path):
    out = export_html(load_episode(scenario3_episode), tmp_path / "run.html")
    text = out.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text), "the page loads nothing from elsewhere"
    assert "fetch(" in text and "new WebSocket" in text  # (the live and served modes, unused here)
    page = browser.open(out.as_uri())
    page.wait("document.body.dataset.ready === '1'")
    assert status(page, "within five minutes") == "SUCCESS"
    assert page.evaluate("document.querySelectorAll('#markers .marker.conflict').length") == 1


def test_kejia_run_view_streams_the_run_live(browser, tmp_path):
    kejia = str(Path(sys.executable).with_name("kejia"))
    proc = subprocess.Popen([kejia, "run", str(TREE), "--scenario", str(SCENARIO3),
                             "--view", "--port", "0", "--rate", "15", "--ticks-per-action", "4"],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stderr.readline()
        assert line.startswith("viewer: http://127.0.0.1:"), line
        url = line.split()[1]
        page = browser.open(url)
        page.wait("document.body.dataset.tick !== undefined")  # the first tick has arrived
        first = page.evaluate("Number(document.body.dataset.tick)")
        assert page.evaluate("document.getElementById('live').textContent") == "● live"
        page.wait(f"Number(document.body.dataset.tick) > {first}")  # it follows the run
        page.wait("document.getElementById('live').textContent === 'run finished'", timeout=60)
        assert status(page, "within five minutes") == "SUCCESS"
        assert page.evaluate("document.querySelectorAll('#markers .marker.conflict').length") == 1
        assert first < page.evaluate("Number(document.body.dataset.tick)")
    finally:
        proc.wait(timeout=60)
        proc.stderr.close()
    assert proc.returncode == 0


def test_a_screenshot(browser, served, tmp_path):
    page = browser.open(served.url)
    page.wait("document.body.dataset.ready === '1'")
    time.sleep(0.2)
    shot = page.screenshot(tmp_path / "viewer.png").read_bytes()
    assert shot[:8] == b"\x89PNG\r\n\x1a\n" and len(shot) > 20_000


def test_kejia_view_serves_the_page_and_the_record_until_interrupted(scenario3_episode):
    import signal
    import urllib.request

    kejia = str(Path(sys.executable).with_name("kejia"))
    def as_from_a_terminal():  # Ctrl-C as a user's shell gives it (a library in this test run may ignore SIGINT,
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # and an ignored signal is inherited)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})

    proc = subprocess.Popen([kejia, "view", str(scenario3_episode), "--port", "0"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, preexec_fn=as_from_a_terminal)
    try:
        line = proc.stderr.readline()
        assert line.startswith("viewer: http://127.0.0.1:"), line
        url = line.split()[1]
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "<script>" in page and "https://" not in page and "http://" not in page
        lines = json.loads(urllib.request.urlopen(url + "episode.json", timeout=10).read())
        assert lines == load_episode(scenario3_episode).lines
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
        proc.stderr.close()
    assert proc.returncode == 0
