"""Shared by the failure checks (check_ply_failure.py, check_plate_failure.py):
read a run's run.json and check it completed and that its dissipation by the
failure law is the one energy.csv ends with."""

import csv
import json
import os


def completed_run(out_dir, failures):
    """run.json of out_dir, its dissipated.plastic and energy.csv's last row (a dict); appends to failures
    when the run did not complete or energy.csv's last plastic differs."""
    with open(os.path.join(out_dir, "run.json")) as f:
        run = json.load(f)
    if run.get("status") != "completed":
        failures.append(f"run.json: status {run.get('status')}, not completed")
    plastic = run["dissipated"]["plastic"]
    with open(os.path.join(out_dir, "energy.csv")) as f:
        last = list(csv.DictReader(f))[-1]
    if abs(float(last["plastic"]) - plastic) > 1e-9 * max(1.0, abs(plastic)):
        failures.append(f"energy.csv: plastic {last['plastic']} is not run.json's {plastic}")
    return run, plastic, last
