"""Run the Khronos glTF validator (npm package ``gltf-validator``) on files, from Python tests.

    from tests.gltf_validator import validate_gltf, validate_many, validator_skip_reason
    report = validate_gltf("Ant.glb")        # the validator's report as a dict
    report["issues"]["numErrors"]            # must be 0 for every file we write

``bash scripts/setup-test.sh`` installs the package under ``.venv/node`` (``GLTF_VALIDATOR_DIR`` points
elsewhere).  Many files go through ONE node process (:func:`validate_many`): starting node and the
validator costs about a second, validating a file a few milliseconds.  Tests call
:func:`validator_skip_reason` and skip with it only where Node or the package is unavailable.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]

_SCRIPT = r"""
const fs = require('fs');
const path = require('path');
const validator = require(process.env.GLTF_VALIDATOR_PACKAGE);
const files = JSON.parse(fs.readFileSync(0, 'utf8'));
(async () => {
  const out = {};
  for (const file of files) {
    try {
      const data = new Uint8Array(fs.readFileSync(file));
      out[file] = await validator.validateBytes(data, {
        uri: path.basename(file),
        maxIssues: 200,
        externalResourceFunction: (uri) => new Promise((resolve, reject) => {
          fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)),
                      (err, d) => err ? reject(err.toString()) : resolve(new Uint8Array(d)));
        }),
      });
    } catch (e) {
      out[file] = {fatal: String(e), issues: {numErrors: 1, numWarnings: 0, messages: [{code: 'FATAL', message: String(e), severity: 0}]}};
    }
  }
  process.stdout.write(JSON.stringify(out));
})();
"""


def validator_dir() -> Path:
    """Where the ``gltf-validator`` package is installed (its folder holding package.json)."""
    env = os.environ.get("GLTF_VALIDATOR_DIR")
    if env:
        return Path(env)
    return REPO_ROOT / ".venv" / "node" / "node_modules" / "gltf-validator"


def validator_skip_reason() -> str | None:
    """Why the validator cannot run here (no node, or the package is missing), else None."""
    if shutil.which("node") is None:
        return "Node.js is not installed (scripts/setup-test.sh installs it with the glTF validator)"
    if not (validator_dir() / "package.json").is_file():
        return f"the glTF validator is not installed at {validator_dir()} (run scripts/setup-test.sh)"
    return None


def validate_many(paths: list[str | os.PathLike], timeout: float = 300.0) -> dict[str, dict]:
    """The validator's report for each file (keyed by the path as given), from one node process."""
    reason = validator_skip_reason()
    if reason:
        raise RuntimeError(reason)
    names = [os.fspath(p) for p in paths]
    absolute = [os.path.abspath(n) for n in names]
    env = dict(os.environ, GLTF_VALIDATOR_PACKAGE=str(validator_dir().resolve()))
    proc = subprocess.run(["node", "-e", _SCRIPT], input=json.dumps(absolute), env=env,
                          capture_output=True, text=True, timeout=timeout, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"the glTF validator failed (exit {proc.returncode}): {proc.stderr.strip()[-2000:]}")
    out = json.loads(proc.stdout)
    return {name: out[a] for name, a in zip(names, absolute)}


def validate_gltf(path: str | os.PathLike) -> dict:
    """The validator's report (a dict; ``report["issues"]["numErrors"]``) for one .glb or .gltf file."""
    return validate_many([path])[os.fspath(path)]


def errors_of(report: dict) -> list[str]:
    """The error messages of a report, one line each (code, pointer, message), for assertion messages."""
    return [f"{m.get('code')} {m.get('pointer', '')}: {m.get('message')}"
            for m in report.get("issues", {}).get("messages", []) if m.get("severity") == 0]
