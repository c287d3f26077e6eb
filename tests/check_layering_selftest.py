#!/usr/bin/env python3
"""The layering check must fail on a tree that breaks the layering and pass on one that
does not: a models/ header including an engine/ header, HDF5 outside io/, and
integrators/ including a quadrotor header, and a header of ours included without its
quadsim/ prefix are each caught.

Usage: check_layering_selftest.py CMAKE check_layering.cmake
"""
import pathlib
import subprocess
import sys
import tempfile


def run(cmake, script, root):
    return subprocess.run([cmake, f"-DSOURCE_DIR={root}", "-P", script], capture_output=True, text=True)


def tree(root, files):
    for path, text in files.items():
        p = root / path
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


def main():
    cmake, script = sys.argv[1], sys.argv[2]
    clean = {
        "models/a.hpp": "#pragma once\n#include <cmath>\n",
        "controllers/c.hpp": '#include "quadsim/models/a.hpp"\n',
        "engine/e.hpp": '#include "quadsim/controllers/c.hpp"\n#include <quadsim/integrators/i.hpp>\n',
        "integrators/i.hpp": "#pragma once\n",
        "io/f.cpp": '#include <hdf5.h>\n#include "quadsim/engine/e.hpp"\n',
        "experiments/x.cpp": '#include "quadsim/io/f.hpp"\n#include "quadsim/integrators/testset/p.hpp"\n',
    }
    broken = {
        "models/bad.hpp": '#include "quadsim/engine/e.hpp"\n',
        "analysis/bad.cpp": "#include <hdf5.h>\n",
        "integrators/bad.cpp": '#include "quadsim/models/a.hpp"\n',
        "engine/bad.cpp": '#include "quadsim/analysis/m.hpp"\n',
        "integrators/worse.cpp": '#include "quadsim/integrators/testset/p.hpp"\n',
        "controllers/unprefixed.hpp": '#include "models/a.hpp"\n',
    }
    failures = []
    with tempfile.TemporaryDirectory() as d:
        root = pathlib.Path(d)
        tree(root, clean)
        r = run(cmake, script, root)
        if r.returncode != 0:
            failures.append("a clean tree was rejected:\n" + r.stdout + r.stderr)
        tree(root, broken)
        r = run(cmake, script, root)
        out = r.stdout + r.stderr
        if r.returncode == 0:
            failures.append("a broken tree was accepted")
        for name in broken:
            if name not in out:
                failures.append(f"{name} not reported:\n{out}")
    for f in failures:
        print(f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
