#!/usr/bin/python3
"""Interrupt a running `fdem run` with a signal and check what it leaves.

    interrupt_run.py FDEM MODEL OUT_DIR [--signal INT|TERM] [--after 1.0]

Starts `FDEM run MODEL --out OUT_DIR --quiet`, waits until the run has
started stepping (OUT_DIR/results.h5.part exists: the signal handlers are
installed by then), waits --after seconds more, sends the signal and expects
exit code 4 (interrupted), a one-line message "...: interrupted by signal N
at step K (t = ...)..." on stderr, and a complete output folder
(check_outputs.py with status "interrupted"). The child is always reaped:
killed if it outlives the time limits.
"""

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_outputs  # noqa: E402

START_TIMEOUT = 20.0  # s until the run must have started stepping
EXIT_TIMEOUT = 20.0   # s after the signal until the program must have exited


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("fdem")
    ap.add_argument("model")
    ap.add_argument("out")
    ap.add_argument("--signal", default="INT", choices=["INT", "TERM"])
    ap.add_argument("--after", type=float, default=1.0)
    a = ap.parse_args()
    sig = signal.SIGINT if a.signal == "INT" else signal.SIGTERM

    shutil.rmtree(a.out, ignore_errors=True)
    part = os.path.join(a.out, "results.h5.part")
    cmd = [a.fdem, "run", a.model, "--out", a.out, "--quiet", "--threads", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t0 = time.monotonic()
        while not os.path.exists(part):
            if proc.poll() is not None:
                out, err = proc.communicate()
                print(f"FAIL: fdem exited with {proc.returncode} before it started stepping:\n{err}")
                return 1
            if time.monotonic() - t0 > START_TIMEOUT:
                print(f"FAIL: {part} did not appear within {START_TIMEOUT} s")
                return 1
            time.sleep(0.02)
        time.sleep(a.after)
        if proc.poll() is not None:
            out, err = proc.communicate()
            print(f"FAIL: the run ended (exit {proc.returncode}) before the signal; "
                  f"make the model longer:\n{err}")
            return 1
        proc.send_signal(sig)
        try:
            out, err = proc.communicate(timeout=EXIT_TIMEOUT)
        except subprocess.TimeoutExpired:
            print(f"FAIL: fdem did not exit within {EXIT_TIMEOUT} s of SIG{a.signal}")
            return 1
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()

    failures = []
    if proc.returncode != 4:
        failures.append(f"exit code {proc.returncode}, expected 4 (interrupted)")
    want = (rf"{re.escape(os.path.basename(a.model))}: interrupted by signal {int(sig)} at step "
            r"[0-9]+ \(t = [0-9.e+-]+ s\); results up to this step were kept")
    if not re.search(want, err):
        failures.append(f"stderr does not match /{want}/")
    failures += check_outputs.check(a.out, "interrupted")
    print(f"stderr: {err.strip()}")
    if failures:
        print(f"FAIL: {len(failures)} check(s) failed:")
        for f in failures:
            print("  " + f)
        return 1
    print(f"OK: exit 4 after SIG{a.signal}, complete output in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
