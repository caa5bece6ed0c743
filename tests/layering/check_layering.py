#!/usr/bin/env python3
"""The solver's layering, checked on its #include lines.

Each folder of solver/ sits on a layer and may include only folders on its
own layer or below; nothing in solver/ may include a header of gRPC,
Protobuf, HDF5, SQLite or CLI11 (the solver-only build proves the link
side: its test executables link the solver library and GoogleTest alone).

    core           errors, result sink, run control, thread pool, Stage
    scene          the scene as plain data
    models         acoustic, bubble, dem (contact, fluid), coupling, analysis
    plan           effect registry and plan, validation, cost, expected errors
    stages         acoustic_stage, bubble_stage, dem_stage
    run            run_simulation: builds and runs the stages a plan names

Usage: check_layering.py SOLVER_DIR   (exit 1 with the offending lines)
"""
import pathlib
import re
import sys

LAYERS = {
    "core": 0,
    "scene": 1,
    "acoustic": 2, "bubble": 2, "dem": 2, "coupling": 2, "analysis": 2,
    "plan": 3,
    "acoustic_stage": 4, "bubble_stage": 4, "dem_stage": 4,
    "run": 5,
}
FORBIDDEN = re.compile(r'#\s*include\s*[<"](grpc|grpcpp|google/protobuf|hdf5|H5[A-Za-z]*\.h|sqlite3|CLI/)')
LOCAL = re.compile(r'#\s*include\s*"([a-z_]+)/')


def main(solver_dir: str) -> int:
    root = pathlib.Path(solver_dir)
    problems = []
    files = sorted(p for p in root.rglob("*") if p.suffix in (".hpp", ".cpp"))
    if not files:
        print(f"no sources under {root}")
        return 1
    for path in files:
        top = path.relative_to(root).parts[0]
        if top not in LAYERS:
            problems.append(f"{path}: folder '{top}' has no layer (add it to {__file__})")
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if FORBIDDEN.search(line):
                problems.append(f"{path}:{number}: the solver includes a service-side library: {line.strip()}")
            m = LOCAL.search(line)
            if m and m.group(1) in LAYERS and LAYERS[m.group(1)] > LAYERS[top]:
                problems.append(f"{path}:{number}: {top} (layer {LAYERS[top]}) includes {m.group(1)} "
                                f"(layer {LAYERS[m.group(1)]}), above it: {line.strip()}")
    for p in problems:
        print(p)
    print(f"{len(files)} files checked, {len(problems)} layering problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "solver"))
