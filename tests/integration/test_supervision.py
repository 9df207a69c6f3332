"""`gbc suite` as a supervisor, from outside, as an operator meets it: its nodes die with
it (SIGHUP, SIGKILL), a bad parameter file is refused before any node starts, a node that
keeps dying is restarted with back-off and then given up, a second suite on the same ROS
domain is refused, and Ctrl-C at any moment of any `gbc` command exits 130 quietly.

Each suite here runs on a ROS domain of its own test (200-231, apart from the 100-199 of
the test runs' shared domains), so none sees another's nodes, nor nodes a killed test left
lingering in discovery.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from gbc_tools.node_table import NODES, executable

pytestmark = [pytest.mark.ros, pytest.mark.slow]

BASE_DOMAIN = 200 + (int(os.environ["ROS_DOMAIN_ID"]) % 8) * 4
MUG = Path(__file__).resolve().parents[2] / "src/gbc_tools/gbc_tools/examples/mug.ply"
SETUP_PY = Path(__file__).resolve().parents[2] / "src/gbc_tools/setup.py"


def proc_stat(pid: int) -> tuple[str, int] | None:
    """(state, parent pid) of a process, None when it no longer exists."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()
    return fields[0], int(fields[1])


def alive(pid: int) -> bool:
    stat = proc_stat(pid)
    return stat is not None and stat[0] != "Z"  # orphans may stay zombies: nobody reaps here


def node_children(parent: int) -> list[int]:
    """Live node processes (`python -m gbc_tools.nodes ...`, after exec) of `parent`."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        stat = proc_stat(int(entry.name))
        if stat is None or stat[1] != parent or stat[0] == "Z":
            continue
        try:
            command = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"gbc_tools.nodes" in command:
            found.append(int(entry.name))
    return found


def wait_for(condition: Callable[[], object], timeout: float, interval: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(interval)
    return bool(condition())


class Running:
    """A suite process with its stderr (its own and its nodes') read into `lines`."""

    def __init__(self, args: list[str], domain: int, cli: bool = False) -> None:
        command = [sys.executable, "-m", "gbc_tools.cli", "suite"] if cli else [
            sys.executable, "-m", "gbc_tools.suite"
        ]
        self.process = subprocess.Popen(
            [*command, *args],
            env={**os.environ, "ROS_DOMAIN_ID": str(domain)},
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        self.lines: list[str] = []
        self.nodes: set[int] = set()  # every node pid seen, for clean-up
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.process.stderr:
            self.lines.append(line)

    @property
    def pid(self) -> int:
        return self.process.pid

    def text(self) -> str:
        if self.process.poll() is not None:
            self._reader.join(timeout=5)  # the rest of what it wrote before exiting
        return "".join(self.lines)

    def children(self) -> list[int]:
        found = node_children(self.pid)
        self.nodes.update(found)
        return found

    def wait_until_spinning(self, names: list[str], timeout: float = 90.0) -> list[int]:
        """Until every named node has logged that it runs; its node pids."""

        def spinning() -> bool:
            logged = "".join(self.lines)
            return all(re.search(rf"\[{name}\]: ", logged) for name in names)

        assert wait_for(spinning, timeout, 0.1), f"nodes did not come up:\n{self.text()}"
        children = self.children()
        assert len(children) == len(names), children
        return children

    def kill(self) -> None:
        for pid in [self.pid, *self.nodes]:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        self.process.wait()


@pytest.fixture
def suites() -> Iterator[Callable[..., Running]]:
    started: list[Running] = []

    def start(*args: str, domain: int, cli: bool = False) -> Running:
        started.append(Running(list(args), domain, cli))
        return started[-1]

    yield start
    for running in started:
        running.kill()


def test_sighup_stops_the_suite_and_every_node(suites):
    """Closing the terminal: the suite stops its nodes and exits, nothing is left."""
    running = suites("--nodes", "handle", "superquadric", "--allow-duplicate", domain=BASE_DOMAIN + 3)
    nodes = running.wait_until_spinning(["handle", "superquadric"])
    sent = time.monotonic()
    os.kill(running.pid, signal.SIGHUP)
    assert running.process.wait(timeout=20) == 0
    assert wait_for(lambda: not any(alive(pid) for pid in nodes), timeout=5)
    assert time.monotonic() - sent < 10
    assert "stopped (handle=0, superquadric=0)" in running.text()


def test_killed_suite_takes_its_nodes_down(suites):
    """SIGKILL leaves the suite no chance to clean up: the kernel stops the nodes."""
    running = suites("--nodes", "handle", "--allow-duplicate", domain=BASE_DOMAIN + 3)
    nodes = running.wait_until_spinning(["handle"])
    os.kill(running.pid, signal.SIGKILL)
    assert running.process.wait(timeout=10) == -signal.SIGKILL
    assert wait_for(lambda: not any(alive(pid) for pid in nodes), timeout=10), "orphaned nodes"


def test_bad_parameter_file_is_refused_before_any_node_starts(suites, tmp_path):
    from gbc_tools.suite import default_params_file

    bad = tmp_path / "bad.yaml"
    bad.write_text(default_params_file().read_text().replace("fingers: 4", "fingers: 50"))
    running = suites("--params-file", str(bad), "--nodes", "grasp", "handle", domain=BASE_DOMAIN + 3,
                     cli=True)
    assert wait_for(lambda: running.children() or running.process.poll() is not None, timeout=120)
    assert running.process.wait(timeout=30) == 2
    stderr = running.text()
    assert f"bad parameter file {bad}" in stderr
    assert "grasp.fingers = 50 is outside its range [3, 10]" in stderr
    assert "no node started" in stderr and "started grasp" not in stderr
    assert not running.nodes, "a node process was started"


def test_node_that_keeps_dying_is_restarted_with_backoff_then_given_up(suites):
    """Each node process is SIGKILLed as soon as it appears (as an OOM killer would); with
    --max-restarts 3 the suite restarts it after 0.5, 1 and 2 s, then stops and exits 1."""
    running = suites("--nodes", "handle", "--max-restarts", "3", "--allow-duplicate",
                     domain=BASE_DOMAIN + 1)
    appeared: list[float] = []
    killed: list[float] = []
    seen: set[int] = set()
    deadline = time.monotonic() + 120
    while running.process.poll() is None and time.monotonic() < deadline:
        for pid in running.children():
            if pid not in seen:
                seen.add(pid)
                appeared.append(time.monotonic())
                os.kill(pid, signal.SIGKILL)
                killed.append(time.monotonic())
        time.sleep(0.01)
    assert running.process.wait(timeout=30) == 1
    stderr = running.text()
    assert "handle exited with -9 after 3 restarts within 60 s; giving up" in stderr
    assert len(appeared) == 4, stderr
    gaps = [appeared[i + 1] - killed[i] for i in range(3)]
    for gap, delay in zip(gaps, (0.5, 1.0, 2.0), strict=True):
        assert delay - 0.05 <= gap <= delay + 1.5, gaps
    assert not any(alive(pid) for pid in seen)


def test_second_suite_on_the_same_domain_is_refused(suites):
    from gbc_tools.suite import GraphProbe

    first = suites("--nodes", "handle", "--allow-duplicate", domain=BASE_DOMAIN)  # not under test
    first.wait_until_spinning(["handle"])
    probe = GraphProbe(domain_id=BASE_DOMAIN)
    try:  # what the second suite will see: the first one's node in the graph
        assert probe.find(["handle"], discovery=30.0) == ["handle"]
    finally:
        probe.close()
    second = suites("--nodes", "markers", "handle", domain=BASE_DOMAIN)
    elsewhere = suites("--nodes", "handle", domain=BASE_DOMAIN + 2)
    assert second.process.wait(timeout=60) == 2
    stderr = second.text()
    assert f"handle already running in namespace / on ROS_DOMAIN_ID={BASE_DOMAIN}" in stderr
    assert "started" not in stderr and not second.children()
    elsewhere.wait_until_spinning(["handle"])
    elsewhere.process.send_signal(signal.SIGTERM)
    assert elsewhere.process.wait(timeout=30) == 0
    assert first.process.poll() is None, "the first suite must be left running"


def test_ros_args_put_every_node_in_a_namespace(suites):
    from gbc_tools.suite import GraphProbe

    domain = BASE_DOMAIN + 1
    running = suites("--nodes", "handle", "--ros-args", "-r", "__ns:=/robot1", domain=domain)
    running.wait_until_spinning(["robot1.handle"])  # its logger carries the namespace
    probe = GraphProbe(domain_id=domain)
    try:
        assert probe.find(["handle"], "/robot1", discovery=30.0) == ["handle"]
        assert probe.find(["handle"], "/", discovery=0.0) == []
    finally:
        probe.close()
    # A second suite in that namespace is refused, naming it.
    second = suites("--nodes", "handle", "--ros-args", "-r", "__ns:=/robot1", domain=domain)
    assert second.process.wait(timeout=60) == 2
    assert f"handle already running in namespace /robot1 on ROS_DOMAIN_ID={domain}" in second.text()
    running.process.send_signal(signal.SIGTERM)
    assert running.process.wait(timeout=30) == 0


@pytest.fixture(scope="module")
def first_gbc_code() -> float:
    """Seconds from spawn until the first GBC code runs (the gbc_tools package's import),
    the longest of 5 starts, with half again as margin for a loaded machine."""
    probe = "import time, gbc_tools; print(time.time())"
    times = []
    for _ in range(5):
        start = time.time()
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
        times.append(float(out.stdout) - start)
    return 1.5 * max(times)


@pytest.mark.parametrize("delay", [0.05, 0.2, 0.5, 1.0])
def test_ctrl_c_at_any_moment_exits_130_without_traceback(delay, first_gbc_code):
    # A SIGINT before any GBC code runs (interpreter start-up, the venv's site-packages .pth
    # files, which here re-exec the interpreter once, and runpy finding the package) is
    # CPython's to report; the earliest signal goes just after that point, 0.1-0.45 s.
    delay = max(delay, first_gbc_code)
    process = subprocess.Popen(  # a command of a few seconds: the signal lands while it runs
        [sys.executable, "-m", "gbc_tools.cli", "grasp", str(MUG), "--hand", "allegro_right"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr


def test_console_scripts_exit_quietly_on_ctrl_c(first_gbc_code):
    """Every console script of setup.py, called as its generated wrapper calls it, stopped
    mid-import."""
    scripts = re.findall(r'"(\w+) = ([\w.]+):(\w+)"', SETUP_PY.read_text())
    assert {name for name, _, _ in scripts} == {"gbc", "suite"}
    # The node scripts come from the node table, all through one main.
    assert 'f"{table[\'executable\'](name)} = gbc_tools.nodes:console_main"' in SETUP_PY.read_text()
    scripts += [(executable(name), "gbc_tools.nodes", "console_main") for name in NODES]
    arguments = {"gbc": ["segment", str(MUG)], "suite": ["--nodes", "handle", "--allow-duplicate"]}
    codes = {}
    for name, module, function in scripts:
        wrapper = f"import sys; from {module} import {function}; sys.argv[0] = {name!r}; "
        wrapper += f"sys.exit({function}())"
        process = subprocess.Popen(
            [sys.executable, "-c", wrapper, *arguments.get(name, [])],
            env={**os.environ, "ROS_DOMAIN_ID": str(BASE_DOMAIN + 3)},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        time.sleep(max(0.3, first_gbc_code))
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        assert "Traceback" not in stderr, (name, stderr)
        codes[name] = process.returncode
    # 130 for an interrupted command; 0 for a node or suite that stopped on request.
    assert codes["gbc"] == 130 and all(code in (0, 130) for code in codes.values()), codes
