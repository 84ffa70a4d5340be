"""The operator console against a running rig: loopback only, its own origin only, and driven in a real browser
(headless Chromium): pull the handle, watch the lights and the verdict, inject a fault and see its effect."""

import json
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import psutil
import pytest

from freefall_common.names import CONSOLE_EXECUTABLE
from freefall_rig.launching import node_executable

ROOT = Path(os.environ["FREEFALL_ROOT"])
SHOTS = ROOT / "runs" / "console"
REAL_TIME_FACTOR = 4.0  # the nominal extension takes ~2.2 s of wall time, the nose's 12 s limit 3 s
CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@pytest.fixture
def console(tmp_path):
    """A realtime rig (4x) and its console on a free port: yields (url, console process, rig)."""
    from freefall_rig.rig import Rig

    with Rig("realtime", bag_dir=tmp_path / "bag", sim_params={"real_time_factor": REAL_TIME_FACTOR}) as rig:
        process = subprocess.Popen(
            [node_executable(*CONSOLE_EXECUTABLE), "--port", "0"],
            env={**os.environ, "ROS_DOMAIN_ID": str(rig.domain_id)},
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=lambda: [lines.put(line) for line in process.stdout], daemon=True).start()
        url = None
        deadline = time.monotonic() + 30
        while url is None and time.monotonic() < deadline:
            try:
                line = lines.get(timeout=1.0)
            except queue.Empty:
                continue
            if line.startswith("console: http"):
                url = line.split(" ", 1)[1].strip()
        try:
            assert url, "the console printed no address"
            yield url, process, rig
        finally:
            process.terminate()
            process.wait(timeout=10)
    assert process.returncode == 0  # a clean stop on SIGTERM


def post(url: str, body: dict, origin: str | None, host: str | None = None) -> int:
    request = urllib.request.Request(url + "api/command", data=json.dumps(body).encode(), method="POST")
    if origin is not None:
        request.add_header("Origin", origin)
    if host is not None:
        request.add_header("Host", host)
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status
    except urllib.error.HTTPError as err:
        return err.code


def socket_status(url: str, origin: str) -> int:
    """HTTP status of a WebSocket handshake to the console with ``origin`` (101 when it is accepted)."""
    import asyncio

    from tornado.httpclient import HTTPClientError, HTTPRequest
    from tornado.websocket import websocket_connect

    async def attempt() -> int:
        request = HTTPRequest(url.replace("http", "ws") + "ws", headers={"Origin": origin})
        try:
            connection = await websocket_connect(request)
        except HTTPClientError as err:
            return err.code
        first = json.loads(await connection.read_message())
        connection.close()
        return 101 if first["type"] == "vocabulary" else 500

    return asyncio.run(attempt())


def state(url: str) -> dict:
    with urllib.request.urlopen(url + "api/state", timeout=10) as response:
        return json.loads(response.read())


def test_console_listens_on_loopback_only_and_obeys_only_its_own_page(console):
    url, process, rig = console
    rig.client.wait_for(lambda: state(url)["sim_listening"], 20, "the sim to hear the console's commands")
    port = int(url.rstrip("/").rsplit(":", 1)[1])
    listening = [c.laddr for c in psutil.Process(process.pid).net_connections("inet") if c.status == psutil.CONN_LISTEN]
    assert listening and all(addr.ip == "127.0.0.1" for addr in listening)
    # a page from elsewhere can neither open the socket nor post a command; a rebound DNS name is refused too
    assert socket_status(url, "http://evil.example") == 403
    assert socket_status(url, f"http://127.0.0.1:{port + 1}") == 403
    assert post(url, {"op": "release"}, "http://evil.example") == 403
    assert post(url, {"op": "release"}, None) == 403
    assert post(url, {"op": "release"}, f"http://127.0.0.1:{port}", host=f"evil.example:{port}") == 403
    time.sleep(0.5)
    assert all(g.phase == 0 for g in rig.client.latest().gears)  # nothing was released
    # the console's own page is obeyed, and a bad command is refused naming what is wrong
    assert socket_status(url, f"http://127.0.0.1:{port}") == 101
    assert post(url, {"op": "release", "gears": ["tail_gear"]}, f"http://127.0.0.1:{port}") == 400
    for op in (["release"], {"release": True}, None, 3):  # (a list or an object as the op was a server error, 500)
        assert post(url, {"op": op}, f"http://127.0.0.1:{port}") == 400
    assert post(url, {"op": "release", "gears": ["nose_gear"]}, f"http://localhost:{port}") == 200
    rig.client.wait_for(lambda: rig.client.latest().gears[0].phase != 0, 10, "the nose gear released")


@pytest.fixture
def browser():
    if not (CHROMIUM and CHROMEDRIVER):
        if os.environ.get("FREEFALL_REQUIRE_BROWSER") == "1":
            pytest.fail(
                "chromium and chromium-driver are required here (FREEFALL_REQUIRE_BROWSER=1); setup installs them"
            )
        pytest.skip("needs chromium and chromium-driver (apt install chromium chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1500,1500"):
        options.add_argument(argument)
    # Chromium's scratch (profile, singleton socket) in a directory of the test's, removed after: in TMPDIR it
    # left a /tmp/org.chromium.Chromium.* directory behind at every run. Short: a socket path has 107 bytes.
    scratch = tempfile.mkdtemp(prefix="freefall-chromium-")
    service = Service(CHROMEDRIVER, env={**os.environ, "TMPDIR": scratch})
    driver = webdriver.Chrome(service=service, options=options)
    yield driver
    driver.quit()
    shutil.rmtree(scratch, ignore_errors=True)


def lights(driver) -> list[str]:
    return [e.get_attribute("data-state") for e in driver.find_elements("css selector", "#lights .light")]


# Every set of lights the page shows, in order, noted by the page itself: all three red lasts ~1.7 s of wall time
# (REAL_TIME_FACTOR 4), and a busy machine's WebDriver polls (several round trips each) can miss it.
NOTE_LIGHTS = """
window.seenLights = [];
const lights = document.getElementById("lights");
const note = () => {
  const now = Array.from(lights.querySelectorAll(".light"), (e) => e.dataset.state).join(",");
  if (window.seenLights[window.seenLights.length - 1] !== now) window.seenLights.push(now);
};
new MutationObserver(note).observe(lights, { attributes: true, subtree: true, attributeFilter: ["data-state"] });
note();
"""


def seen_lights(driver) -> list[str]:
    return driver.execute_script("return window.seenLights")


def wait(driver, condition, what: str, timeout: float = 20.0):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, timeout, poll_frequency=0.05).until(lambda d: condition(d), f"waiting for {what}")


def test_an_operator_extends_the_gear_and_injects_a_fault_in_a_browser(console, browser):
    url, _, _ = console
    SHOTS.mkdir(parents=True, exist_ok=True)
    browser.get(url)
    wait(browser, lambda d: d.find_element("id", "link").text == "connected", "the socket")
    wait(browser, lambda d: lights(d) == ["OFF", "OFF", "OFF"], "three gear lights, up and locked")
    wait(browser, lambda d: d.find_element("id", "pull-all").is_enabled(), "the handle, once the sim listens")

    browser.execute_script(NOTE_LIGHTS)
    browser.find_element("id", "pull-all").click()
    wait(browser, lambda d: "RED,RED,RED" in seen_lights(d), "all gears in transit (red)")
    wait(browser, lambda d: lights(d) == ["GREEN", "GREEN", "GREEN"], "all gears down and locked (green)")
    shown = seen_lights(browser)
    assert shown.index("RED,RED,RED") < shown.index("GREEN,GREEN,GREEN"), shown  # red first, then green
    wait(browser, lambda d: d.find_element("id", "verdict").text == "PASS", "the monitor's PASS")
    assert len(browser.find_elements("css selector", "#events tbody tr")) == 3
    browser.execute_script("window.scrollTo(0, 0)")
    browser.save_screenshot(str(SHOTS / "console_pass.png"))

    browser.find_element("id", "reset").click()
    wait(browser, lambda d: lights(d) == ["OFF", "OFF", "OFF"], "the reset rig")
    from selenium.webdriver.support.ui import Select

    Select(browser.find_element("id", "fault-gear")).select_by_value("nose_gear")
    Select(browser.find_element("id", "fault-code")).select_by_visible_text("UPLOCK_JAM")
    browser.find_element("id", "fault-inject").click()
    wait(browser, lambda d: "UPLOCK_JAM" in d.find_element("id", "faults").text, "the fault shown active")
    browser.find_element("id", "pull-all").click()
    # the jammed nose gear stays up while the mains come down; at its time limit the monitor fails it
    wait(browser, lambda d: lights(d)[1:] == ["GREEN", "GREEN"], "the mains down and locked")
    assert lights(browser)[0] != "GREEN"
    wait(browser, lambda d: d.find_element("id", "verdict").text == "FAIL", "the monitor's FAIL")
    # the indication is its own topic: published before the report, but not bound to arrive first
    wait(browser, lambda d: "GEAR NOT DOWN" in d.find_element("id", "messages").text, "GEAR NOT DOWN shown")
    assert "nose_gear" in browser.find_element("id", "summary").text
    browser.execute_script("window.scrollTo(0, 0)")
    browser.save_screenshot(str(SHOTS / "console_fault.png"))
