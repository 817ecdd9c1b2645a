"""The document's guidance reproduces the plans of before the weather work, bit for bit.

best.json of the seed scenario for seeds 0-4, made before forecasts, truths, the pack and
the turn hysteresis existed. With the document's own heading blend (turn_hysteresis 0, the
only change to its results since) every plan is the same: forecasts, the ensemble kernel,
the pack (0 ohm) and the new channels changed nothing the planner computes.

The pins are SHA-256 digests of the plan, the file without its "generator" key (the
version that wrote it, which a release changes), written as the file is (``json.dumps``
with an indent of 2, the keys in the file's order, and a newline): every segment, the
seed, the planning flags and the metrics, each number to the bit (a JSON number reads back
as the float it was written from). They were taken from files whose whole SHA-256 were the
pins of version 0.1.0 (2ecf7ac3..., aef82a71..., c1be243a..., 51c1b159..., 377fda1f...).
"""

import hashlib
import json
import subprocess
import sys

import pytest

from aether_fdm import __version__

PLAN_SHA256 = {
    0: "ddd93d9f296c375d106b350c4fd101a4de39e74c9cb9308c3fc3f6dfb310fe57",
    1: "d7e6e7a97d0ed1d592c71d7f1466af402d3e5d0e6199c0eb1b99009247a34cff",
    2: "200e51f822bceddd34fbe13ea81e32b9fa3240006e9d31b886d64708ef93ad25",
    3: "03bf97d20cd787f60f2c70efabaf0b85e844dd1a56ad5e798ff11cf0164b2640",
    4: "7e1e6fa8df51936eb64e12980a4ea10622829c028950d82b06d7934592958166",
}


def plan_sha256(doc):
    """SHA-256 of a best.json document without its "generator" key, written as the file is."""
    plan = {key: value for key, value in doc.items() if key != "generator"}
    return hashlib.sha256((json.dumps(plan, indent=2) + "\n").encode()).hexdigest()


@pytest.fixture(scope="module")
def documents_guidance(tmp_path_factory):
    f = tmp_path_factory.mktemp("sc") / "seed.toml"
    f.write_text('base = "seed"\nname = "seed"\n[guidance]\nturn_hysteresis = { value = 0.0, unit = "deg" }\n')
    return f


@pytest.mark.slow  # an optimisation of the seed scenario in a subprocess
@pytest.mark.parametrize("seed", sorted(PLAN_SHA256))
def test_the_seed_scenarios_best_json_is_unchanged(documents_guidance, tmp_path, seed):
    out = tmp_path / "plan"
    r = subprocess.run(
        [sys.executable, "-m", "aether_fdm.optimize", "--scenario", str(documents_guidance), "--seed", str(seed),
         "--out", str(out), "--no-figures", "--quiet", "--eval-truths", "0"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    text = (out / "best.json").read_text()
    doc = json.loads(text)
    assert doc["generator"] == f"aether_fdm {__version__}"  # what a release changes, and nothing else
    assert plan_sha256(doc) == PLAN_SHA256[seed]
    assert text == json.dumps(doc, indent=2) + "\n"  # the file is the plan and its generator, as pinned


def test_the_pin_is_of_the_plan_and_not_of_the_version_that_wrote_it():
    doc = {"format": "aether-schedule/1", "segment_hours": 2.0, "seed": 0, "generator": "aether_fdm 0.1.0"}
    assert plan_sha256(doc) == plan_sha256({**doc, "generator": "aether_fdm 9.9.9"})
    assert plan_sha256(doc) != plan_sha256({**doc, "segment_hours": 2.0000000000000004})  # one bit of one number
    assert plan_sha256(doc) != plan_sha256(dict(reversed(doc.items())))  # and the file's order of keys
