"""The Balloon Learning Environment's wind VAE decoder ("offlineskies22") in numpy.

Google's balloon-learning-environment 1.0.1 (Apache-2.0) ships the decoder of a
variational autoencoder trained on reanalysis winds. Its jax/flax/tensorflow stack is
not needed: this module fetches the wheel from PyPI (``python -m aether_fdm.winds fetch``),
reads the decoder's weights from it and runs the decoder of ``generative/vae.py`` in numpy.

A sample is 48 h of wind on a 1000 km x 1000 km square, 10 pressure levels from 50 to
140 hPa (about 20.6 to 14 km); it has no latitude, season or local time.

Axes. The decoder's array is ``(axis 0, axis 1, pressure, time, uv)``. We read axis 0 as
south -> north and axis 1 as west -> east, uv as the velocity toward (east, north): the
decoder's own names and the weights agree on it, and it makes the field nondivergent.
BLE's simulator looks the array up the other way round (axis 0 = its x = east); see
:meth:`Decoder.decode_ne` for the evidence and what that changes.
"""

import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import msgpack
import numpy as np

from aether_fdm.errors import InputError

BLE_VERSION = "1.0.1"
WHEEL_NAME = f"balloon_learning_environment-{BLE_VERSION}-py3-none-any.whl"
# sha256sum of the PyPI file, measured once (the same digest PyPI lists for it).
WHEEL_SHA256 = "0a6c8f7fbb7d2744e02ebb3a769c308f016f69cac327dc1862236d099fcb27d2"
DECODER_MEMBER = "balloon_learning_environment/models/offlineskies22_decoder.msgpack"
FETCH_COMMAND = "python -m aether_fdm.winds fetch"

# FieldShape defaults and Decoder/WindFieldVAE sizes (generative/vae.py).
NUM_LATENTS = 64
HIDDEN_WIDTH = 1000
NUM_HIDDEN_LAYERS = 3
FLOW_FIELD_WIDTH = 7  # the stream function is decoded on 7 x 7 points ...
GRID_POINTS = 21  # ... and resized to (21 + 2) x (21 + 2) before differencing
NUM_PRESSURES = 10
NUM_TIMES = 9
HALF_WIDTH_M = 500e3  # latlng_displacement_km


def _frozen(values):
    values = np.asarray(values, dtype=float)
    values.setflags(write=False)
    return values


# The grid in our frame. BLE: time_grid_points, pressure_grid_points, latlng_grid_points.
TIME_H = _frozen(np.linspace(0.0, 48.0, NUM_TIMES))  # time since the sample's start, ascending [h]
PRESSURE_PA = _frozen(np.linspace(5000.0, 14000.0, NUM_PRESSURES))  # ascending: index 0 is the top [Pa]
NORTH_M = _frozen(np.linspace(-HALF_WIDTH_M, HALF_WIDTH_M, GRID_POINTS))  # our x, south to north [m]
EAST_M = _frozen(np.linspace(-HALF_WIDTH_M, HALF_WIDTH_M, GRID_POINTS))  # our y, west to east [m]


def cache_dir():
    """The folder that holds the weights.

    Returns
    -------
    pathlib.Path
        ``$AETHER_FDM_CACHE_DIR`` if set, else ``${XDG_CACHE_HOME:-~/.cache}/aether_fdm/weights``.
    """
    explicit = os.environ.get("AETHER_FDM_CACHE_DIR")
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base).expanduser() / "aether_fdm" / "weights"


def wheel_path(cache=None):
    """Where the BLE wheel lives in ``cache`` (default :func:`cache_dir`)."""
    return Path(cache if cache is not None else cache_dir()) / WHEEL_NAME


def file_sha256(path):
    """SHA-256 of a file, as 64 hex digits."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def fetch_weights(cache=None, force=False, log=print):
    """Put BLE's wheel, which holds the decoder's weights, into the cache.

    Downloads nothing when the cache already holds the wheel with the right SHA-256
    (unless ``force``); a file with a wrong digest is reported and replaced. The wheel
    comes from ``pip download`` into a temporary folder inside the cache, is checked
    against :data:`WHEEL_SHA256` and only then moved into place, so the cache never
    holds a partial or unverified file under the wheel's name.

    Parameters
    ----------
    cache : path-like, optional
        Cache folder (default :func:`cache_dir`); created if missing.
    force : bool
        Download again even if a valid wheel is present.
    log : callable
        Receives one line per event (``print`` by default).

    Returns
    -------
    pathlib.Path
        The wheel's path.

    Raises
    ------
    aether_fdm.errors.InputError
        pip failed, the download's digest is wrong, or the cache cannot be written.
    """
    target = wheel_path(cache)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the cache folder {target.parent}: {exc.strerror}") from None
    if target.is_file():
        found = file_sha256(target)
        if found == WHEEL_SHA256 and not force:
            log(f"{target}: already in the cache with the right SHA-256, nothing downloaded")
            return target
        if found != WHEEL_SHA256:
            log(f"{target}: SHA-256 {found[:16]}... is not the expected {WHEEL_SHA256[:16]}..., replacing it")
    try:
        download = Path(tempfile.mkdtemp(prefix=".download-", dir=target.parent))
    except OSError as exc:
        raise InputError(f"cannot write in the cache folder {target.parent}: {exc.strerror}") from None
    try:
        command = [sys.executable, "-m", "pip", "download", f"balloon-learning-environment=={BLE_VERSION}"]
        command += ["--no-deps", "--only-binary=:all:", "--disable-pip-version-check", "-d", str(download)]
        log(f"downloading {WHEEL_NAME} (35 MB) with pip")
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            lines = [line.strip() for line in (done.stderr or done.stdout).splitlines() if line.strip()]
            reason = lines[-1] if lines else "no output"
            raise InputError(f"pip download failed (exit {done.returncode}): {reason}")
        fetched = download / WHEEL_NAME
        if not fetched.is_file():
            raise InputError(f"pip download did not produce {WHEEL_NAME} in {download}")
        found = file_sha256(fetched)
        if found != WHEEL_SHA256:
            raise InputError(f"downloaded {WHEEL_NAME} has SHA-256 {found}, expected {WHEEL_SHA256}; not installed")
        os.replace(fetched, target)  # atomic: same folder, same file system
    except OSError as exc:
        raise InputError(f"cannot write {target}: {exc.strerror}") from None
    finally:
        shutil.rmtree(download, ignore_errors=True)
    log(f"fetched {target}")
    return target


def _read_flax_msgpack(blob):
    """The nested dict of arrays in a flax ``msgpack_serialize`` blob.

    flax.serialization writes numpy arrays as msgpack ext type 1 holding
    ``(shape, dtype name, raw bytes)``; nothing else in this file needs flax.
    """

    def ext_hook(code, data):
        if code != 1:
            raise ValueError(f"unexpected msgpack ext type {code}")
        shape, dtype, buffer = msgpack.unpackb(data)
        return np.frombuffer(buffer, dtype=np.dtype(dtype)).reshape(shape)

    return msgpack.unpackb(blob, ext_hook=ext_hook, raw=False)


@functools.lru_cache(maxsize=2)
def _load_cached(wheel, stamp):
    with zipfile.ZipFile(wheel) as archive:
        blob = archive.read(DECODER_MEMBER)
    params = _read_flax_msgpack(blob)["params"]
    layers = [params[f"Dense_{i}"] for i in range(NUM_HIDDEN_LAYERS + 1)]
    return Decoder(
        kernels=tuple(_frozen(layer["kernel"]) for layer in layers),
        biases=tuple(_frozen(layer["bias"]) for layer in layers),
    )


def load_decoder(cache=None):
    """The decoder with BLE's weights, read from the cached wheel once per process.

    Parameters
    ----------
    cache : path-like, optional
        Cache folder (default :func:`cache_dir`).

    Returns
    -------
    Decoder

    Raises
    ------
    aether_fdm.errors.InputError
        The wheel is missing or unreadable; the message names the fetch command.
    """
    wheel = wheel_path(cache).resolve()
    fetch = FETCH_COMMAND
    if cache is not None and wheel.parent != cache_dir().resolve():
        fetch += f" --cache-dir {wheel.parent}"
    if not wheel.is_file():
        raise InputError(f"the wind VAE weights are missing ({wheel}): run `{fetch}`")
    stat = wheel.stat()
    try:
        # The digest is checked by fetch; (size, mtime) notices a file replaced since then.
        return _load_cached(wheel, (stat.st_size, stat.st_mtime_ns))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, zlib.error) as exc:
        raise InputError(f"cannot read the wind VAE weights from {wheel} ({exc}): run `{fetch} --force`") from None


def sample_latent(rng):
    """A latent vector drawn as BLE draws it: z ~ N(0, 1), independent components.

    BLE (``env/generative_wind_field.py``, ``sample_field``) calls
    ``jax.random.normal(key, shape=(64,))``; the distribution is the same, the stream of
    numbers is numpy's, not jax's.

    Parameters
    ----------
    rng : numpy.random.Generator

    Returns
    -------
    numpy.ndarray
        Shape (64,) [-].
    """
    return rng.standard_normal(NUM_LATENTS)


def resize_linear_weights(size_in, size_out):
    """The matrix of ``jax.image.resize(..., method='linear')`` along one axis.

    jax (``jax/_src/image/scale.py``, ``compute_weight_mat``) samples at half-pixel
    centres, ``s = (i + 0.5) size_in / size_out - 0.5``, weights input pixel j by the
    triangle kernel ``max(0, 1 - |s - j| / k)`` with ``k = max(1, size_in / size_out)``
    (antialias, the default; ``k = 1`` when upsampling), and normalises each row to sum
    1, so samples beyond the outer pixel centres take the edge value.

    Parameters
    ----------
    size_in, size_out : int
        Number of pixels before and after [-].

    Returns
    -------
    numpy.ndarray
        Shape (size_out, size_in); ``resized = W @ image`` along that axis [-].
    """
    scale = size_out / size_in
    kernel_width = max(1.0, 1.0 / scale)
    sample = (np.arange(size_out) + 0.5) / scale - 0.5
    weights = np.maximum(0.0, 1.0 - np.abs(sample[:, None] - np.arange(size_in)[None, :]) / kernel_width)
    return weights / weights.sum(axis=1, keepdims=True)


def resize_linear(image, shape):
    """``jax.image.resize(image, shape, method='linear')`` in numpy.

    Parameters
    ----------
    image : array_like
        Any shape [any unit].
    shape : tuple of int
        Output shape, of the same rank; axes whose size is unchanged are left alone,
        as jax does.

    Returns
    -------
    numpy.ndarray
        The resized image [unit of ``image``].
    """
    out = np.asarray(image, dtype=float)
    if len(shape) != out.ndim:
        raise ValueError(f"shape {shape} has rank {len(shape)}, the image has rank {out.ndim}")
    for axis, size in enumerate(shape):
        if size != out.shape[axis]:
            weights = resize_linear_weights(out.shape[axis], size)
            out = np.moveaxis(np.tensordot(weights, out, axes=([1], [axis])), 0, axis)
    return out


# jax.image.resize (7, 7) -> (23, 23) then central differences on the interior 21 x 21 are
# linear maps of psi; composed once here: (21, 7) matrices per axis, (441, 49) per component.
_RESIZE = resize_linear_weights(FLOW_FIELD_WIDTH, GRID_POINTS + 2)
_DIFF_OF_RESIZED = (_RESIZE[2:] - _RESIZE[:-2]) / 2.0  # (psi[i + 1] - psi[i - 1]) / 2, i = 1..21
_INTERIOR_OF_RESIZED = _RESIZE[1:-1]  # psi[i], i = 1..21
_U_OF_PSI = _frozen(np.kron(_DIFF_OF_RESIZED, _INTERIOR_OF_RESIZED))  # u = d psi / d axis 0
_V_OF_PSI = _frozen(-np.kron(_INTERIOR_OF_RESIZED, _DIFF_OF_RESIZED))  # v = -d psi / d axis 1


@dataclass(frozen=True, eq=False)
class Decoder:
    """BLE's ``generative/vae.py`` ``Decoder`` with its learned weights, in numpy.

    Computes in float64 from the float32 weights. It equals jax's decoder run in float64
    to 2e-13 m/s; BLE runs it in float32, whose rounding leaves up to 1.3e-4 m/s (202
    latents, winds up to 50 m/s).

    Attributes
    ----------
    kernels : tuple of numpy.ndarray
        Dense_0..Dense_3 kernels, (64, 1000), (1000, 1000), (1000, 1000), (1000, 4410) [-].
    biases : tuple of numpy.ndarray
        Dense_0..Dense_3 biases, (1000,), (1000,), (1000,), (4410,) [-].
    """

    kernels: tuple
    biases: tuple

    def stream_function(self, latent):
        """The decoded stream function on the 7 x 7 grid, before resizing.

        Parameters
        ----------
        latent : array_like
            Shape (64,) or (B, 64) [-].

        Returns
        -------
        numpy.ndarray
            Shape ([B,] 7, 7, 90), BLE's layout: axes 0 and 1 as in :meth:`decode`,
            channel ``pressure_index * 9 + time_index`` [m/s x grid cell of 50 km].
        """
        z = np.asarray(latent, dtype=float)
        if z.shape[-1:] != (NUM_LATENTS,) or z.ndim > 2:
            raise ValueError(f"latent must have shape (64,) or (B, 64), got {z.shape}")
        # 3 x Dense(1000) + ReLU, then Dense(7 * 7 * 90); flax Dense is x @ kernel + bias.
        for kernel, bias in zip(self.kernels[:-1], self.biases[:-1]):
            z = np.maximum(z @ kernel + bias, 0.0)
        z = z @ self.kernels[-1] + self.biases[-1]
        # flow_fields = z.reshape((7, 7, 90)), C order as jnp.
        return z.reshape(z.shape[:-1] + (FLOW_FIELD_WIDTH, FLOW_FIELD_WIDTH, NUM_PRESSURES * NUM_TIMES))

    def decode(self, latent):
        """The wind of a latent vector on BLE's grid, in BLE's layout (BLE's ``Decoder.apply``).

        Parameters
        ----------
        latent : array_like
            Shape (64,) or (B, 64) [-].

        Returns
        -------
        numpy.ndarray
            Shape ([B,] 21, 21, 10, 9, 2), ``FieldShape.grid_shape``: (axis 0, axis 1,
            pressure :data:`PRESSURE_PA`, time :data:`TIME_H`, uv). Read as
            :meth:`decode_ne` explains, axis 0 is :data:`NORTH_M`, axis 1 :data:`EAST_M`,
            uv[0] = u toward east and uv[1] = v toward north [m/s].
        """
        psi = self.stream_function(latent)
        lead = psi.shape[:-3]
        psi = psi.reshape(lead + (FLOW_FIELD_WIDTH**2, NUM_PRESSURES * NUM_TIMES))
        # vae.py: jax.image.resize to (23, 23, 90), 'linear' (a 1-pixel border for the differences);
        # central differences in grid units (roll by -1 and +1, / 2) on the interior [1:-1, 1:-1],
        # the grid spacing absorbed in the learned scale of psi; u = dflow_dy (along axis 0),
        # v = -dflow_dx (along axis 1); each (21, 21, 90) -> (21, 21, 10, 9), stacked last.
        field = np.empty(lead + (GRID_POINTS**2, NUM_PRESSURES * NUM_TIMES, 2))
        field[..., 0] = _U_OF_PSI @ psi
        field[..., 1] = _V_OF_PSI @ psi
        return field.reshape(lead + (GRID_POINTS, GRID_POINTS, NUM_PRESSURES, NUM_TIMES, 2))

    def decode_ne(self, latent):
        """The wind of a latent vector in our frame: x north, y east, toward-components.

        ``north_mps[..., t, p, i, j] = decode(latent)[..., i, j, p, t, 1]`` and
        ``east_mps[..., t, p, i, j] = decode(latent)[..., i, j, p, t, 0]``: BLE's axis 0 is
        our x (north), axis 1 our y (east), u is east and v north. Evidence (BLE 1.0.1):

        - Components. u, v are the velocity toward +x and +y of BLE's frame, where x is
          east and y north: the balloon moves ``x += u dt, y += v dt``
          (``env/balloon/balloon.py``, step 1); ``utils/spherical_geometry.py`` takes the
          heading from north as ``atan2(x, y)``; ``env/features.py`` the heading to the
          station "from North, increases to the East" as ``atan2(-x, -y)``. The weights
          agree: uv[0] is the zonal wind of reanalysis data, std 8.8 m/s at 50 hPa
          against 0.9 m/s for uv[1] (200 samples, ``default_rng(0)``).
        - Horizontal axes. ``generative/vae.py`` calls the difference along axis 0
          ``dflow_dy`` and along axis 1 ``dflow_dx`` (u = dPsi/dy, v = -dPsi/dx: a
          nondivergent stream-function field with y on axis 0), and
          ``env/grid_based_wind_field.py`` labels its grid axes "Lats." and "Lngs.". The
          weights agree: at 50 hPa u changes along axis 0 twenty times faster than along
          axis 1 (rms 1.03 vs 0.05 m/s per 50 km), as zonal jets change with latitude.
          Both axes ascend, -500 -> 500 km (``FieldShape.latlng_grid_points``); that
          +500 km is north and east is BLE's convention, not testable from the weights.
        - Pressure ascends 5000 -> 14000 Pa and time 0 -> 48 h (``FieldShape``); the
          90 channels are ``pressure_index * 9 + time_index`` (C-order reshape).

        BLE's simulator disagrees on the horizontal axes: ``GridBasedWindField`` passes
        ``point[:, 0] = x_km`` (east) to ``scipy.interpolate.interpn`` for axis 0. In that
        reading the same numbers become a field whose divergence is 3.7 times its
        vorticity (rms), with zonal wind varying along east-west: BLE's balloons fly the
        winds returned here with positions mirrored about the north-east diagonal (the
        wind at 100 km north, 0 east is what BLE uses at 100 km east, 0 north).

        Parameters
        ----------
        latent : array_like
            Shape (64,) or (B, 64) [-].

        Returns
        -------
        north_mps, east_mps : numpy.ndarray
            Each of shape ([B,] 9, 10, 21, 21): (time :data:`TIME_H`, pressure
            :data:`PRESSURE_PA`, x :data:`NORTH_M`, y :data:`EAST_M`); the velocity the
            air moves toward north and toward east [m/s].
        """
        field = self.decode(latent)
        n = field.ndim
        # (..., north, east, pressure, time, uv) -> (..., time, pressure, north, east, uv)
        ours = np.moveaxis(field, (n - 3, n - 2), (n - 4, n - 5))
        return np.ascontiguousarray(ours[..., 1]), np.ascontiguousarray(ours[..., 0])
