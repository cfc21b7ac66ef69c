"""A long solve releases the GIL (another Python thread runs meanwhile) and Ctrl-C
interrupts it promptly with KeyboardInterrupt."""

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = textwrap.dedent(
    """
    import sys, threading, time
    import kirchhoff as kh
    m = kh.Model.load(sys.argv[1])
    ticks = [0]
    def tick():
        while True:
            ticks[0] += 1
            time.sleep(0.01)
    threading.Thread(target=tick, daemon=True).start()
    print("started", flush=True)
    try:
        # 100 s of the 153-state brake: about a million steps, minutes of work
        m.simulate(t_end=100.0, outputs=[])
        print("finished", flush=True)
    except KeyboardInterrupt:
        print(f"interrupted ticks={ticks[0]}", flush=True)
    """
)


def test_issue15_ctrl_c_interrupts_a_long_simulation(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(SCRIPT)
    p = subprocess.Popen(
        [sys.executable, str(script), str(ROOT / "models/brakes/chevillot_70dof.json")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
    )
    try:
        assert p.stdout.readline().strip() == "started"
        time.sleep(1.0)
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        after = time.monotonic() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)
    assert "interrupted" in out, f"stdout: {out!r}\nstderr: {err}"
    ticks = int(out.split("ticks=")[1])
    # the other thread ran while the solve held no GIL (1 s at 10 ms a tick)
    assert ticks > 30, ticks
    assert after < 5.0, f"{after:.2f} s from SIGINT to exit"
