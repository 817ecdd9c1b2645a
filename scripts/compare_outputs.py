"""Do the commands write the same outputs as before a change? (A refactoring's check.)

``--run DIR`` runs the reference set of commands into DIR: optimize (seed, --seed 0),
simulate and a 2 h fly (with its tlog) and validate of that plan, optimize zephyr-class
(--seed 1) and simulate its plan for 2 days; each command's printed report is kept as
``<name>.txt``. ``--compare A B`` compares two such folders file by file and prints what
differs, after setting aside what a clock decides: wall times and real-time factors (in
the reports and metrics.json), the staging folder's name, the tlog's Unix time stamps
(packets compared message by message without their time fields) and figure 1, whose title
carries the optimisation's wall time. Exit status 1 when anything else differs.

Usage, e.g. around a refactoring::

    git stash; python scripts/compare_outputs.py --run /tmp/before; git stash pop
    python scripts/compare_outputs.py --run /tmp/after
    python scripts/compare_outputs.py --compare /tmp/before /tmp/after
"""

import argparse
import filecmp
import json
import os
import re
import subprocess
import sys

COMMANDS = (
    ("opt", ["optimize", "--seed", "0", "--out", "opt"]),
    ("sim", ["simulate", "--schedule", "opt/best.json", "--out", "sim"]),
    ("fly", ["fly", "--schedule", "opt/best.json", "--hours", "2", "--out", "fly"]),
    ("val", ["validate", "--schedule", "opt/best.json", "--hours", "2", "--out", "val"]),
    ("optz", ["optimize", "--scenario", "zephyr-class", "--seed", "1", "--out", "optz"]),
    ("simz", ["simulate", "--schedule", "optz/best.json", "--out", "simz", "--days", "2"]),
)
CLOCK = re.compile(r"\d+\.\d+ s|\d+x real time")  # wall times and real-time factors in the reports
CLOCK_KEYS = ("wall_s", "real_time_factor")


def run(folder):
    os.makedirs(folder, exist_ok=False)
    for name, args in COMMANDS:
        with open(os.path.join(folder, f"{name}.txt"), "w") as out:
            r = subprocess.run([sys.executable, "-m", "aether_fdm." + args[0], *args[1:]], cwd=folder, stdout=out,
                               stderr=subprocess.STDOUT)  # fmt: skip
        print(f"{name}: exit {r.returncode}")


def tlog_messages(path):
    """The tlog's messages as text, without their time fields."""
    from pymavlink.dialects.v20 import common

    data, i, out = open(path, "rb").read(), 0, []
    mav = common.MAVLink(None)
    while i < len(data):
        packet = data[i + 8 :]
        n = packet[1] + (12 + (13 if packet[2] & 1 else 0) if packet[0] == 0xFD else 8)
        fields = mav.decode(bytearray(packet[:n])).to_dict()
        out.append(repr({k: v for k, v in fields.items() if k not in ("time_usec", "time_unix_usec")}))
        i += 8 + n
    return out


def json_without_clock(path):
    def walk(x):
        if isinstance(x, dict):
            return {k: walk(v) for k, v in x.items() if k not in CLOCK_KEYS}
        if isinstance(x, list):
            return [walk(v) for v in x]
        return re.sub(r"\.aether-staging-[^/]+/", "", x) if isinstance(x, str) else x

    return walk(json.load(open(path)))


def compare(a, b):
    differences = 0
    for root, _, files in os.walk(a):
        for name in sorted(files):
            pa = os.path.join(root, name)
            pb = os.path.join(b, os.path.relpath(pa, a))
            if not os.path.exists(pb):
                print(f"only in {a}: {os.path.relpath(pa, a)}")
                differences += 1
                continue
            if filecmp.cmp(pa, pb, shallow=False):
                continue
            if name == "fig1_convergence.png":
                print(f"clock only (title): {os.path.relpath(pa, a)}")
                continue
            if name.endswith(".tlog"):
                same = tlog_messages(pa) == tlog_messages(pb)
            elif name.endswith(".json"):
                same = json_without_clock(pa) == json_without_clock(pb)
            elif name.endswith(".txt"):
                same = CLOCK.sub("T", open(pa).read()) == CLOCK.sub("T", open(pb).read())
            else:
                same = False
            print(f"{'clock only' if same else 'DIFFERENT'}: {os.path.relpath(pa, a)}")
            differences += not same
    print(f"{differences} files differ beyond the clock")
    return 1 if differences else 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--run", metavar="DIR", help="run the reference commands into DIR (must not exist)")
    g.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two folders written by --run")
    args = p.parse_args()
    if args.run:
        run(args.run)
        return 0
    return compare(*args.compare)


if __name__ == "__main__":
    sys.exit(main())
