"""The installed wheel carries its own libraries: the extension module, and whatever it loads when
``import generalist`` runs and an env of every task steps (and renders), resolve to files of the
installed wheel (``generalist.libs/``, put there by ``auditwheel repair``), or to glibc and the two
C++ runtime libraries every manylinux policy takes from the system — never to the system's
MuJoCo, Box2D or any other library of the -dev packages the Rust build links; and, as root, the
same process still runs with the system's copies of those libraries covered by empty files in a
private mount namespace, as on a machine without the -dev packages.

Run by ``cargo xtask wheel --check`` (which sets GENERALIST_WHEEL_CHECK=1) on the repaired wheel
installed into a fresh venv, after checking that the same tests fail on the unrepaired wheel;
skipped otherwise: a development install (``pip install ./crates/python``, ``cargo xtask test``)
links the system's libraries, as it is meant to.
"""
from __future__ import annotations

import glob
import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path
from typing import Dict, List, Set

import pytest

pytestmark = pytest.mark.skipif(
    os.environ.get("GENERALIST_WHEEL_CHECK") != "1",
    reason="checks a repaired wheel installed into a fresh venv: run `cargo xtask wheel --check` "
    "(or set GENERALIST_WHEEL_CHECK=1 where such a wheel is installed)",
)

# glibc's libraries, the vDSO, and libstdc++/libgcc_s: what every manylinux policy lets a wheel
# take from the system (auditwheel grafts everything else).
FROM_THE_SYSTEM = {
    "linux-vdso.so.1",
    "ld-linux-x86-64.so.2",
    "libc.so.6",
    "libm.so.6",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
    "libutil.so.1",
    "libresolv.so.2",
    "libstdc++.so.6",
    "libgcc_s.so.1",
}

SO = re.compile(r"\.so(\.[0-9.]+)?$")

# What the probe process imports before `generalist`: the interpreter's own extension modules
# and numpy's and gymnasium's libraries are theirs, not the wheel's.
PROBE = r"""
import ctypes, json, os, pickle, signal, sys, threading, warnings
import numpy, gymnasium

def mapped():
    files = set()
    with open("/proc/self/maps") as f:
        for line in f:
            parts = line.split(None, 5)
            if len(parts) == 6:
                path = parts[5].strip().removesuffix(" (deleted)")
                if path.startswith("/"):
                    files.add(os.path.realpath(path))
    return files

before = mapped()
import generalist
for task in generalist.tasks():
    env = generalist.make(task)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()
stepped = mapped()
rendered = None
if "--render" in sys.argv:
    try:
        env = generalist.make("ant", render_mode="rgb_array", render_size=(64, 48))
        env.reset(seed=0)
        frame = env.render()
        env.close()
        rendered = list(frame.shape)
    except generalist.Error as e:
        rendered = "no EGL driver: " + str(e)
print(json.dumps({
    "before": sorted(before),
    "stepped": sorted(stepped),
    "rendered": rendered,
    "after_render": sorted(mapped()),
    "module": os.path.realpath(generalist._native.__file__),
}))
"""


def wheel_files() -> Set[str]:
    """Every file the installed `generalist` distribution put down (its RECORD)."""
    dist = importlib.metadata.distribution("generalist")
    return {os.path.realpath(str(dist.locate_file(f))) for f in dist.files or []}


def bundled() -> List[Path]:
    """The shared libraries inside the installed wheel, besides the extension module."""
    return [Path(f) for f in wheel_files() if SO.search(f) and "_native" not in Path(f).name]


def stem(name: str) -> str:
    """`libmujoco` of `libmujoco.so.2.2.2` and of auditwheel's `libmujoco-1a2b3c4d.so.2.2.2`."""
    base = name.split(".so", 1)[0]
    return re.sub(r"-[0-9a-f]{8}$", "", base)


# Where a system's copies of the bundled libraries would be (Debian's multiarch directory first).
LIB_DIRS = ["/usr/lib/x86_64-linux-gnu", "/lib/x86_64-linux-gnu", "/usr/lib64", "/usr/lib",
            "/usr/local/lib"]


def clean_env() -> Dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("LD_LIBRARY_PATH", "LD_PRELOAD")}


@pytest.fixture(scope="module")
def probe() -> Dict[str, object]:
    out = subprocess.run(
        [sys.executable, "-c", PROBE, "--render"],
        capture_output=True,
        text=True,
        timeout=600,
        env=clean_env(),
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_generalist_is_imported_from_the_installed_wheel(probe):
    assert probe["module"] in wheel_files(), (
        f"`import generalist` found {probe['module']}, not the installed wheel's module"
    )


def test_every_library_the_extension_needs_resolves_inside_the_wheel(probe):
    """`ldd` of the extension module: its whole closure of needed libraries."""
    out = subprocess.run(["ldd", str(probe["module"])], capture_output=True, text=True, check=True)
    inside = wheel_files()
    outside = []
    for line in out.stdout.splitlines():
        line = line.strip()
        m = re.match(r"(\S+)(?: => (\S+))?", line)
        if not m:
            continue
        name, path = m.group(1), m.group(2) or m.group(1)
        if path == "not":
            outside.append(f"{name}: not found")
            continue
        real = os.path.realpath(path) if path.startswith("/") else path
        if real in inside:
            continue
        if Path(name).name in FROM_THE_SYSTEM:
            continue
        outside.append(f"{name} => {path}")
    assert not outside, (
        "the extension module loads libraries from outside the wheel "
        f"(not glibc, libstdc++ or libgcc_s): {outside}; repair the wheel with "
        "`auditwheel repair` (`cargo xtask wheel`)"
    )
    assert any(stem(p.name) == "libmujoco" for p in bundled()), "no MuJoCo inside the wheel"


def test_import_and_an_env_of_every_task_map_no_library_from_outside_the_wheel(probe):
    """/proc/self/maps of a process before and after `import generalist` and a step of every
    task: what the package added (dlopen'ed libraries too) is the wheel's, glibc's, or the
    interpreter's own extension modules."""
    inside = wheel_files()
    stdlib = [
        os.path.realpath(p)
        for p in {sysconfig.get_path("platstdlib"), sysconfig.get_path("stdlib")}
    ]
    added = sorted(set(probe["stepped"]) - set(probe["before"]))
    outside = [
        p
        for p in added
        if SO.search(p)
        and p not in inside
        and Path(p).name not in FROM_THE_SYSTEM
        and not any(p.startswith(d + os.sep) for d in stdlib)
    ]
    assert not outside, (
        f"import generalist mapped libraries from outside the wheel: {outside}; repair the "
        "wheel with `auditwheel repair` (`cargo xtask wheel`)"
    )
    mujoco = [p for p in added if stem(Path(p).name) == "libmujoco"]
    assert mujoco and all(p in inside for p in mujoco), (
        f"MuJoCo mapped from {mujoco}, not from inside the wheel"
    )


def test_no_system_copy_of_a_bundled_library_is_ever_mapped_even_when_rendering(probe):
    """After rendering too (where an EGL driver is installed: the driver itself is the system's,
    as a GPU driver must be), no library the wheel bundles is also mapped from elsewhere, and no
    MuJoCo or Box2D from outside it at all."""
    inside = wheel_files()
    stems = {stem(p.name) for p in bundled()} | {"libmujoco", "libbox2d"}
    doubled = [
        p
        for p in probe["after_render"]
        if SO.search(p) and p not in inside and stem(Path(p).name) in stems
    ]
    assert not doubled, (
        f"libraries mapped from outside the wheel although it bundles them: {doubled}; repair the "
        "wheel with `auditwheel repair` (`cargo xtask wheel`)"
    )


def test_with_the_systems_copies_hidden_every_task_still_steps_and_renders():
    """The machine without the -dev packages' libraries, as a user's would be: in a private
    mount namespace, each system copy of a library the wheel bundles (and of MuJoCo and Box2D)
    is covered with an empty file, and the probe (import, a step of every task, a frame) must
    still run. An unrepaired wheel cannot even be imported there."""
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        pytest.skip("hiding the system's libraries needs root and unshare (util-linux)")
    stems = {stem(p.name) for p in bundled()} | {"libmujoco", "libbox2d"}
    hidden = sorted(
        {
            os.path.realpath(f)
            for d in LIB_DIRS
            for s in stems
            for f in glob.glob(f"{d}/{s}.so*")
            if os.path.isfile(f)
        }
    )
    if not hidden:
        pytest.skip(f"this machine has no system copy of {sorted(stems)} to hide")
    script = 'for f in "$@"; do mount --bind /dev/null "$f" || exit 97; done; exec "$PY" -c "$CODE" --render'
    out = subprocess.run(
        ["unshare", "--mount", "--propagation", "private", "sh", "-c", script, "sh", *hidden],
        capture_output=True,
        text=True,
        timeout=600,
        env={**clean_env(), "PY": sys.executable, "CODE": PROBE},
    )
    if out.returncode == 97 or "unshare failed" in out.stderr:
        pytest.skip(f"no private mount namespace here: {out.stderr.strip()[:300]}")
    assert out.returncode == 0, (
        f"with the system's {', '.join(Path(h).name for h in hidden)} hidden, a library outside "
        f"the wheel is missing: {out.stderr.strip()[-800:]}"
    )
    rendered = json.loads(out.stdout.strip().splitlines()[-1])["rendered"]
    assert isinstance(rendered, list) or "no EGL" in str(rendered), rendered
