"""Test-wide settings: headless MuJoCo rendering, one torch thread (CI has 2 cores)."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")

import torch  # noqa: E402

torch.set_num_threads(1)


import re  # noqa: E402

import pytest  # noqa: E402


@pytest.fixture
def refused(capsys):
    """``refused(main, argv, pattern)``: ``main(argv)`` ends with exit status 2 and one line on stderr matching
    ``pattern``, no traceback (:func:`nico_shake_env.cli.refuses_bad_input`); returns the line."""

    def check(main, argv, pattern):
        capsys.readouterr()
        with pytest.raises(SystemExit) as exit_:
            main(argv)
        err = capsys.readouterr().err
        assert exit_.value.code == 2, f"exit status {exit_.value.code}, stderr {err!r}"
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert re.search(pattern, err), f"{pattern!r} not in {err!r}"
        return err

    return check
