#!/usr/bin/env python3
"""Times ur_analytic_ik's UR10 IK on the 200 reference poses, for comparison with
`cargo bench --bench kinematics -- ik_all_solutions` (same poses, one IK per pose).

ur_analytic_ik is a compiled package: C++ (Eigen) with nanobind bindings
(`ur_analytic_ik_ext.cpython-*.so`), so the Python number is C++ IK plus the binding cost
(matrix conversion in, a list of numpy arrays out). With --cxx the script also compiles the
package's own shipped headers (`inverse_kinematics.hh`, Eigen from the wheel's `include/`) into
a small C++ driver with g++ -O3 and times `ur10::inverse_kinematics` without Python.

Prints one JSON object. Usage (see README.md):
    python3 -m venv /tmp/ikpeer && /tmp/ikpeer/bin/pip install ur_analytic_ik numpy
    /tmp/ikpeer/bin/python benches/peers/ik_peer.py --cxx
"""

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import timeit

import numpy as np
import ur_analytic_ik
from ur_analytic_ik import ur10

HERE = pathlib.Path(__file__).resolve().parent
DEFAULT_JSON = HERE.parent.parent / "data" / "reference" / "ur10_fk_reference.json"

CXX_DRIVER = r"""
#include "inverse_kinematics.hh"
#include <chrono>
#include <cstdio>
#include <vector>

int main(int argc, char **argv) {
  const int repeat = std::atoi(argv[1]);
  const int number = std::atoi(argv[2]);
  std::vector<Matrix4x4> poses;
  double v[16];
  while (true) {
    for (int i = 0; i < 16; i++)
      if (std::scanf("%lf", &v[i]) != 1) goto done;
    Matrix4x4 m;
    for (int i = 0; i < 16; i++) m(i / 4, i % 4) = v[i];
    poses.push_back(m);
  }
done:
  size_t sink = 0;
  double best = 1e300;
  std::vector<double> runs;
  for (int r = 0; r < repeat; r++) {
    auto t0 = std::chrono::steady_clock::now();
    for (int n = 0; n < number; n++)
      for (const auto &p : poses) sink += ur10::inverse_kinematics(p).size();
    auto t1 = std::chrono::steady_clock::now();
    double ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / (double(number) * poses.size());
    runs.push_back(ns);
    if (ns < best) best = ns;
  }
  std::printf("{\"ns_per_pose_best\": %.1f, \"runs_ns_per_pose\": [", best);
  for (size_t i = 0; i < runs.size(); i++) std::printf("%s%.1f", i ? ", " : "", runs[i]);
  std::printf("], \"poses\": %zu, \"sink\": %zu}\n", poses.size(), sink);
  return 0;
}
"""


def load_poses(path):
    with open(path) as f:
        data = json.load(f)
    poses = [np.ascontiguousarray(np.array(s["T_base_tool0"], dtype=np.float64)) for s in data["samples"]]
    counts = [s["n_ik_solutions"] for s in data["samples"]]
    return poses, counts


def time_python(poses, repeat, number):
    ik = ur10.inverse_kinematics

    def run():
        for t in poses:
            ik(t)

    def empty():
        for t in poses:
            pass

    runs = [r / (number * len(poses)) * 1e9 for r in timeit.repeat(run, number=number, repeat=repeat)]
    loop = min(timeit.repeat(empty, number=number, repeat=repeat)) / (number * len(poses)) * 1e9
    return {"ns_per_pose_best": round(min(runs), 1), "runs_ns_per_pose": [round(r, 1) for r in runs],
            "python_loop_overhead_ns": round(loop, 1)}


def time_cxx(poses, repeat, number):
    pkg = pathlib.Path(ur_analytic_ik.__file__).resolve().parent
    eigen = pkg.parent / "include"
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None or not (pkg / "inverse_kinematics.hh").exists() or not (eigen / "Eigen").exists():
        return {"skipped": "needs g++ and the wheel's inverse_kinematics.hh + include/Eigen"}
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "driver.cpp")
        exe = os.path.join(tmp, "driver")
        with open(src, "w") as f:
            f.write(CXX_DRIVER)
        flags = ["-O3", "-DNDEBUG", "-std=c++17"]
        subprocess.run([cxx, *flags, f"-I{pkg}", f"-I{eigen}", src, "-o", exe], check=True)
        text = "\n".join(" ".join(repr(float(x)) for x in p.ravel()) for p in poses)
        out = subprocess.run([exe, str(repeat), str(number)], input=text, capture_output=True, text=True, check=True)
    result = json.loads(out.stdout)
    result.pop("sink", None)
    result["compiler"] = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    result["flags"] = " ".join(flags)
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", default=str(DEFAULT_JSON), help="reference poses (default: %(default)s)")
    parser.add_argument("--repeat", type=int, default=7, help="timeit repeats; the best is reported")
    parser.add_argument("--number", type=int, default=50, help="passes over the 200 poses per repeat")
    parser.add_argument("--cxx", action="store_true", help="also time the shipped C++ headers without Python")
    args = parser.parse_args()

    poses, ref_counts = load_poses(args.json)
    counts = [len(ur10.inverse_kinematics(t)) for t in poses]
    ext = getattr(sys.modules.get("ur_analytic_ik_ext"), "__file__", None)
    try:
        from importlib.metadata import version

        peer_version = version("ur_analytic_ik")
    except Exception:  # noqa: BLE001 - metadata is informational only
        peer_version = None
    report = {
        "peer": "ur_analytic_ik",
        "version": peer_version,
        "compiled_extension": ext,
        "function": "ur10.inverse_kinematics(T_base_tool0 as 4x4 numpy array)",
        "poses": len(poses),
        "solution_counts_match_reference_json": counts == ref_counts,
        "python": time_python(poses, args.repeat, args.number),
    }
    if args.cxx:
        report["cxx_direct"] = time_cxx(poses, args.repeat, args.number * 10)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
