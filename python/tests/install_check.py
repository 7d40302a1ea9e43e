#!/usr/bin/python3
"""python_install: `cmake --install` (component python) into a staging folder, then Debian's
Python imports the staged package from outside the source and build trees and loads a shipped
scenario from the package's own copy. Also checks that the install folder is one Debian's
Python searches for that prefix."""
import argparse
import os
import shutil
import subprocess
import sys

ap = argparse.ArgumentParser()
ap.add_argument("--build", required=True)
ap.add_argument("--prefix", required=True)
ap.add_argument("--dir", required=True)
ap.add_argument("--stage", required=True)
a = ap.parse_args()

shutil.rmtree(a.stage, ignore_errors=True)
env = dict(os.environ, DESTDIR=a.stage)
subprocess.run(["cmake", "--install", a.build, "--component", "python"], check=True, env=env,
               stdout=subprocess.DEVNULL)
target = os.path.join(a.prefix, a.dir)
staged = a.stage + target
pkg = os.path.join(staged, "suspftc")
for f in ("__init__.py", "env.py", "scenarios.py", "live.py", "_core.pyi", "_live.pyi",
          "data/scenarios/paper/active.yaml"):
    assert os.path.exists(os.path.join(pkg, f)), f"not installed: {f}"
assert not os.path.exists(os.path.join(pkg, "_build_tree.py")), "the build tree's paths installed"

if a.prefix in ("/usr", "/usr/local"):
    paths = subprocess.run(["/usr/bin/python3", "-c", "import sys; print('\\n'.join(sys.path))"],
                           capture_output=True, text=True, check=True, env={}).stdout.split()
    assert target in paths, f"{target} is not on Debian's Python path: {paths}"

code = ("import suspftc, os; sc = suspftc.scenarios.paper('active');"
        "assert sc.file.startswith(os.path.dirname(suspftc.__file__)), sc.file;"
        "r = suspftc.run(sc, until=0.01); assert len(r) == 101;"
        "print(suspftc.__file__)")
out = subprocess.run(["/usr/bin/python3", "-c", code], capture_output=True, text=True,
                     cwd="/", env={"PYTHONPATH": staged})
if out.returncode != 0:
    sys.exit(f"the staged package does not work:\n{out.stderr}")
assert out.stdout.strip().startswith(pkg), out.stdout
print(f"installed to {target}: OK")
