"""Where the time of the `ridelab run` command goes: a timeline of both of its processes.

    python benchmarks/profile_cli.py [--repeat 5] [ridelab run arguments ...]

Runs the seed study command (default: ``ridelab run``, figures included) in a
new process ``--repeat`` times, in empty folders, after one run that fills the
compiled-code cache.  The command is started through a small wrapper script
named ``ridelab`` (so the figure process is used exactly as under the console
script) that wraps the stages of ``ridelab.cli.run`` and of the painter with
time stamps; the painter is forked from the wrapped process, so its stages are
stamped too.  Prints, per stage, the median start and end in seconds from the
moment the command was launched, and the median wall time of the whole
command.  The wrapping adds a few microseconds per stage: nothing is measured
inside the hot loops.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time

import _common as C

WRAPPER = textwrap.dedent('''
    import functools, os, sys, time

    LOG = os.environ["RIDELAB_PROFILE_LOG"]

    def stamp(who, what, t0, t1):
        with open(LOG, "a") as f:
            f.write(f"{who}\\t{what}\\t{t0!r}\\t{t1!r}\\n")

    def wrap(mod, name, label):
        fn = getattr(mod, name)

        @functools.wraps(fn)
        def timed(*a, **k):
            t0 = time.time()
            try:
                return fn(*a, **k)
            finally:
                who = "main" if os.getpid() == MAIN else "painter"
                stamp(who, label, t0, time.time())
        setattr(mod, name, timed)

    if __name__ == "__main__":
        stamp("main", "python start + wrapper", float(os.environ["RIDELAB_PROFILE_T0"]),
              time.time())
        t = time.time()
        MAIN = os.getpid()
        import ridelab.cli as cli
        from ridelab import painter, plots, results, runner
        from ridelab.cli import explore, run
        stamp("main", "import ridelab.cli (numpy, click, ...)", t, time.time())
        wrap(painter, "warm_up", "warm-up: import matplotlib, first figure")
        wrap(plots, "spectral_curves", "spectral curves (frequency domain)")
        wrap(plots, "render_study_figures", "damper + road figures")
        wrap(plots, "write_figures", "sweep figures + writing the PNGs")
        wrap(runner, "run_study", "simulation (numba import, cache load, 48 runs)")
        wrap(results.Results, "write", "results.csv, results.mat, study.toml")
        wrap(explore, "write_outputs", "results.nc, pareto.csv")
        wrap(run, "_maybe_report", "report.html")
        wrap(run, "start_painter", "start the painter (fork)")
        sys.argv = ["ridelab"] + sys.argv[1:]
        try:
            cli.main()
        except SystemExit:
            pass
        t = time.time()
        import atexit
        atexit._run_exitfuncs()
        sys.stdout.flush()
        sys.stderr.flush()
        stamp("main", "exit (atexit, flush; then os._exit)", t, time.time())
        os._exit(0)
''')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args, rest = ap.parse_known_args(argv)
    cli_args = ["run"] + rest
    env = dict(os.environ)
    env["PYTHONPATH"] = str(C.SRC) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    with tempfile.TemporaryDirectory() as work:
        script = os.path.join(work, "ridelab")
        with open(script, "w") as f:
            f.write(WRAPPER)
        stages: dict[tuple[str, str], list[tuple[float, float]]] = {}
        order: list[tuple[str, str]] = []
        walls = []
        for i in range(args.repeat + 1):
            d = os.path.join(work, f"r{i}")
            os.mkdir(d)
            log = os.path.join(d, "log.tsv")
            t0 = time.time()
            env["RIDELAB_PROFILE_LOG"], env["RIDELAB_PROFILE_T0"] = log, repr(t0)
            p = subprocess.run([sys.executable, script, *cli_args], cwd=d, env=env,
                               capture_output=True, text=True, timeout=600)
            wall = time.time() - t0
            if p.returncode != 0:
                print(p.stderr[-2000:], file=sys.stderr)
                return 1
            if i == 0:
                continue   # fills the Numba cache of anything the command compiles
            walls.append(wall)
            with open(log) as f:
                for line in f:
                    who, what, a, b = line.rstrip("\n").split("\t")
                    key = (who, what)
                    if key not in stages:
                        stages[key] = []
                        order.append(key)
                    stages[key].append((float(a) - t0, float(b) - t0))
    with open("/proc/loadavg") if os.path.exists("/proc/loadavg") else open(os.devnull) as f:
        load = f.read().split()[:1]
    print(f"`ridelab {' '.join(cli_args)}`: median of {args.repeat} runs, seconds from launch"
          f" (load average {load[0] if load else '?'})")
    print(f"{'process':8} {'stage':50} {'start':>6} {'end':>6} {'takes':>6}")
    rows = []
    for key in order:
        s = statistics.median(a for a, _ in stages[key])
        e = statistics.median(b for _, b in stages[key])
        rows.append((s, key, e))
    for s, (who, what), e in sorted(rows):
        print(f"{who:8} {what:50} {s:6.2f} {e:6.2f} {e - s:6.2f}")
    print(f"{'':8} {'whole command (wall)':50} {'':6} {statistics.median(walls):6.2f}"
          f"   (best {min(walls):.2f}, worst {max(walls):.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
