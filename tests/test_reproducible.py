"""The document's guidance reproduces the plans of before the weather work, bit for bit.

best.json of the seed scenario for seeds 0-4, made before forecasts, truths, the pack and
the turn hysteresis existed (SHA-256 of the files written then). With the document's own
heading blend (turn_hysteresis 0, the only change to its results since) every file is
the same byte for byte: forecasts, the ensemble kernel, the pack (0 ohm) and the new
channels changed nothing the planner computes.
"""

import hashlib
import subprocess
import sys

import pytest

BEFORE = {
    0: "2ecf7ac34a45e768d1c15201e8d29f0d38b6b14094379969fb1fc5250f7d0d00",
    1: "aef82a711dce079dd014b71679bbb98a3ddc37b3e2b195e0fe6a8e8f376e0259",
    2: "c1be243a463c824e50e6f27c2f6362be76a3cf2c88fb0aacaa574b590135470d",
    3: "51c1b15973de43580293846f3dcfad9571d77281e6f0b639b023ade19eaf79e4",
    4: "377fda1faa73beae6d75dcf649caff7fb84d6bc8b8b0e0d019a49af6f080187b",
}


@pytest.fixture(scope="module")
def documents_guidance(tmp_path_factory):
    f = tmp_path_factory.mktemp("sc") / "seed.toml"
    f.write_text('base = "seed"\nname = "seed"\n[guidance]\nturn_hysteresis = { value = 0.0, unit = "deg" }\n')
    return f


@pytest.mark.parametrize("seed", sorted(BEFORE))
def test_the_seed_scenarios_best_json_is_unchanged(documents_guidance, tmp_path, seed):
    out = tmp_path / "plan"
    r = subprocess.run(
        [sys.executable, "-m", "aether_fdm.optimize", "--scenario", str(documents_guidance), "--seed", str(seed),
         "--out", str(out), "--no-figures", "--quiet", "--eval-truths", "0"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert hashlib.sha256((out / "best.json").read_bytes()).hexdigest() == BEFORE[seed]
