"""``index.html`` of a report, loaded in a real headless Chromium over the DevTools protocol.

Chromium comes from the system packages (Debian's ``chromium``); ``.ci/run`` installs it where it
is missing, and so does ``make browser``.  The test talks to it over ``--remote-debugging-pipe``
(NUL-separated JSON on file descriptors 3 and 4), so it needs no Python package beyond the
standard library.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from troupe_metrics.cli import main

LOGS = Path(__file__).parent / "data" / "logs"
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def _browser() -> str:
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    pytest.fail(
        "no Chromium to load the HTML report in: install it with `make browser` "
        "(apt-get install chromium; .ci/run does this on CI)"
    )


class DevTools:
    """A minimal DevTools-protocol client over Chromium's ``--remote-debugging-pipe``."""

    def __init__(self, binary: str, profile: Path) -> None:
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def wire() -> None:  # in the child: the browser reads fd 3 and writes fd 4
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        self.process = subprocess.Popen(
            [
                binary,
                "--headless=new",
                "--no-sandbox",  # CI runs as root
                "--disable-gpu",
                "--no-first-run",
                "--no-default-browser-check",
                "--disable-extensions",
                "--remote-debugging-pipe",
                f"--user-data-dir={profile}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=wire,
            pass_fds=(3, 4),
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict] = []

    def send(self, method: str, session: str | None = None, timeout: float = 30.0, **params) -> dict:
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        reply = self.wait(lambda m: m.get("id") == self._next_id, timeout)
        if "error" in reply:
            raise AssertionError(f"{method}: {reply['error']}")
        return reply.get("result", {})

    def wait(self, matches, timeout: float = 30.0) -> dict:
        """The next message that ``matches``; every event read on the way is kept in ``events``."""
        deadline = time.monotonic() + timeout
        while True:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                message = json.loads(raw)
                if "method" in message:
                    self.events.append(message)
                if matches(message):
                    return message
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError("Chromium did not answer in time")
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if ready:
                chunk = os.read(self._from_browser, 1 << 16)
                if not chunk:
                    raise AssertionError("Chromium closed the DevTools pipe")
                self._buffer += chunk

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=10)
        except (AssertionError, OSError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)


PAGE_FACTS = """JSON.stringify({
  images: [...document.images].map(i => ({src: i.getAttribute("src"), ok: i.complete && i.naturalWidth > 0})),
  tables: [...document.querySelectorAll("table")].map(t => t.rows.length),
  headings: [...document.querySelectorAll("h2, h3")].map(h => h.textContent),
  links: [...document.querySelectorAll("a[href]")].map(a => a.getAttribute("href")),
  notes: [...document.querySelectorAll(".notes li")].map(li => li.textContent),
  text: document.body.innerText,
})"""


def _load(page: Path, profile: Path) -> tuple[dict, list[dict]]:
    """The page's facts after its load event, and every DevTools event seen."""
    tools = DevTools(_browser(), profile)
    try:
        target = tools.send("Target.createTarget", url="about:blank")["targetId"]
        session = tools.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            tools.send(f"{domain}.enable", session)
        tools.send("Page.navigate", session, url=page.as_uri())
        tools.wait(lambda m: m.get("method") == "Page.loadEventFired" and m.get("sessionId") == session)
        facts = tools.send("Runtime.evaluate", session, expression=PAGE_FACTS, returnByValue=True)
        return json.loads(facts["result"]["value"]), tools.events
    finally:
        tools.close()


def _sb3_runs(folder: Path) -> None:
    """Two SB3 EvalCallback runs in ``a2c_eval/seed_<n>``: SB3 records no algorithm, the Monitor the task."""
    rng = np.random.default_rng(0)
    for seed in (0, 1):
        run = folder / "a2c_eval" / f"seed_{seed}"
        run.mkdir(parents=True)
        steps = np.arange(0, 40_001, 2500)
        results = np.clip(np.linspace(0, 0.4, steps.size)[:, None] + rng.normal(0, 0.05, (steps.size, 5)), 0, 1)
        np.savez(run / "evaluations.npz", timesteps=steps, results=results, ep_lengths=np.full(results.shape, 50))
        (run / "0.monitor.csv").write_text(
            '#{"t_start": 1.0, "env_id": "lbforaging:Foraging-8x8-2p-3f-v3"}\nr,l,t\n0.1,50,1.0\n'
        )


@pytest.mark.slow
def test_the_report_page_loads_in_a_browser_with_every_table_figure_and_note(tmp_path, capsys):
    logs = tmp_path / "logs"
    shutil.copytree(LOGS / "epymarl", logs / "epymarl")
    _sb3_runs(logs / "sb3")  # the algorithm is a guess (the folder name), noted on the page
    other = logs / "epymarl" / "ia2c" / "other-task"  # a task only IA2C ran: aggregates on the shared task
    shutil.copytree(LOGS / "epymarl" / "ia2c" / "lbforaging:Foraging-8x8-2p-3f-v3", other)
    for config in other.glob("*/config.json"):
        data = json.loads(config.read_text())
        data["env_args"]["key"] = "lbforaging:Foraging-10x10-3p-3f-v3"
        config.write_text(json.dumps(data))
    orphan = logs / "epymarl" / "qmix" / "orphan"  # a sacred run folder without config.json: left out, noted
    shutil.copytree(LOGS / "epymarl" / "qmix" / "lbforaging:Foraging-8x8-2p-3f-v3" / "1", orphan)
    (orphan / "config.json").unlink()
    out = tmp_path / "report"
    assert main(["report", str(logs), "--out", str(out), "--bootstrap", "20"]) == 0
    [warning] = capsys.readouterr().err.splitlines()
    assert warning.startswith(f"troupe-metrics: warning: {orphan}: ") and "without config.json" in warning

    facts, events = _load(out / "index.html", tmp_path / "profile")

    errors = [e for e in events if e["method"] == "Runtime.exceptionThrown"]
    errors += [e for e in events if e["method"] == "Log.entryAdded" and e["params"]["entry"]["level"] == "error"]
    errors += [e for e in events if e["method"] == "Network.loadingFailed"]
    assert errors == []
    requested = [e["params"]["request"]["url"] for e in events if e["method"] == "Network.requestWillBeSent"]
    assert requested and all(url.startswith("file://") for url in requested)  # nothing from a network

    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) >= 5
    assert sorted(i["src"] for i in facts["images"]) == pngs  # every figure is on the page ...
    assert all(i["ok"] for i in facts["images"])  # ... and loads
    for link in facts["links"]:
        if not link.startswith("#"):
            assert "://" not in link and (out / link).is_file(), link  # relative links to files beside it

    headings = " | ".join(facts["headings"])
    for title in ("Maximum returns (Table 3)", "Average returns (Table 4)", "Reliability", "Aggregates", "Runs read"):
        assert title in headings
    assert len(facts["tables"]) >= 6 and all(rows >= 2 for rows in facts["tables"])  # header + a row at least
    assert "qmix" in facts["text"] and "a2c_eval" in facts["text"]
    assert facts["tables"][-1] == 1 + 8  # the runs read: a header and 8 runs (the orphan left out)
    notes = " ".join(facts["notes"])
    assert "1 log(s) left out" in notes and str(orphan) in notes
    assert "guessed the algorithm 'a2c_eval'" in notes
    assert "aggregates and performance profiles use the 1 of 2 tasks every algorithm has" in notes
    assert "the reliability ranking uses the 1 of 2 tasks every algorithm has" in notes
