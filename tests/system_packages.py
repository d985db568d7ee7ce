# SPDX-License-Identifier: Apache-2.0
"""Tests that need a system package (Chromium, ffmpeg, an offscreen GL): skipped where it is
missing, with what to install, except where CI asks for them (``WBC_REQUIRE_BROWSER=1``,
``WBC_REQUIRE_VIDEO=1``, set by ``.ci/run``, which installs them): there a missing package is a
failure, so a green CI cannot hide a missing install step."""

from __future__ import annotations

import os
import shutil

import pytest


def require_or_skip(missing: str | None, switch: str) -> None:
    """Skip the calling test because of ``missing`` (what is absent and how to install it),
    or fail it if the environment variable ``switch`` is ``1``. Does nothing if ``missing`` is
    ``None``."""
    if missing is None:
        return
    if os.environ.get(switch) == "1":
        pytest.fail(f"{missing} ({switch}=1 requires it here)")
    pytest.skip(missing)


def missing_ffmpeg() -> str | None:
    """What of ffmpeg is missing (``--video`` encodes with ffmpeg, the tests read it back with
    ffprobe), or ``None``."""
    absent = [tool for tool in ("ffmpeg", "ffprobe") if shutil.which(tool) is None]
    if not absent:
        return None
    return f"{' and '.join(absent)} not found; install it with: apt-get install ffmpeg (Debian)"


def missing_offscreen_gl() -> str | None:
    """Why MuJoCo cannot render offscreen here, or ``None``."""
    import wbc.sim  # noqa: F401, I001  (first: it sets MUJOCO_GL=egl where none is chosen)
    import mujoco

    try:
        model = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
        mujoco.Renderer(model, height=8, width=8).close()
    except Exception as exc:  # noqa: BLE001 - the GL backends raise different types
        return (f"MuJoCo cannot render offscreen (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}:"
                f" {exc}); install it with: apt-get install libegl-mesa0 libgl1-mesa-dri (Debian)")
    return None
