"""The built wheel (not the editable checkout) holds everything an episode needs, noise clips and the canonical
data included.

Builds and installs the project offline (``pip install --no-deps --no-build-isolation --target``, hatchling
from the ``dev`` extra) into a temporary folder, then runs one episode in a fresh interpreter started in an
empty folder, with the install folder on ``PYTHONPATH`` (it comes before the venv's editable ``.pth`` entry).
The packages must come from the install folder, and an audit hook records every file Python opens: none may
lie in the checkout (outside its venv), so a data file missing from the wheel cannot be found by accident.
(libsndfile and MuJoCo open files in C, unseen by the hook; their paths come from the checked package folder.)
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DATA = (  # the non-Python files an episode reads (globs, relative to the install folder)
    "nico_shake_env/assets/nico_arm/scene.xml",
    "nico_shake_env/assets/nico_arm/robot.xml",
    "nico_shake_env/assets/nico_robot/*.json",
    "nico_shake_env/assets/audio/hrir_kemar.npz",
    "nico_shake_env/assets/audio/office_rirs.npz",
    "nico_shake_env/assets/noise/*.flac",
    "classifiers/checkpoints/default.pt",
    "classifiers/checkpoints/noisy-room.pt",
    *(f"nico_shake_env/canonical/{task}/{split}/{name}" for task in ("NicoShake-v1", "NicoShakeNoisyRoom-v0")
      for split in ("agent-train", "validation", "benchmark")
      for name in ("dataset.json", "manifest.csv", "embeddings/*.npz", "embeddings/*.json")),
    "nico_shake_env/canonical/index.json",
)

EPISODE = r"""
import os
import sys
from pathlib import Path

site, checkout = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
venv = Path(sys.prefix).resolve()
from_checkout = set()


def audit(event, args):
    if event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
        path = Path(os.fsdecode(args[0])).resolve()
        if path.is_relative_to(checkout) and not path.is_relative_to(venv):
            from_checkout.add(str(path))


sys.addaudithook(audit)

import gymnasium as gym

import classifiers
import nico_shake_env
import policies

for module in (nico_shake_env, classifiers, policies):
    assert Path(module.__file__).resolve().is_relative_to(site), f"{module.__name__} from {module.__file__}"

env = gym.make("NicoShake-v1", noise_gain=0.1)
obs, info = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(1)
env.close()
for env_id in ("NicoShake-v1", "NicoShakeHurried-v0", "NicoShakeNoisyRoom-v0"):  # with no arguments: the simulator
    env = gym.make(env_id)
    env.reset(seed=0)
    env.close()
env = gym.make("NicoShakeHurried-v0", backend="replay")  # the quiet task's canonical data, from the wheel
env.reset(seed=0)
*_, info = env.step(1)
assert 0.01 < info["cost_per_second"] < 0.2, info
env.close()
env = gym.make("NicoShakeNoisyRoom-v0", backend="replay")  # its own canonical data and core, from the wheel
_, info = env.reset(seed=0)
assert 0 < info["noise_gain"] < 0.2 and info["room_level_dbfs"] < -30, info
env.close()
env = gym.make("NicoShake-v1", backend="replay")  # the canonical agent-train data, from the wheel
env.reset(seed=0)
*_, info = env.step(1)
env.close()
assert Path(env.unwrapped.backend.dataset.root).resolve().is_relative_to(site), env.unwrapped.backend.dataset.root
assert not from_checkout, f"read from the checkout: {sorted(from_checkout)}"
print("EPISODE-OK", Path(nico_shake_env.__file__).resolve().parent, type(reward).__name__)
"""


def _run(args, **kwargs):
    done = subprocess.run(args, capture_output=True, text=True, timeout=300, **kwargs)
    if done.returncode:
        pytest.fail(f"{args[:4]} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-6000:]}")
    return done


def test_installed_wheel_runs_an_episode_outside_the_checkout(tmp_path):
    site, elsewhere = tmp_path / "site", tmp_path / "elsewhere"
    elsewhere.mkdir()
    if importlib.util.find_spec("hatchling") is None:
        pytest.fail("hatchling is not installed: pip install -e '.[dev]' (the dev extra holds it)")
    _run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation", "--no-index",
          "--disable-pip-version-check", "--no-compile", "--target", str(site), str(ROOT)], cwd=elsewhere)
    pkg = site / "nico_shake_env"
    missing = [name for name in PACKAGE_DATA if not list(site.glob(name))]
    assert not missing, f"not in the wheel: {missing}"
    assert not (site / "tests").exists() and not (site / "recordings").exists()  # the real recordings stay out
    assert not (site / "jobs").exists() and (pkg / "jobs" / "data.py").is_file() and (pkg / "evaluation").is_dir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSAFEPATH")}
    env.update(PYTHONPATH=str(site), MUJOCO_GL="osmesa", PYTHONNOUSERSITE="1")
    done = _run([sys.executable, "-c", EPISODE, str(site), str(ROOT)], cwd=elsewhere, env=env)
    assert f"EPISODE-OK {pkg.resolve()} " in done.stdout, done.stdout
