"""pacman-demo: the whole mission on the shipped HalfCheetahVel committee, in one command.

It starts the graph with pacman-launch (sim, selector, one policy process per member, over DDS on
loopback), then plays a script on /pacman/task: training targets, held-out targets and one target
outside every epsilon-ball; each task gets a fresh lock-step episode (the sim's ~/reset). During
one episode it swaps the acting member's checkpoint at run time (a parameter set on that policy node).
At the end it prints a table per task (selected member, covered, mean |velocity -
target| over the second half of the episode, return, and the oracle best member's return,
evaluated offline with the same policies) and writes a PNG of target and actual velocity over
time, coloured by the acting member, with the swap marked. pacman-record records the whole run to
run.mcap; the velocities, the acting members and the plot are read back from that recording.

The jobs, one module each: the script and the offline oracle (demo_tasks.py), the child processes
(demo_processes.py), the graph driven over DDS (demo_drive.py), the recording read back (demo_recording.py),
and the table, plot and demo.json (demo_report.py); this module runs them in order.

Exit code 0 only when every task ran and every node shut down cleanly.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np

from pacman_ros.committee.directory import checkpoint_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.nodes.qos import OBSERVATION_TOPIC
from pacman_ros.tools.demo_drive import GRAPH_TIMEOUT_S, drive
from pacman_ros.tools.demo_processes import ToolProcess
from pacman_ros.tools.demo_recording import read_recording
from pacman_ros.tools.demo_report import plot, table, write_json
from pacman_ros.tools.demo_tasks import TaskRun, oracle, script
from pacman_ros.tools.launch_plan import read_params_file
from pacman_ros.tools.record import FIRST, READY

DEFAULT_PARAMS = "params/halfcheetah_vel.yaml"
# The step at which the swap is asked for: the answer comes some way into the 200-step episode. Lock-step
# runs at 1,000+ steps/s, and on a busy 2-core machine the answer has come up to 113 steps later.
SWAP_STEP = 50


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pacman-demo", description=__doc__.split("\n\n")[0])
    p.add_argument("--params", default=DEFAULT_PARAMS, help=f"graph parameter file (default {DEFAULT_PARAMS})")
    p.add_argument("--out", default="out/demo", help="folder for the table, JSON, plot and launch log")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    params = Path(args.params)
    out = Path(args.out)
    try:
        committee = Path(read_params_file(params)["/**"]["committee"])
        manifest = load_manifest(committee)
    except (OSError, KeyError, ValueError) as err:
        print(f"pacman-demo: cannot use {params}: {err}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)

    def log(text: str) -> None:
        print(f"[pacman-demo] {text}", file=sys.stderr, flush=True)

    runs = [TaskRun(t) for t in script(manifest)]
    log(f"committee {committee}: K={manifest.k}, epsilon={manifest.epsilon}, {len(runs)} scripted tasks")
    log("oracle: every member on every scripted task, offline")
    oracle(committee, runs)
    # The swap: the acting member of the second task gets a new checkpoint file during its episode.
    # The file is a copy of its own weights under another name, so the control must not
    # flinch; a refused or slow swap would show in the plot as a gap or a jump.
    swap_task = 1 if len(runs) > 1 else 0
    swap_member = manifest.select(np.array([runs[swap_task].task.target])).member
    swap_file = (committee / "updates" / f"member_{swap_member}_v2.safetensors").resolve()
    swap_file.parent.mkdir(exist_ok=True)
    shutil.copyfile(checkpoint_path(committee, manifest.members[swap_member]), swap_file)

    recording = out / "run.mcap"
    log(f"recording the run: pacman-record --out {recording} (log: {out / 'record.log'})")
    recorder = ToolProcess(["pacman_ros.tools.record", "--out", str(recording)], out / "record.log")
    error = "" if recorder.wait_line(READY, GRAPH_TIMEOUT_S) else "pacman-record did not start (see record.log)"
    swap: dict = {"task": swap_task, "step": 0, "member": -1, "accepted": False, "reason": ""}
    code = -1
    if not error:
        log(f"starting the graph: pacman-launch {params} (log: {out / 'launch.log'})")
        graph = ToolProcess(["pacman_ros.tools.launch", str(params)], out / "launch.log")
        try:
            # The table and plot read each episode's velocities from the recording, and an episode lasts 0.2 s:
            # before the first one the recorder must hold the sim's observations, which flow from its start
            # (an idle clean clone's recording once missed the whole first episode).
            if not recorder.wait_line(f"{FIRST} /{OBSERVATION_TOPIC}", GRAPH_TIMEOUT_S):
                raise RuntimeError(f"pacman-record got no observation within {GRAPH_TIMEOUT_S:g} s (see record.log)")
            swap = drive(runs, (swap_task, SWAP_STEP), swap_file, log)
        except (RuntimeError, KeyboardInterrupt) as err:
            error = str(err) or type(err).__name__
        finally:
            code = graph.stop()
        log(f"graph shut down with exit code {code}")
    record_code = recorder.stop()
    if error or record_code != 0:
        print(f"pacman-demo: {error or f'pacman-record exited with code {record_code}'}", file=sys.stderr)
        return 1
    read_recording(recording, runs)
    for run in runs:
        if len(run.velocities) < run.length:  # a reliable writer drops what a starved reader has not taken
            log(
                f"the recording holds {len(run.velocities)} of the {run.length} steps of {run.task.task_id}'s "
                "episode: the recorder fell behind (a loaded machine); its table row and plot are partial"
            )
    print(table(runs))
    plot(runs, swap, out / "demo.png")
    write_json(out / "demo.json", runs, swap, code, recording)
    log(f"wrote {out / 'demo.png'} and {out / 'demo.json'}")
    complete = all(r.length > 0 for r in runs) and swap["accepted"]
    return 0 if code == 0 and complete else 1


if __name__ == "__main__":
    sys.exit(main())
