"""What the module's tests share: the repository's assets and the command line built beside
the module (PROBEDEFORM_BUILD), run as a subprocess for the results to compare with."""
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("PROBEDEFORM_BUILD", ROOT / "build"))
CLI = BUILD / "src" / "probedeform"
ASSETS = ROOT / "assets"
RIGS = ASSETS / "rigs"


def cli(*args):
    """Runs the command line; returns (status, stderr)."""
    done = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)
    return done.returncode, done.stderr


def cli_deform(rig, source, output, frame, backend, *options):
    """probedeform deform RIG SOURCE -o OUTPUT --frame FRAME --backend BACKEND --quiet OPTIONS..."""
    status, err = cli("deform", rig, source, "-o", output, "--frame", frame, "--backend", backend, "--quiet", *options)
    assert status == 0, err
