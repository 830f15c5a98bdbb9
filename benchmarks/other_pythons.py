"""The default FMUs under other minor versions of Python than the build's, in a C host.

For each of pyenv's Python 3.10, 3.12 and 3.13 (``--versions``): a venv with numpy (from PyPI),
then every default FMU in the C host of tests/hosts from a bare environment with that venv's
python3 first on PATH and ``SUSPENSION_FMU_PYTHON`` naming it, against the FMU's cross-check
reference. Prints, per version, numpy's version, how many FMUs matched within 1e-9 of each
output's peak and the worst error. Figures are printed, not asserted.

    .venv/bin/python benchmarks/other_pythons.py [--versions 3.10 3.12 3.13]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPOSITORY = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPOSITORY / "tests"))

from conftest import BARE, FMUS, MODELS, compile_c, cross_check_plan, run_host  # noqa: E402
from cosim import __version__  # noqa: E402
from cosim.export.cross_check import folder  # noqa: E402


def venv_with_numpy(version: str, root: Path) -> Path:
    base = sorted((Path.home() / ".pyenv" / "versions").glob(f"{version}.*/bin/python3"))
    if not base:
        raise SystemExit(f"no pyenv Python {version}")
    subprocess.run([str(base[-1]), "-m", "venv", str(root)], check=True, capture_output=True)
    subprocess.run([str(root / "bin" / "pip"), "install", "--quiet", "--disable-pip-version-check", "numpy"],
                   check=True, capture_output=True)
    return root / "bin" / "python3"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--versions", nargs="+", default=["3.10", "3.12", "3.13"])
    arguments = parser.parse_args()
    print(f"{'Python':8s} {'numpy':8s} {'FMUs within 1e-9':>17s} {'worst error of the peak':>24s}")
    with tempfile.TemporaryDirectory(prefix="other_pythons_") as work:
        work = Path(work)
        host = compile_c(REPOSITORY / "tests" / "hosts" / "fmi_host.c", work / "fmi_host", "-ldl", "-lz", "-lm")
        for version in arguments.versions:
            python = venv_with_numpy(version, work / f"venv{version}")
            numpy_version = subprocess.run([str(python), "-c", "import numpy; print(numpy.__version__)"],
                                           capture_output=True, text=True).stdout.strip()
            environment = {**BARE, "PATH": f"{python.parent}:/usr/bin:/bin", "SUSPENSION_FMU_PYTHON": str(python)}
            passed, worst = 0, 0.0
            for model in MODELS:
                plan, expected, _ = cross_check_plan(model, folder(FMUS / "cross-check", model, __version__)
                                                     / f"{model}.fmu")
                (work / model).mkdir(exist_ok=True)
                done, result = run_host(host, plan, work / model, environment)
                if done.returncode:
                    print(f"  {version} {model}: {done.stderr.strip()[:300]}")
                    continue
                scale = np.maximum(np.max(np.abs(expected), axis=0), 1e-12)
                error = float(np.max(np.max(np.abs(result - expected), axis=0) / scale))
                worst, passed = max(worst, error), passed + (error < 1e-9)
            print(f"{version:8s} {numpy_version:8s} {passed:>9d} of {len(MODELS)} {worst:24.2e}")


if __name__ == "__main__":
    main()
