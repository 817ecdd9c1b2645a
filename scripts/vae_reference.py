"""Reference values of BLE's wind VAE decoder, computed with BLE's own jax/flax code.

tests/test_vae.py hard-codes what this prints. It runs BLE's ``generative/vae.py`` as
shipped in the wheel (not aether_fdm) with the wheel's weights, in float32 as BLE does.
Not run by CI; it needs jax and flax in a scratch environment, and Python 3.10:
on 3.11+ ``vae.py`` does not import (``field_shape: FieldShape = FieldShape()`` is a
mutable dataclass default there). The values in the tests came from

    python3.10 -m venv /tmp/jax310
    /tmp/jax310/bin/pip install "jax[cpu]==0.4.30" "flax==0.8.5" "numpy<2"
    /tmp/jax310/bin/python scripts/vae_reference.py "$(python -m aether_fdm.winds fetch --quiet)"
"""

import argparse
import sys
import types
import zipfile

import flax.serialization
import jax
import numpy as np

VAE_MEMBER = "balloon_learning_environment/generative/vae.py"
DECODER_MEMBER = "balloon_learning_environment/models/offlineskies22_decoder.msgpack"
# (axis 0, axis 1, pressure, time) indices of the BLE array printed for each latent.
POINTS = [(10, 10, 0, 0), (0, 20, 9, 8), (20, 0, 4, 3), (3, 17, 6, 5)]


def ble_vae_module(wheel):
    """BLE's vae.py from the wheel, as a module (the package's __init__ would import gym)."""
    with zipfile.ZipFile(wheel) as archive:
        source = archive.read(VAE_MEMBER).decode()
    module = types.ModuleType("ble_vae")
    sys.modules["ble_vae"] = module
    exec(compile(source, VAE_MEMBER, "exec"), module.__dict__)
    return module


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("wheel", help="balloon_learning_environment-1.0.1-py3-none-any.whl")
    args = parser.parse_args()
    vae = ble_vae_module(args.wheel)
    with zipfile.ZipFile(args.wheel) as archive:
        params = flax.serialization.msgpack_restore(archive.read(DECODER_MEMBER))
    decoder = vae.Decoder()  # as env/generative_wind_field.py: decoder.apply(params, latents)

    latents = {
        "zeros": np.zeros(64, np.float32),
        "rng0": np.random.default_rng(0).standard_normal(64).astype(np.float32),
    }
    print(f"# jax {jax.__version__}, flax {flax.__version__}, float32")
    for name, z in latents.items():
        field = np.asarray(decoder.apply(params, z))
        assert field.shape == (21, 21, 10, 9, 2), field.shape
        print(f"{name}: points (i0, i1, p, t) -> (u, v) [m/s]")
        for point in POINTS:
            u, v = field[point]
            print(f"    {point}: ({u:.6f}, {v:.6f}),")
        speed = np.hypot(field[..., 0], field[..., 1]).mean(axis=(0, 1, 3))
        print(f"{name}: mean speed per pressure level [m/s]: [{', '.join(f'{s:.5f}' for s in speed)}]")

    # jax.image.resize 'linear' on small images: an upsampling (the decoder's case) and a
    # downsampling (antialias, jax's default, widens the kernel).
    image = np.arange(12, dtype=np.float32).reshape(3, 4) ** 1.5
    for shape in [(5, 7), (2, 3)]:
        resized = np.asarray(jax.image.resize(image, shape, method="linear"))
        rows = ", ".join("[" + ", ".join(f"{x:.6f}" for x in row) + "]" for row in resized)
        print(f"resize arange(12).reshape(3, 4) ** 1.5 -> {shape}: [{rows}]")
    line = np.asarray(jax.image.resize(np.array([0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0], np.float32), (23,), "linear"))
    print(f"resize [0, 1, 0, 0, 2, 0, 0] -> (23,): [{', '.join(f'{x:.6f}' for x in line)}]")


if __name__ == "__main__":
    main()
