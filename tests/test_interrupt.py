"""Interrupted runs (issue 7): SIGINT (Ctrl-C) or SIGTERM half way through a long run leaves no run
directory (nor its staging directory), never DIR/history.csv; the process exits non-zero; stderr ends
with the one-line message and the progress bar (tqdm, leave=False) has been cleared."""
import signal
import subprocess
import sys
import threading
import time

import pytest

from tests.helpers import ROOT

MESSAGE = "rodsim: interrupted; no output written"


def _interrupt(out, signum):
    proc = subprocess.Popen([sys.executable, "-m", "rodsim.cli", "run", "scenarios/default.toml", "--out", str(out),
                             "--set", "loading.steps=2000"], cwd=ROOT, stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL)
    chunks = []
    reader = threading.Thread(target=lambda: chunks.extend(iter(lambda: proc.stderr.read1(65536), b"")), daemon=True)
    reader.start()
    deadline = time.monotonic() + 60
    while b"load steps" not in b"".join(chunks):          # the bar is up: we are inside the load loop
        assert proc.poll() is None and time.monotonic() < deadline, b"".join(chunks).decode()
        time.sleep(0.05)
    time.sleep(1.0)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signum)
    try:
        code = proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the run did not stop within 30 s of the signal")
    reader.join(timeout=30)                                # the pipe drains once the process has exited
    return code, b"".join(chunks).decode()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_run_writes_nothing_and_says_so(tmp_path, signum):
    out = tmp_path / "run"
    code, err = _interrupt(out, signum)
    assert code != 0
    assert not (out / "history.csv").exists()
    leftovers = sorted(p.name for p in tmp_path.iterdir())
    assert leftovers == [], leftovers
    assert err.endswith(MESSAGE + "\n"), f"exit code {code}: {err[-200:]!r}"
    assert "Traceback" not in err
    # the bar was closed: after its last frame comes only the clearing (\r, blanks, \r), then the message
    before = err[: -len(MESSAGE) - 1]
    tail = before[before.rfind("load steps"):]
    assert "\r" in tail and tail[tail.index("\r"):].strip() == "", repr(tail)


def test_a_signal_inside_a_kernel_call_is_an_interrupt(monkeypatch, capsys):
    """A SIGINT that lands while a Numba kernel returns surfaces as SystemError caused by the
    KeyboardInterrupt: it is reported as an interrupt like any other."""
    import rodsim.cli as cli

    def run(args):
        cli._STOP.set()          # what the signal handler does before it raises
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("CPUDispatcher(<function f>) returned a result with an exception set") from exc

    monkeypatch.setattr(cli, "_run", run)
    assert cli.main(["run", "scenarios/default.toml", "--out", "unused"]) == 130
    assert capsys.readouterr().err.endswith(MESSAGE + "\n")


def test_a_stop_request_ends_the_load_loop():
    """The CLI's signal flag reaches the load loop: a request that a swallowed KeyboardInterrupt
    would lose still ends the run before the next load step."""
    import rodsim

    calls = []

    def stop():
        calls.append(1)
        return len(calls) > 3

    with pytest.raises(KeyboardInterrupt):
        rodsim.simulate(rodsim.Scene(loading=rodsim.Loading(feed=0.004, steps=10)), stop=stop)
    assert len(calls) == 4
