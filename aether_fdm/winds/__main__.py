"""``python -m aether_fdm.winds fetch``: put the wind VAE's weights into the cache."""

import sys

from aether_fdm.io.cli import make_parser, run
from aether_fdm.winds import vae

EXAMPLES = f"""
examples:
  python -m aether_fdm.winds fetch
  python -m aether_fdm.winds fetch --cache-dir /data/aether-weights --quiet
  AETHER_FDM_CACHE_DIR=/data/aether-weights python -m aether_fdm.winds fetch --force

fetch downloads balloon-learning-environment {vae.BLE_VERSION} (35 MB wheel, Apache-2.0) with
pip into the cache, checks its SHA-256 and prints its path; the wind VAE's decoder
weights are read from that wheel. A wheel already cached with the right digest is kept
and nothing is downloaded; one with a wrong digest is replaced.
default cache: $AETHER_FDM_CACHE_DIR, else ${{XDG_CACHE_HOME:-~/.cache}}/aether_fdm/weights
exit status: 0 the weights are in place, 2 they could not be fetched (one-line error).
"""


def parser():
    p = make_parser("python -m aether_fdm.winds", "Wind-field data the models need.", EXAMPLES)
    commands = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    fetch = commands.add_parser(
        "fetch",
        help="download and verify the BLE wind VAE weights",
        description="Download and verify the BLE wind VAE weights.",
        epilog=EXAMPLES,
        formatter_class=p.formatter_class,
    )
    fetch.add_argument("--cache-dir", metavar="DIR", help="cache folder (default: see below)")
    fetch.add_argument("--force", action="store_true", help="download again even if a valid wheel is cached")
    fetch.add_argument("--quiet", action="store_true", help="print only the path")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    log = (lambda line: None) if args.quiet else (lambda line: print(line, file=sys.stderr))
    path = vae.fetch_weights(cache=args.cache_dir, force=args.force, log=log)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))
