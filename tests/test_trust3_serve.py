"""`design --serve` answers only its own host, holds a bounded number of sessions and stops
on Ctrl-C within 2 s even when busy (trust round two, item 8).

The load is loopback only and bounded: 40 page loads at once from one client process."""

from __future__ import annotations

import asyncio
import http.client
import os
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stretchcap.errors import StretchcapError
from stretchcap.report.design_serving import Gate, check_host

SRC = str(Path(__file__).resolve().parents[1] / "src")
LOADS = 40
CAP = 4  # sessions of the served page under test (paper.PAGE_MAX_SESSIONS in use)


def _get(port: int, host: str = "127.0.0.1", timeout: float = 60.0) -> int:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    try:
        conn.request("GET", "/", headers={"Host": f"{host}:{port}"})
        response = conn.getresponse()
        response.read()
        return response.status
    finally:
        conn.close()


# --- the gate alone (fast) -------------------------------------------------------------------


def test_gate_answers_only_its_hosts_and_holds_at_most_its_sessions():
    open_sessions = [0]
    gate = Gate(["Tunnel.Example"], max_sessions=2, sessions=lambda: open_sessions[0])
    assert gate.refusal("GET", "evil.example", "/")[0] == 403
    assert gate.refusal("GET", "127.0.0.1.evil.example", "/static/x.js")[0] == 403
    assert gate.refusal("GET", "tunnel.example", "/") is None  # admitted, pending
    assert gate.refusal("GET", "LOCALHOST", "/") is None
    status, text = gate.refusal("GET", "127.0.0.1", "/")
    assert status == 503 and "limit 2" in text
    assert gate.refusal("GET", "127.0.0.1", "/static/js/bokeh.min.js") is None  # not a session
    build = gate.builder(lambda doc: open_sessions.__setitem__(0, open_sessions[0] + 1))
    build(None)  # one document built: one pending became one session, still 2 open
    assert gate.refusal("GET", "127.0.0.1", "/")[0] == 503
    gate.stopped = signal.SIGINT
    assert gate.refusal("GET", "127.0.0.1", "/static/x.js")[0] == 503
    built = []
    gate.builder(built.append)("doc")
    assert built == []  # queued documents are skipped once stopped


BAD_HOSTS = st.one_of(
    st.sampled_from(
        ["", "a b", "evil.example:80", "a/b", "-a.example", "a..b", "[::1]", "x" * 254]
    ),
    st.builds(
        "{}{}{}".format,
        st.text("abc0.-", max_size=5),
        st.sampled_from(list(" /:@[]_!#?%\\\u00e9")),
        st.text("abc0.-/: ", max_size=5),
    ),
)


@settings(max_examples=25, deadline=None)
@given(BAD_HOSTS)
def test_allow_host_refuses_what_is_not_a_host_name(text):
    with pytest.raises(StretchcapError, match="--allow-host"):
        check_host(text)


@pytest.mark.slow
@settings(max_examples=500, deadline=None)
@given(BAD_HOSTS)
def test_allow_host_refuses_what_is_not_a_host_name_many(text):
    with pytest.raises(StretchcapError, match="--allow-host"):
        check_host(text)


def _cli(*args: str, **kwargs):
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-m", "stretchcap", *args], capture_output=True,
                          text=True, env=env, timeout=60, **kwargs)  # fmt: skip


@pytest.mark.parametrize("args", [["--allow-host", "evil.example:80"], ["--port", "99999"]])
def test_serve_options_refused_with_exit_2(args):
    done = _cli("design", "--serve", *args)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("stretchcap: error:") and "Traceback" not in done.stderr


# --- the server under load (serial) ----------------------------------------------------------

bokeh = pytest.importorskip("bokeh", reason="the design page needs the design extra (Bokeh)")


@pytest.fixture
def server():
    from stretchcap.design import Requirements
    from stretchcap.report import design_page as page

    started, holder = threading.Event(), {}

    def run():
        asyncio.set_event_loop(asyncio.new_event_loop())

        def ready(srv):
            holder["server"] = srv
            started.set()

        req = Requirements(c0_range=(40e-12, 60e-12))
        page.serve(req, None, ready, allow_hosts=["tunnel.example"], max_sessions=CAP,
                   unused_session_s=1.0)  # fmt: skip

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    assert started.wait(30), "the Bokeh server did not start"
    srv = holder["server"]
    yield srv
    srv.io_loop.add_callback(srv.io_loop.stop)
    thread.join(10)


@pytest.mark.serial
@pytest.mark.slow  # 40 loads through the session cap and its expiry: make test-slow
def test_forty_page_loads_are_all_answered_and_the_server_answers_after(server):
    port = server.port
    assert _get(port, "evil.example") == 403  # DNS rebinding: another name for 127.0.0.1
    with ThreadPoolExecutor(LOADS) as pool:
        statuses = list(pool.map(lambda _: _get(port), range(LOADS)))
    assert len(statuses) == LOADS and set(statuses) <= {200, 503}
    assert 1 <= statuses.count(200) <= CAP
    deadline = time.monotonic() + 15  # the unused sessions expire (1 s here) and a load is served
    while (status := _get(port, "tunnel.example")) != 200 and time.monotonic() < deadline:
        time.sleep(0.5)
    assert status == 200


@pytest.mark.serial
@pytest.mark.slow  # a Bokeh server started and loaded (about 18 s)
def test_ctrl_c_stops_a_busy_server_within_2_s():
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-m", "stretchcap", "design", "--serve"],
                            stderr=subprocess.PIPE, text=True, env=env)  # fmt: skip
    try:
        line = proc.stderr.readline()
        port = int(re.search(r"127\.0\.0\.1:(\d+)/", line).group(1))
        with ThreadPoolExecutor(LOADS) as pool:
            futures = [pool.submit(_get, port, "127.0.0.1", 10) for _ in range(LOADS)]
            time.sleep(0.3)  # documents being built
            start = time.monotonic()
            proc.send_signal(signal.SIGINT)
            rc = proc.wait(10)
            took = time.monotonic() - start
            for f in futures:
                f.exception()  # answered or refused by the closed server: nothing hangs
        assert took < 2.0, f"took {took:.2f} s"
        assert rc == 130
        err = proc.stderr.read()
        assert err.strip().splitlines()[-1] == "stretchcap: error: interrupted (SIGINT)"
        assert "Traceback" not in err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
