"""The interactive design page (issue 17, item 3): a Bokeh server driven by headless Chromium.

The test moves the gauge-length slider with the mouse and checks that the C at 150 % the
page shows becomes the model's value for the new length (:func:`page_prediction`, i.e.
:func:`stretchcap.design.predict_candidate` with the laminate stack), to the 3 decimals the
page prints (0.0005 pF).
"""

from __future__ import annotations

import asyncio
import re
import shutil
import threading
from pathlib import Path

import pytest

pytest.importorskip("bokeh", reason="the design page needs the design extra (Bokeh)")
sync_api = pytest.importorskip("playwright.sync_api", reason="needs Playwright (test extra)")

from stretchcap.design import Requirements  # noqa: E402
from stretchcap.report import design_page  # noqa: E402

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--no-first-run", "--disable-sync"]  # fmt: skip
REQ = Requirements(c0_range=(40e-12, 60e-12))
pytestmark = [
    pytest.mark.skipif(
        not Path(CHROMIUM).exists(),
        reason="no Chromium at /usr/bin/chromium (apt-get install chromium)",
    ),
    pytest.mark.serial,  # a server and a browser with timeouts: alone on the machine
]


@pytest.fixture
def server():
    started = threading.Event()
    holder = {}

    def run():
        asyncio.set_event_loop(asyncio.new_event_loop())

        def ready(srv):
            holder["server"] = srv
            started.set()

        design_page.serve(REQ, None, ready)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    assert started.wait(30), "the Bokeh server did not start"
    srv = holder["server"]
    yield srv
    srv.io_loop.add_callback(srv.io_loop.stop)
    thread.join(10)


def _model(page, name, attr):
    return page.evaluate(f"Bokeh.documents[0].get_model_by_name({name!r}).{attr}")


def _c_at_max(text):
    return float(re.search(r"<b>([0-9.]+)</b>", text).group(1))


@pytest.mark.slow  # a Bokeh server and a browser session (about 20 s)
def test_moving_the_length_slider_shows_the_models_capacitance(server):
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page()
            page.goto(f"http://127.0.0.1:{server.port}/")
            page.wait_for_function("window.Bokeh && Bokeh.documents.length > 0", timeout=30000)
            page.wait_for_function(
                "Bokeh.documents[0].get_model_by_name('c_at_max') != null", timeout=30000
            )
            before = _c_at_max(_model(page, "c_at_max", "text"))
            expected_before = design_page.page_prediction(REQ, design_page.default_values())
            assert before == pytest.approx(expected_before["c_at_max_pf"], abs=5e-4)
            handle = page.locator(".noUi-handle").first  # the gauge-length slider
            box = handle.bounding_box()
            assert box is not None
            x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
            page.mouse.move(x, y)
            page.mouse.down()
            page.mouse.move(x - 120, y, steps=8)
            page.mouse.up()
            page.wait_for_function(
                "Bokeh.documents[0].get_model_by_name('length').value < 100", timeout=10000
            )
            length = _model(page, "length", "value")
            values = {**design_page.default_values(), "length": float(length)}
            expected = design_page.page_prediction(REQ, values)["c_at_max_pf"]
            page.wait_for_function(
                "Bokeh.documents[0].get_model_by_name('c_at_max').text.indexOf("
                f"'<b>{expected:.3f}</b>') >= 0",
                timeout=15000,
            )
            after = _c_at_max(_model(page, "c_at_max", "text"))
            assert after == pytest.approx(expected, abs=5e-4)
            assert after < before  # shorter sensor, smaller C
        finally:
            browser.close()


def test_snapshot_is_self_contained(tmp_path):
    out = tmp_path / "page.html"
    design_page.snapshot(out, REQ)
    html = out.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=", html)  # BokehJS inlined: works offline
    assert "c_at_max" in html
