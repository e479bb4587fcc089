"""Benchmark: what ``posplan scene`` costs on a task whose table is one mesh of 20,000,
200,000 or 2,000,000 triangles (DESIGN.md §11: no input file may exhaust the machine).

Each mesh is generated here: a table top 1.2 m × 0.8 m × 0.04 m, closed, whose upper and
lower faces are k × k grids of quads with a 1 mm ripple on top (so that no two triangles are
coplanar and a simplifier has real work), written as an OBJ file beside a task file that
places it 1 m in front of the agent, its top at 0.75 m. ``posplan scene`` runs on each as a
subprocess; the benchmark records its wall time [s], its peak resident memory [MB] (the
child's ``VmHWM``, written as it exits; a child stopped at the timeout reports the kernel's
``ru_maxrss`` instead), its exit code and the first line of its standard error (the
message, when it refuses the file), and prints one JSON object. A run longer than
``--timeout`` seconds is stopped and recorded as such.

Run it with ``python benchmarks/meshes.py`` (``--faces 20000`` for one size; ``--raise-caps``
to lift the caps on a mesh file's size and triangles, and so measure what reading and
simplifying the largest mesh costs). It measures
only: it is never part of the test run's pass or fail.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

SIZES = (20_000, 200_000, 2_000_000)

TASK = """\
[task]
goal = "reach(agent, table)"

[agent]
position = [0.0, 0.0]

[[object]]
name = "table"
position = [1.0, 0.0, 0.0]
  [[object.part]]
  name = "top"
  mesh = "top.obj"
"""


def slab(faces: int) -> tuple[np.ndarray, np.ndarray]:
    """A closed slab of about ``faces`` triangles: vertices [m] (n × 3) and faces (m × 3)."""
    k = max(2, int(round((-8 + np.sqrt(64 + 16 * faces)) / 8)))  # 4k² + 8k ≈ faces
    u = np.linspace(-0.6, 0.6, k + 1)
    v = np.linspace(-0.4, 0.4, k + 1)
    gx, gy = np.meshgrid(u, v, indexing="ij")
    ripple = 0.001 * np.sin(40 * gx) * np.cos(40 * gy)
    top = np.column_stack([gx.ravel(), gy.ravel(), (0.75 + ripple).ravel()])
    bottom = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 0.71)])
    vertices = np.vstack([top, bottom])
    n = (k + 1) ** 2
    i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    a = (i * (k + 1) + j).ravel()
    b, c, d = a + (k + 1), a + 1, a + k + 2
    up = np.vstack([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
    down = np.vstack([np.column_stack([a, d, b]), np.column_stack([a, c, d])]) + n
    # The rim: the boundary of the grid in order, joined to the same loop below.
    ring = [*(q * (k + 1) for q in range(k)), *(k * (k + 1) + q for q in range(k)),
            *((k - q) * (k + 1) + k for q in range(k)), *(k - q for q in range(k))]  # fmt: skip
    ring_a = np.array(ring)
    ring_b = np.roll(ring_a, -1)
    side = np.vstack([np.column_stack([ring_a, ring_a + n, ring_b + n]),
                      np.column_stack([ring_a, ring_b + n, ring_b])])  # fmt: skip
    return vertices, np.vstack([up, down, side])


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    with path.open("w") as f:
        f.write("".join(f"v {x:.5f} {y:.5f} {z:.5f}\n" for x, y, z in vertices))
        f.write("".join(f"f {a} {b} {c}\n" for a, b, c in faces + 1))


#: The child: posplan's command line, writing its peak resident memory (VmHWM [kB], its own
#: address space only) to the file named first when it exits.
_CHILD = """\
import atexit, re, sys
peak = sys.argv.pop(1)
def record():
    with open("/proc/self/status") as f:
        kb = re.search(r"VmHWM:\\s+(\\d+)", f.read())[1]
    with open(peak, "w") as f:
        f.write(kb)
atexit.register(record)
from posplan.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def run_scene(task: Path, out: Path, timeout: float, env: dict[str, str]) -> dict[str, object]:
    """``posplan scene`` on ``task`` as a child process: time, peak memory, exit, message."""
    import subprocess

    peak_file = out.parent / "peak.txt"
    peak_file.unlink(missing_ok=True)
    cmd = [sys.executable, "-c", _CHILD, str(peak_file), "scene", str(task), "--out", str(out)]
    start = time.perf_counter()
    with tempfile.TemporaryFile() as err:
        child = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=env)
        status, usage, timed_out = 0, None, False
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() - start > timeout:
                child.send_signal(signal.SIGKILL)
                _, status, usage = os.wait4(child.pid, 0)
                timed_out = True
                break
            time.sleep(0.05)
        child.returncode = os.waitstatus_to_exitcode(status)  # so Popen does not wait again
        err.seek(0)
        lines = err.read().decode("utf-8", "replace").splitlines()
    # The child's own high-water mark when it wrote one; else the kernel's, which also counts
    # this process's memory at the fork (so it overstates a child smaller than its parent).
    peak_kb = int(peak_file.read_text()) if peak_file.exists() else usage.ru_maxrss
    return {
        "seconds": round(time.perf_counter() - start, 2),
        "peak_rss_mb": round(peak_kb / 1024, 1),  # Linux reports kilobytes
        "exit": None if timed_out else child.returncode,
        "timed_out": timed_out,
        "message": lines[0][:300] if lines and child.returncode else None,
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--faces", type=int, action="append", help="mesh sizes (repeatable)")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per run")
    parser.add_argument(
        "--raise-caps",
        action="store_true",
        help="lift the mesh file's size and triangle caps (to 1 GB, 10 million)",
    )
    args = parser.parse_args(argv)
    env = dict(os.environ)
    if args.raise_caps:
        env.update(POSPLAN_MAX_MESH_MB="1000", POSPLAN_MAX_MESH_FACES="10000000")
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "task.toml").write_text(TASK)
        for faces in args.faces or SIZES:
            vertices, tri = slab(faces)
            write_obj(folder / "top.obj", vertices, tri)
            size_mb = (folder / "top.obj").stat().st_size / 1e6
            print(f"scene on {len(tri)} faces ({size_mb:.1f} MB) ...", file=sys.stderr)
            row = {"faces": int(len(tri)), "file_mb": round(size_mb, 1)}
            row.update(run_scene(folder / "task.toml", folder / "out", args.timeout, env))
            results.append(row)
    doc = {
        "benchmark": "posplan scene on one mesh part",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "caps_raised": args.raise_caps,
        "runs": results,
    }
    print(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
